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


def load_sources(args: argparse.Namespace) -> List[Source]:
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


def cmd_evaluate(args: argparse.Namespace) -> int:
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
def cmd_compare(args: argparse.Namespace) -> int:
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


# --------------------------------------------------------------------------- figures
def cmd_figures(args: argparse.Namespace) -> int:
  """Curves of run directories, or box plots of a table (with its pairwise tests)."""
  from mjxswarm.analysis import figures, stats, table

  out = pathlib.Path(args.out)
  out.mkdir(parents=True, exist_ok=True)
  written = []
  runs = [pathlib.Path(s) for s in args.sources if pathlib.Path(s).is_dir()]
  tables = [pathlib.Path(s) for s in args.sources if s.endswith('.csv')]
  other = [s for s in args.sources if pathlib.Path(s) not in runs + tables]
  if other:
    raise ValueError(f'{other[0]}: neither a run directory nor a .csv table')
  if runs:
    x = args.x or ('update' if (runs[0] / 'metrics.csv').read_text().startswith('update') else 'generation')
    column = args.column or (['reward'] if x == 'update' else ['best_so_far', 'mean'])
    written.append(figures.curves(runs, column, out / 'curves.png', x=x))
  for path in tables:
    t = table.read_csv(path)
    pairs = stats.pairwise_mannwhitney(t, args.value, args.group, by=args.by, correction=args.correction)
    written.append(
      figures.box_plot(
        t, args.value, args.group, by=args.by, pairwise=pairs, out=out / f'{path.stem}_{args.value}_box.png'
      )
    )
  for w in written:
    print(w)
  return 0


# --------------------------------------------------------------------------- video
def _trial_genome(run: pathlib.Path, config, trial: Optional[int]):
  """(trial, its config, genome): the best-so-far genome of ``trial`` (None: the trial with the
  best best-so-far fitness)."""
  from mjxswarm.evo import configs

  best = np.load(run / 'best_genomes.npy')
  best = best.reshape(-1, best.shape[-1])
  if trial is None:
    fit = np.load(run / 'best_fitness.npy').reshape(-1) if (run / 'best_fitness.npy').is_file() else np.zeros(len(best))
    trial = int(np.nanargmax(np.where(np.isfinite(fit), fit, -np.inf)))
  if not 0 <= trial < len(best):
    raise ValueError(f'--trial {trial}; allowed 0..{len(best) - 1}')
  return trial, configs.trial_config(config, trial), best[trial]


def cmd_video(args: argparse.Namespace) -> int:
  import jax

  from mjxswarm.analysis import video

  run = pathlib.Path(args.run)
  kind, config = _recipe_config(run, args)
  if kind != 'evolve':
    raise ValueError(f'{run}: a {kind} run; videos are of evolved genomes (an evolve run)')
  trial, cfg, genome = _trial_genome(run, config, args.trial)
  paths = [args.out] + ([str(pathlib.Path(args.out).with_suffix('.gif'))] if args.gif else [])
  rec = video.record_video(
    cfg, genome, paths, key=jax.random.key(args.seed), steps=args.steps, camera=args.camera, every=args.every
  )
  _log(f'trial {trial}: {rec.frames} frames at {rec.fps:g} fps; terms {rec.terms}; flags {rec.flags}')
  for path in rec.paths:
    print(path)
  return 0


# --------------------------------------------------------------------------- report
def _md_facts(config, recipe) -> str:
  rows = [('preset', recipe.preset), ('setting', recipe.setting or '(default)')]
  rows += [('overrides', ' '.join(f'`{o}`' for o in recipe.overrides) or '(none)')]
  if recipe.sweep:
    rows.append(('sweep', ' '.join(f'`{o}`' for o in recipe.sweep)))
  if recipe.kind == 'evolve':
    rows += [
      ('strategy', f'{config.strategy} (λ = {config.population}, trials = {config.trials})'),
      ('controller', f'{config.controller} ({config.make_controller().genome_size} parameters)'),
    ]
    for i, st in enumerate(config.stages):
      rows.append(
        (
          f'stage {i}',
          f'{st.name}: {type(st.scene.arena).__name__}, {st.scene.robots} robots, {st.generations} generations, '
          f'T = {st.steps}, M = {st.evaluations}, fitness {st.fitness}',
        )
      )
  else:
    rows += [('seeds', str(config.seeds)), ('updates', str(config.ppo.updates))]
  return '\n'.join(['| | |', '|---|---|'] + [f'| {a} | {b} |' for a, b in rows])


