"""``mjxswarm analyze``: re-evaluate, compare, record, plot, film and report runs.

    mjxswarm analyze evaluate runs/exp1-A runs/exp1-C --evaluations 100 \\
        --vary scene.arena.height=0.36,0.45,0.54 --out runs/flex
    mjxswarm analyze compare runs/flex/evaluation.csv --value total --group condition \\
        --by controller --reference scene.arena.height=0.45 --out runs/flex
    mjxswarm analyze evaluate runs/ch3-C --top 10 --conditions ch3-ablation --out runs/ch3-C/ablation
    mjxswarm analyze compare runs/ch3-C/ablation/evaluation.csv --value fitness_3 --by controller \\
        --reference I --count-by trial --correction none --alternative less --out runs/ch3-C/ablation
    mjxswarm analyze figures runs/flex/evaluation.csv --value total --group condition --out runs/flex
    mjxswarm analyze record runs/exp1-A --among 0:5 --steps 1000 --out runs/exp1-A/best.npz
    mjxswarm analyze figures --recording runs/exp1-A/best.npz --marks 400,800 --out runs/exp1-A/fig
    mjxswarm analyze video --recording runs/exp1-A/best.npz --camera overview --out runs/exp1-A/best.mp4
    mjxswarm analyze evaluate runs/ch7-D --best-by info_r1 --evaluations 50 --series --out runs/ch7-D/eval
    mjxswarm analyze report runs/exp1-A --evaluations 50 --out runs/exp1-A/report

A run directory written by ``mjxswarm evolve`` / ``train`` / ``demo`` carries its
``recipe.json`` (preset, setting, overrides), so its config is rebuilt exactly; ``--set``
items are applied after the recipe's.  Controllers are, per source: a run's best-so-far genome
of every trial (``RUN``; ``RUN:T,T...`` those trials), every individual of its final population
(``--population``), the ``--top K`` of that population per trial (ranked by a screening
re-evaluation on placements of their own, ``seed + 1``, so the reported evaluation is not the
one they were picked on), with ``--initial K`` also K individuals of each trial's generation 0
(drawn again from the run's seed: the baseline the evolved ones improved on; a ``generation``
column tells them apart), every seed's policy of a PPO run (``RUN:S,S...`` those seeds), or the
rows of a ``.npy`` file (``FILE.npy[:ROW,...]``, with ``--preset``).  ``--best-by COLUMN``
keeps of each run the trial or seed whose metrics.csv COLUMN has the highest mean over the
last 20 % of its generations or updates (of a PPO run of several reward settings, ``--setting
A,B,C,D``, the best seed of each setting; its seeds are the trainings 0..settings × seeds - 1,
and every policy is evaluated with its own setting's reward, the table's ``setting`` column).

A recording (``analyze record``: one replay of an evolved genome, ``.npz``) holds the replay's
qpos, LEDs, fitness terms and physics flags with the run's recipe, trial and seed, so it can
be made where the physics backend is (a GPU) and drawn (``figures --recording``, ``video
--recording``) where OpenGL is, from C MuJoCo alone.  ``evaluate --series`` saves each PPO
policy's measurement factors over time (``.npz``, with the recipe) for ``figures --series``.
"""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from mjxswarm import cliargs
from mjxswarm.analyze.common import COMMANDS, LAST_FRACTION, Source, best_by, load_sources
from mjxswarm.analyze.evaluating import Series, cmd_compare, cmd_evaluate, save_series
from mjxswarm.analyze.recordings import (
  RECORDING_KEYS,
  Recorded,
  cmd_figures,
  cmd_record,
  cmd_video,
  read_recording,
  read_series,
)
from mjxswarm.analyze.report import cmd_report

__all__ = [
  'COMMANDS',
  'LAST_FRACTION',
  'RECORDING_KEYS',
  'Recorded',
  'Series',
  'Source',
  'best_by',
  'load_sources',
  'main',
  'parser',
  'read_recording',
  'read_series',
  'save_series',
]


# --------------------------------------------------------------------------- parser
def _config_args(p: argparse.ArgumentParser, what: str) -> None:
  p.add_argument('--preset', default=None, help=f'the config of {what} (or of a run directory without a recipe.json)')
  p.add_argument('--setting', default=None)
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE', help='overrides after the recipe\'s')


