"""``mjxswarm analyze``: re-evaluate, compare, plot, film and report runs.

    mjxswarm analyze evaluate runs/exp1-A runs/exp1-C --evaluations 100 \\
        --vary scene.arena.height=0.36,0.45,0.54 --out runs/flex
    mjxswarm analyze compare runs/flex/evaluation.csv --value total --group condition \\
        --by controller --reference scene.arena.height=0.45 --out runs/flex
    mjxswarm analyze figures runs/flex/evaluation.csv --value total --group condition --out runs/flex
    mjxswarm analyze video runs/exp1-A --trial 0 --out runs/exp1-A/best.mp4
    mjxswarm analyze report runs/exp1-A --evaluations 50 --out runs/exp1-A/report

A run directory written by ``mjxswarm evolve`` / ``train`` / ``demo`` carries its
``recipe.json`` (preset, setting, overrides), so its config is rebuilt exactly; ``--set``
items are applied after the recipe's.  Controllers are, per source: a run's best-so-far genome
of every trial (``RUN``), every individual of its final population (``--population``), the
``--top K`` of that population per trial (ranked by a screening re-evaluation on placements
of their own, ``seed + 1``, so the reported evaluation is not the one they were picked on),
every seed's policy of a PPO run, or the rows of a ``.npy`` file (``FILE.npy[:ROW,...]``,
with ``--preset``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import time
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

COMMANDS = ('evaluate', 'compare', 'figures', 'video', 'report')


def _log(msg: str) -> None:
  print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- sources
@dataclasses.dataclass
class Source:
  """Controllers of one config: ``labels`` and either ``genomes`` (evolution) or a PPO run."""

  name: str
  kind: str  # 'evolve' | 'train'
  config: Any
  labels: List[str]
  genomes: Optional[np.ndarray] = None  # (controllers, genome_size)
  trials: Optional[List[int]] = None  # the trial of each genome (a sweep's point)
  run: Optional[pathlib.Path] = None


def _recipe_config(run: pathlib.Path, args) -> Tuple[str, Any]:
  from mjxswarm.experiments import presets, recipes

  if args.preset is not None:
    kind = presets.get(args.preset).kind
    recipe = recipes.Recipe(kind, args.preset, args.setting, tuple(args.set))
    return kind, recipe.config()
  recipe = recipes.Recipe.load(run)
  return recipe.kind, recipe.config(args.set)


def _evolve_sources(run: pathlib.Path, kind: str, config, args) -> Source:
  from mjxswarm.evo import seeding

  name = run.name
  if args.population or args.top:
    pop = seeding.final_population(run, config)  # (trials, individuals, dim)
    labels = [f'{name}:{t}:{i}' for t in range(pop.shape[0]) for i in range(pop.shape[1])]
    trials = [t for t in range(pop.shape[0]) for _ in range(pop.shape[1])]
    return Source(name, kind, config, labels, pop.reshape(-1, pop.shape[-1]), trials, run)
  path = run / 'best_genomes.npy'
  if not path.is_file():
    raise ValueError(f'{run}: no best_genomes.npy (the run has not finished a chunk)')
  best = np.load(path)
  best = best.reshape(-1, best.shape[-1])
  return Source(name, kind, config, [f'{name}:{t}' for t in range(len(best))], best, list(range(len(best))), run)


def load_sources(args) -> List[Source]:
  """The controllers named on the command line (raises ValueError saying which is wrong)."""
  from mjxswarm import runio
  from mjxswarm.experiments import presets, recipes

  out = []
  for spec in args.sources:
    path = pathlib.Path(spec.split(':')[0])
    if path.is_dir():
      kind, config = _recipe_config(path, args)
      if kind == 'train':
        out.append(Source(path.name, kind, config, [f'{path.name}:{s}' for s in range(config.seeds)], run=path))
      else:
        out.append(_evolve_sources(path, kind, config, args))
    elif spec.split(':')[0].endswith('.npy'):
      if args.preset is None:
        raise ValueError(f'{spec}: a .npy file of genomes needs --preset (and --setting, --set) to say its config')
      presets.get(args.preset, 'evolve')
      config = recipes.Recipe('evolve', args.preset, args.setting, tuple(args.set)).config()
      try:
        genomes, labels = runio.load_genomes(spec)
      except OSError as e:
        raise ValueError(f'{spec}: {e}') from None
      genomes = genomes.reshape(len(labels), -1)
      out.append(Source(path.stem, 'evolve', config, list(labels), genomes, None))
    else:
      raise ValueError(f'{spec}: neither a run directory nor a .npy file')
  return out


# --------------------------------------------------------------------------- evaluate
def _evaluate_source(src: Source, conds, ev, args) -> list:
  from mjxswarm.analysis import evaluate
  from mjxswarm.evo import configs

  if src.kind == 'train':
    from mjxswarm.rl import train

    import jax

    state = train.load_run(src.config, src.run)
    tables = []
    for s, label in enumerate(src.labels):
      pick = lambda x, s=s: x[s]
      for c in conds:
        t0 = time.perf_counter()
        tab, _ = evaluate.reevaluate_policy(
          src.config,
          label,
          jax.tree.map(pick, state.net),
          jax.tree.map(pick, state.obs_stats),
          c,
          episodes=args.evaluations,
          seed=args.seed,
          steps=args.steps,
        )
        _log(f'{label} condition {c.label!r}: {args.evaluations} episodes in {time.perf_counter() - t0:.1f} s')
        tables.append(tab)
    return tables
  groups = {}  # sweep point -> indices: each trial is evaluated with its own point's params
  for i, t in enumerate(src.trials or [0] * len(src.labels)):
    key = configs.sweep_label(configs.trial_point(src.config, t)) if src.trials is not None else ''
    groups.setdefault(key, (t, []))[1].append(i)
  tables = []
  for _, (trial, idx) in groups.items():
    cfg = configs.trial_config(src.config, trial) if src.trials is not None else src.config
    if args.steps is not None:
      cfg = configs.apply_overrides(cfg, [f'steps={args.steps}'])
    labels = [src.labels[i] for i in idx]
    genomes = src.genomes[idx]
    if args.top:
      labels, genomes = _screen(cfg, labels, genomes, src.trials, idx, args)
    for c in conds:
      tables.append(ev(cfg, labels, genomes, c))
  return tables


def _screen(cfg, labels, genomes, trials, idx, args):
  """The ``--top K`` of each trial's population by the mean total of a screening
  re-evaluation on placements of their own (seed + 1)."""
  from mjxswarm.analysis import evaluate

  scr = evaluate.Reevaluator(args.screen_evaluations, args.seed + 1, args.batch, log=_log)
  t = scr(cfg, labels, genomes)
  score = np.nan_to_num(t['total'].reshape(len(labels), -1).mean(axis=1), nan=-np.inf)
  keep = []
  by_trial = {}
  for j, i in enumerate(idx):
    by_trial.setdefault(trials[i] if trials is not None else 0, []).append(j)
  for js in by_trial.values():
    keep += sorted(js, key=lambda j: -score[j])[: args.top]
  keep.sort()
  return [labels[j] for j in keep], genomes[keep]


def cmd_evaluate(args) -> int:
  from mjxswarm import runio
  from mjxswarm.analysis import evaluate, table

  conds = evaluate.conditions(args.vary, args.fixed)
  sources = load_sources(args)
  for src in sources:  # every condition's config is built and checked before compiling
    for c in conds:
      if src.kind == 'evolve':
        evaluate.Reevaluator(args.evaluations).config_of(src.config, c, 1)
  out = pathlib.Path(args.out)
  try:
    out.mkdir(parents=True, exist_ok=True)
  except OSError as e:
    raise ValueError(f'--out {out}: {e.strerror or e}') from None
  ev = evaluate.Reevaluator(args.evaluations, args.seed, args.batch, log=_log)
  t0 = time.perf_counter()
  tables = [t for src in sources for t in _evaluate_source(src, conds, ev, args)]
  wall = time.perf_counter() - t0
  result = table.concat(tables)
  csv = table.write_csv(out / 'evaluation.csv', result)
  meta = dict(
    sources=[
      dict(name=s.name, kind=s.kind, run=str(s.run) if s.run else None, controllers=len(s.labels)) for s in sources
    ],
    conditions=[dict(label=c.label, overrides=list(c.overrides)) for c in conds],
    evaluations=args.evaluations,
    seed=args.seed,
    set=list(args.set),
    rows=table.rows(result),
    wall_s=wall,
    timings=[t._asdict() for t in ev.timings],
    environment=runio.environment(_physics_backend(sources)),
  )
  runio.atomic_write(out / 'evaluation.json', json.dumps(runio.plain(meta), indent=2))
  _log(f'{table.rows(result)} rows in {wall:.1f} s -> {csv}')
  print(csv)
  return 0


def _physics_backend(sources) -> str:
  from mjxswarm.sim import physics

  for s in sources:
    stage = getattr(s.config, 'stages', None)
    impl = stage[-1].physics.impl if stage else getattr(getattr(s.config, 'physics', None), 'impl', None)
    if impl:
      return impl
  return physics.default_impl()


# --------------------------------------------------------------------------- compare
def cmd_compare(args) -> int:
  from mjxswarm.analysis import stats, table

  t = table.read_csv(args.table)
  res = stats.compare(
    t, args.value, args.group, by=args.by, reference=args.reference, correction=args.correction, alpha=args.alpha
  )
  parts = [f'# {args.value} by {args.group}' + (f' per {args.by}' if args.by else ''), '']
  for name, tab in res.items():
    parts += [f'## {name}', '', stats.markdown(tab), '']
  if args.correlate:
    for x in args.correlate:
      c = stats.correlation(t, x, args.value, by=args.by, method=args.method)
      res[f'correlation_{x}'] = c
      parts += [f'## {args.method} correlation of {x} with {args.value}', '', stats.markdown(c), '']
  text = '\n'.join(parts)
  if args.out:
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, tab in res.items():
      table.write_csv(out / f'{args.value}_{name}.csv', tab)
    (out / f'{args.value}_stats.md').write_text(text)
  print(text)
  return 0


# --------------------------------------------------------------------------- parser
def _source_args(p: argparse.ArgumentParser) -> None:
  p.add_argument('sources', nargs='+', metavar='RUN_DIR|FILE.npy[:ROWS]')
  p.add_argument('--preset', default=None, help='the config of .npy genomes (or instead of a run\'s recipe.json)')
  p.add_argument('--setting', default=None)
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE', help='overrides after the recipe\'s')
  p.add_argument('--steps', type=int, default=None, help='control steps per evaluation (default: the config\'s)')


def parser() -> argparse.ArgumentParser:
  p = argparse.ArgumentParser(prog='mjxswarm analyze', description=__doc__.split('\n')[0])
  sub = p.add_subparsers(dest='command', metavar='{' + ','.join(COMMANDS) + '}')
  sub.required = True

  e = sub.add_parser('evaluate', help='re-evaluate controllers on fresh placements across conditions')
  _source_args(e)
  e.add_argument('--population', action='store_true', help='every individual of the final population')
  e.add_argument('--top', type=int, default=None, metavar='K', help='the best K of each trial\'s final population')
  e.add_argument('--screen-evaluations', type=int, default=10, help='placements that rank the population for --top')
  e.add_argument(
    '--vary', action='append', default=[], metavar='KEY=V1,V2,...', help='conditions: the product of all --vary'
  )
  e.add_argument('--fixed', action='append', default=[], metavar='KEY=VALUE', help='an override of every condition')
  e.add_argument('--evaluations', type=int, default=100, help='K placements per controller and condition')
  e.add_argument('--seed', type=int, default=0, help='the seed of the placements')
  e.add_argument('--batch', type=int, default=None, help='controllers per compiled call (memory)')
  e.add_argument('--out', required=True, help='writes OUT/evaluation.csv and OUT/evaluation.json')
  e.set_defaults(handler=cmd_evaluate)

  c = sub.add_parser('compare', help='statistics of a re-evaluation table')
  c.add_argument('table', help='evaluation.csv (or any tidy CSV)')
  c.add_argument('--value', default='total', help='the column compared')
  c.add_argument('--group', default='condition', help='the column whose values are compared')
  c.add_argument('--by', default=None, help='compare within each value of this column (e.g. controller)')
  c.add_argument('--reference', default=None, help='test every group against this one (Table 3.3 counts)')
  c.add_argument('--correction', default='bonferroni', choices=['bonferroni', 'holm', 'none'])
  c.add_argument('--alpha', type=float, default=0.05)
  c.add_argument(
    '--correlate', action='append', default=[], metavar='COLUMN', help='correlation of COLUMN with --value'
  )
  c.add_argument('--method', default='spearman', choices=['spearman', 'pearson'])
  c.add_argument('--out', default=None, help='writes the tables as CSV and the markdown')
  c.set_defaults(handler=cmd_compare)
  return p


def _check(args, p) -> None:
  for name in ('evaluations', 'batch', 'top', 'screen_evaluations', 'steps'):
    v = getattr(args, name, None)
    if v is not None and v < 1:
      p.error(f'argument --{name.replace("_", "-")}: {v}; must be >= 1')
  if getattr(args, 'seed', 0) < 0:
    p.error(f'argument --seed: {args.seed}; must be >= 0')
  if getattr(args, 'top', None) and getattr(args, 'population', False):
    p.error('argument --top: not allowed with --population')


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