def cmd_report(args: argparse.Namespace) -> int:
  """A markdown page of one run: configuration, curves, re-evaluation with statistics, pictures."""
  import jax

  from mjxswarm.analysis import evaluate, figures, stats, table, torso
  from mjxswarm.evo import program
  from mjxswarm.experiments import recipes

  run = pathlib.Path(args.run)
  recipe = recipes.Recipe.load(run)
  config = recipe.config(args.set)
  out = pathlib.Path(args.out or run / 'report')
  out.mkdir(parents=True, exist_ok=True)
  conds = evaluate.conditions(args.vary, args.fixed)
  md = [f'# {run.name}: {recipe.preset} {recipe.setting or ""}'.rstrip(), '', '## Configuration', '']
  md += [_md_facts(config, recipe), '']
  if (run / 'summary.json').is_file():
    summ = json.loads((run / 'summary.json').read_text())
    env = summ.get('environment', {})
    md += [
      f'Ran {summ.get("generations_done", summ.get("updates_done", "?"))} generations/updates in '
      f'{summ.get("wall_s", float("nan")):.0f} s on {env.get("device", "?")} '
      f'(physics {env.get("physics_backend", "?")}).',
      '',
    ]
  md += ['## Learning curves', '']
  if recipe.kind == 'evolve':
    figures.curves(run, ['best_so_far', 'mean'], out / 'curves.png', title=run.name)
  else:
    figures.curves(run, 'reward', out / 'curves.png', x='update', title=run.name)
  md += ['![curves](curves.png)', '']
  args.sources, args.population, args.top = [str(run)], False, None
  src = load_sources(args)[0]
  ev = evaluate.Reevaluator(args.evaluations, args.seed, args.batch, log=_log)
  result = table.concat(_evaluate_source(src, conds, ev, args))
  table.write_csv(out / 'evaluation.csv', result)
  value = 'total' if recipe.kind == 'evolve' else 'return'
  group, by = ('controller', None) if len(conds) == 1 else ('condition', 'controller')
  res = stats.compare(result, value, group, by=by, reference=args.reference)
  md += [
    '## Re-evaluation',
    '',
    f'{args.evaluations} fresh placements (seed {args.seed}) per controller and condition; '
    f'conditions: {", ".join(c.label for c in conds)}. Table: [evaluation.csv](evaluation.csv).',
    '',
  ]
  for name in ('describe', 'kruskal', 'pairwise', 'count'):
    if name in res:
      md += [f'### {name}', '', stats.markdown(res[name]), '']
  figures.box_plot(result, value, group, by=by, pairwise=res['pairwise'], out=out / 'box.png')
  md += ['![box plot](box.png)', '']
  md += ['## Pictures', '']
  if recipe.kind == 'evolve':
    first = table.where(result, condition=conds[0].label)  # the best under the first condition
    means = {lab: np.nanmean(table.where(first, controller=lab)[value]) for lab in src.labels}
    best_label = max(means, key=lambda k: -np.inf if not np.isfinite(means[k]) else means[k])
    trial = src.trials[src.labels.index(best_label)]
    trial, cfg, genome = _trial_genome(run, config, trial)
    if args.steps is not None:
      from mjxswarm.evo import configs

      cfg = configs.apply_overrides(cfg, [f'steps={args.steps}'])
    rep = program.Replay(cfg)
    qpos, leds, terms, flags = rep(genome, jax.random.key(args.seed))
    xy = torso.torso_xy(qpos, rep.env.scene.index.root_qpos)
    model = rep.env.scene.model
    figures.trajectories(xy, out / 'trajectories.png', model=model, every=max(1, len(qpos) // 5), title=best_label)
    figures.heat_map(xy, out / 'heat_map.png', model=model, title=best_label)
    md += [
      f'Replay of `{best_label}` (best mean {value} {means[best_label]:.4g}; this placement: total '
      f'{terms.get("total", float("nan")):.4g}, physics flags {flags}).',
      '',
      '![trajectories](trajectories.png) ![heat map](heat_map.png)',
      '',
    ]
    if args.video:
      from mjxswarm.analysis import video

      rec = video.record_video(cfg, genome, [out / 'replay.mp4', out / 'replay.gif'], key=jax.random.key(args.seed))
      md += [f'Video: [replay.mp4](replay.mp4) ({rec.frames} frames, {rec.fps:g} fps), ![replay](replay.gif)', '']
  else:
    from mjxswarm.rl import train

    state = train.load_run(src.config, src.run)
    _, series = evaluate.reevaluate_policy(
      src.config,
      src.labels[0],
      jax.tree.map(lambda x: x[0], state.net),
      jax.tree.map(lambda x: x[0], state.obs_stats),
      conds[0],
      episodes=min(args.evaluations, 10),
      seed=args.seed,
      steps=args.steps,
    )
    xy = series.pop('xy')
    figures.factor_series({k: series[k] for k in evaluate.FACTORS}, out / 'factors.png')
    figures.trajectories(np.transpose(xy[:3], (0, 2, 1, 3)), out / 'trajectories.png')
    md += [
      f'Seed 0 in {min(args.evaluations, 10)} episodes.',
      '',
      '![factors](factors.png)',
      '',
      '![trajectories](trajectories.png)',
      '',
    ]
  cmd = ' '.join(['mjxswarm analyze report', str(run)] + _argv_tail(args))
  md += ['## Reproduce', '', '```bash', cmd, '```', '']
  (out / 'report.md').write_text('\n'.join(md))
  print(out / 'report.md')
  return 0


def _argv_tail(args: argparse.Namespace) -> List[str]:
  tail = [f'--evaluations {args.evaluations}', f'--seed {args.seed}']
  tail += [f'--vary {v}' for v in args.vary] + [f'--fixed {v}' for v in args.fixed] + [f'--set {v}' for v in args.set]
  if args.steps is not None:
    tail.append(f'--steps {args.steps}')
  if args.video:
    tail.append('--video')
  return tail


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

  f = sub.add_parser('figures', help='learning curves of runs, box plots of tables')
  f.add_argument('sources', nargs='+', metavar='RUN_DIR|TABLE.csv')
  f.add_argument('--column', action='append', default=None, help='metrics.csv column(s) of the curves')
  f.add_argument('--x', default=None, choices=['generation', 'stage_generation', 'update'])
  f.add_argument('--value', default='total', help='the column of the box plots')
  f.add_argument('--group', default='condition')
  f.add_argument('--by', default=None)
  f.add_argument('--correction', default='bonferroni', choices=['bonferroni', 'holm', 'none'])
  f.add_argument('--out', required=True)
  f.set_defaults(handler=cmd_figures)

  v = sub.add_parser('video', help='an mp4 (and GIF) of an evolved controller')
  v.add_argument('run', metavar='RUN_DIR')
  v.add_argument('--trial', type=int, default=None, help='whose best genome (default: the best trial)')
  v.add_argument('--preset', default=None)
  v.add_argument('--setting', default=None)
  v.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  v.add_argument('--steps', type=int, default=None)
  v.add_argument('--every', type=int, default=1, help='control steps per frame')
  v.add_argument('--camera', default='swarm', help="'swarm' (follows), 'overview' (fixed) or 'track:<i>'")
  v.add_argument('--seed', type=int, default=0, help='the placement of the replay')
  v.add_argument('--gif', action='store_true', help='also a GIF beside the mp4')
  v.add_argument('--out', required=True, help='the .mp4 (or .gif)')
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
  r.add_argument('--out', default=None, help='default RUN_DIR/report')
  r.set_defaults(handler=cmd_report, preset=None, setting=None)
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