def _source_args(p: argparse.ArgumentParser) -> None:
  p.add_argument('sources', nargs='+', metavar='RUN_DIR[:T,...]|FILE.npy[:ROWS]')
  _config_args(p, '.npy genomes')
  p.add_argument('--steps', type=int, default=None, help='control steps per evaluation (default: the config\'s)')


def _replay_args(p: argparse.ArgumentParser, required: bool) -> None:
  p.add_argument('source', nargs=None if required else '?', default=None, metavar='RUN_DIR|FILE.npy[:ROW]')
  p.add_argument('--trial', type=int, default=None, help='whose best genome (default: the best trial)')
  p.add_argument('--among', default=None, metavar='LO:HI', help='the best of trials LO..HI-1 (one sweep point)')
  _config_args(p, 'a .npy genome')
  p.add_argument('--steps', type=int, default=None, help='control steps to replay (default: the config\'s)')
  p.add_argument('--seed', type=int, default=0, help='the placement of the replay (its PRNG key)')
  p.add_argument(
    '--evaluation',
    type=int,
    default=None,
    metavar='K',
    help='replay the placement of row evaluation=K of `analyze evaluate --seed SEED --evaluations N` '
    '(with --evaluations N)',
  )
  p.add_argument(
    '--evaluations', type=int, default=None, metavar='N', help="with --evaluation: that call's evaluations"
  )


def _source_column_arg(p: argparse.ArgumentParser) -> None:
  p.add_argument(
    '--source-column',
    default=None,
    metavar='NAME',
    help="a column NAME holding each table's folder name, to --group or --by (e.g. two "
    're-evaluations of one checkpoint on the same placements)',
  )


def _per_arg(p: argparse.ArgumentParser) -> None:
  p.add_argument(
    '--per',
    default=None,
    metavar='COLUMN',
    help='one observation per value of COLUMN (e.g. controller: the median of its evaluations) '
    'before the tests, so that they count controllers, not placements',
  )


def parser() -> argparse.ArgumentParser:
  p = cliargs.argument_parser(prog='mjxswarm analyze', description=__doc__.split('\n')[0])
  sub = p.add_subparsers(dest='command', metavar='{' + ','.join(COMMANDS) + '}', parser_class=cliargs.argument_parser)
  sub.required = True

  e = sub.add_parser('evaluate', help='re-evaluate controllers on fresh placements across conditions')
  _source_args(e)
  e.add_argument('--population', action='store_true', help='every individual of the final population')
  e.add_argument('--top', type=int, default=None, metavar='K', help='the best K of each trial\'s final population')
  e.add_argument('--screen-evaluations', type=int, default=10, help='placements that rank the population for --top')
  e.add_argument(
    '--best-by',
    default=None,
    metavar='COLUMN',
    help='of each run only the trial/seed with the highest mean metrics.csv COLUMN over the last 20 %% of its run '
    '(a PPO run of several settings: one per setting)',
  )
  e.add_argument(
    '--vary', action='append', default=[], metavar='KEY=V1,V2,...', help='conditions: the product of all --vary'
  )
  e.add_argument('--fixed', action='append', default=[], metavar='KEY=VALUE', help='an override of every condition')
  e.add_argument(
    '--conditions',
    default=None,
    metavar='NAME',
    help='a named condition set of mjxswarm.analysis.condition_sets, times the --vary product: '
    'ch3-steps (Ch3 Fig 3.10, step1..step7), ch3-ablation (Table 3.3, sensor settings I-IX), '
    'ch3-alpha-beta (Fig 3.12-3.13, I, alpha, beta)',
  )
  e.add_argument(
    '--evaluations', type=int, default=100, help='K placements (PPO: episodes) per controller and condition'
  )
  e.add_argument('--seed', type=int, default=0, help='the seed of the placements')
  e.add_argument('--batch', type=int, default=None, help='controllers per compiled call (memory)')
  e.add_argument('--series', action='store_true', help='PPO runs: also OUT/series/<policy>.npz, the factors over time')
  e.add_argument('--rough', action='store_true', help='PPO runs of setting D″: evaluate on its rough task')
  e.add_argument(
    '--untrained',
    action='store_true',
    help='PPO runs: also each seed\'s untrained policy (update 0, the weights its training started from), '
    'labelled RUN:SEED:untrained',
  )
  e.add_argument(
    '--initial',
    type=int,
    default=None,
    metavar='K',
    help='evolution runs: also K individuals of each trial\'s generation 0, drawn again from the run\'s seed '
    '(unselected draws of its initial population), labelled RUN:T:initial:I; every row gets a generation column '
    '(0, or the generations the run had done)',
  )
  e.add_argument('--out', required=True, help='writes OUT/evaluation.csv and OUT/evaluation.json')
  cliargs.compile_cache_arg(e)
  e.set_defaults(handler=cmd_evaluate)

  c = sub.add_parser('compare', help='statistics of a re-evaluation table')
  c.add_argument(
    'table', nargs='+', help='evaluation.csv (or any tidy CSV); several with the same columns are one table'
  )
  c.add_argument(
    '--value', action='append', default=None, help='the column compared (default total); repeat it for several'
  )
  c.add_argument('--group', default='condition', help='the column whose values are compared')
  _source_column_arg(c)
  c.add_argument('--by', default=None, help='compare within each value of this column (e.g. controller)')
  _per_arg(c)
  c.add_argument('--reference', default=None, help='test every group against this one (Table 3.3 counts)')
  c.add_argument('--correction', default='bonferroni', choices=['bonferroni', 'holm', 'none'])
  c.add_argument('--alpha', type=float, default=0.05)
  c.add_argument(
    '--alternative',
    default='two-sided',
    choices=['two-sided', 'less', 'greater'],
    help="of the Mann-Whitney U tests ('less': a group below the other / the reference)",
  )
  c.add_argument(
    '--count-by',
    default=None,
    metavar='COLUMN',
    help='with --reference: count the --by groups that differ per value of COLUMN (e.g. trial) '
    'and lay the counts out as a table with a Total row (Table 3.3)',
  )
  c.add_argument(
    '--correlate', action='append', default=[], metavar='COLUMN', help='correlation of COLUMN with --value'
  )
  c.add_argument('--method', default='spearman', choices=['spearman', 'pearson'])
  c.add_argument(
    '--paired',
    default=None,
    metavar='COLUMN',
    help='also paired tests (sign test, Wilcoxon) of groups matched by COLUMN (e.g. evaluation: '
    'every controller ran on the same placements)',
  )
  c.add_argument('--out', default=None, help='writes the tables as CSV and the markdown')
  c.set_defaults(handler=cmd_compare)

  f = sub.add_parser('figures', help='curves of runs, box plots of tables, pictures of recordings and series')
  f.add_argument('sources', nargs='*', metavar='RUN_DIR|TABLE.csv')
  f.add_argument('--column', action='append', default=None, help='metrics.csv column(s) of the curves')
  f.add_argument('--x', default=None, choices=['generation', 'stage_generation', 'update', 'env_steps'])
  f.add_argument('--panels', action='store_true', help='curves: one panel per --column (terms of different scales)')
  f.add_argument(
    '--stage', type=int, default=None, metavar='K', help='curves: only stage K of a staged evolution (0 first)'
  )
  f.add_argument(
    '--label', action='append', default=None, metavar='TEXT', help='curves: the legend label of each run, in order'
  )
  f.add_argument(
    '--point-label',
    action='append',
    default=[],
    metavar='POINT=TEXT',
    help="the label of a sweep point or setting in the curves' legend and on the box plots' groups, "
    "e.g. 'fitness.use_deltas=0=0-A' (split at the last =)",
  )
  f.add_argument(
    '--smooth', type=int, default=1, metavar='K', help='curves: moving mean of each trial over K logged points'
  )
  f.add_argument(
    '--value', action='append', default=None, help='the column of the box plots (default total); repeat it for several'
  )
  f.add_argument('--group', default='condition')
  _source_column_arg(f)
  f.add_argument('--by', default=None)
  _per_arg(f)
  f.add_argument('--correction', default='bonferroni', choices=['bonferroni', 'holm', 'none'])
  f.add_argument(
    '--recording', action='append', default=[], metavar='FILE.npz', help='paths, heat map and torso of a recording'
  )
  f.add_argument(
    '--series', action='append', default=[], metavar='FILE.npz', help='paths, heat map and factors of a PPO series'
  )
  f.add_argument('--marks', default=None, metavar='S1,S2,...', help='mark every path at these steps')
  f.add_argument(
    '--last', type=int, default=None, metavar='K', help='draw only the last K control steps of each recording'
  )
  f.add_argument('--episodes', type=int, default=3, help='episodes of a series whose paths are drawn')
  _config_args(f, 'recordings without a recipe')
  f.add_argument('--out', required=True)
  f.set_defaults(handler=cmd_figures)

  rec = sub.add_parser('record', help='replay an evolved genome once and save it (.npz) for figures and videos')
  _replay_args(rec, required=True)
  rec.add_argument('--out', required=True, metavar='FILE.npz')
  rec.set_defaults(handler=cmd_record)

  v = sub.add_parser('video', help='an mp4, GIF or image strip of an evolved genome\'s replay or of a recording')
  _replay_args(v, required=False)
  v.add_argument('--recording', default=None, metavar='FILE.npz', help='draw this recording (no replay)')
  v.add_argument('--every', type=int, default=1, help='control steps per frame')
  v.add_argument('--camera', default='swarm', help="'swarm' (follows), 'overview' (fixed) or 'track:<i>'")
  v.add_argument('--azimuth', type=float, default=None, help='fix the camera\'s azimuth (degrees)')
  v.add_argument('--elevation', type=float, default=None, help='fix the camera\'s elevation (degrees)')
  v.add_argument('--distance', type=float, default=None, help='fix the camera\'s distance (m)')
  v.add_argument('--size', default='640x360', metavar='WxH', help='frame size in pixels')
  v.add_argument('--start', type=int, default=0, help='first recorded step drawn')
  v.add_argument('--stop', type=int, default=None, help='recorded step to stop before (default: all)')
  v.add_argument('--per-row', type=int, default=4, help='frames per row of a .png strip')
  v.add_argument('--gif', action='store_true', help='also a GIF beside the mp4')
  v.add_argument('--out', required=True, help='the .mp4, .gif or .png (an image strip)')
  v.set_defaults(handler=cmd_video)

  r = sub.add_parser('report', help='a markdown page of a run: config, curves, re-evaluation, statistics, pictures')
  r.add_argument('run', metavar='RUN_DIR')
  r.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  r.add_argument('--vary', action='append', default=[], metavar='KEY=V1,V2,...')
  r.add_argument('--fixed', action='append', default=[], metavar='KEY=VALUE')
  r.add_argument('--reference', default=None, help='a condition label to test the others against')
  r.add_argument('--evaluations', type=int, default=50)
  r.add_argument('--seed', type=int, default=0)
  r.add_argument('--batch', type=int, default=None)
  r.add_argument('--steps', type=int, default=None)
  r.add_argument('--video', action='store_true', help='also an mp4 and a GIF of the best controller')
  r.add_argument('--rough', action='store_true', help='PPO runs of setting D″: evaluate on its rough task')
  r.add_argument('--out', default=None, help='default RUN_DIR/report')
  r.set_defaults(handler=cmd_report, preset=None, setting=None, best_by=None, series=False)
  return p


def _check(args, p) -> None:
  for name in ('evaluations', 'batch', 'top', 'screen_evaluations', 'steps', 'every', 'per_row', 'episodes', 'initial'):
    v = getattr(args, name, None)
    if v is not None and v < 1:
      p.error(f'argument --{name.replace("_", "-")}: {v}; must be >= 1')
  for name in ('seed', 'start', 'trial'):
    v = getattr(args, name, None)
    if v is not None and v < 0:
      p.error(f'argument --{name}: {v}; must be >= 0')
  if getattr(args, 'top', None) and getattr(args, 'population', False):
    p.error('argument --top: not allowed with --population')
  if getattr(args, 'top', None) and getattr(args, 'initial', None):
    p.error('argument --initial: not allowed with --top (the screening would rank generation 0 with the rest)')
  if getattr(args, 'trial', None) is not None and getattr(args, 'among', None) is not None:
    p.error('argument --among: not allowed with --trial (it picks the best trial of a range)')


def main(argv: Optional[Sequence[str]] = None) -> int:
  p = parser()
  args = p.parse_args(argv)
  _check(args, p)
  try:
    return int(args.handler(args) or 0)
  except ValueError as e:
    print(f'mjxswarm analyze {args.command}: error: {e}', file=sys.stderr)
    return 2


if __name__ == '__main__':
  sys.exit(main())
