"""``mjxswarm analyze``: re-evaluate, compare, record, plot, film and report runs.

    mjxswarm analyze evaluate runs/exp1-A runs/exp1-C --evaluations 100 \\
        --vary scene.arena.height=0.36,0.45,0.54 --out runs/flex
    mjxswarm analyze compare runs/flex/evaluation.csv --value total --group condition \\
        --by controller --reference scene.arena.height=0.45 --out runs/flex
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
one they were picked on), every seed's policy of a PPO run (``RUN:S,S...`` those seeds), or the
rows of a ``.npy`` file (``FILE.npy[:ROW,...]``, with ``--preset``).  ``--best-by COLUMN``
keeps of each run the trial or seed whose metrics.csv COLUMN has the highest mean over the
last 20 % of its generations or updates.

A recording (``analyze record``: one replay of an evolved genome, ``.npz``) holds the replay's
qpos, LEDs, fitness terms and physics flags with the run's recipe, trial and seed, so it can
be made where the physics backend is (a GPU) and drawn (``figures --recording``, ``video
--recording``) where OpenGL is, from C MuJoCo alone.  ``evaluate --series`` saves each PPO
policy's measurement factors over time (``.npz``, with the recipe) for ``figures --series``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import re
import sys
import time
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

PathLike = Union[str, os.PathLike]
COMMANDS = ('evaluate', 'compare', 'figures', 'record', 'video', 'report')
LAST_FRACTION = 0.2
"""``--best-by`` ranks trials and seeds by the mean of a metrics.csv column over this last
fraction of the generations (updates): rows whose x is at least (1 - LAST_FRACTION) x the last."""


def _log(msg: str) -> None:
  print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- sources
@dataclasses.dataclass
class Source:
  """Controllers of one config: ``labels`` and either ``genomes`` (evolution) or a PPO run
  whose seeds ``trials`` are evaluated."""

  name: str
  kind: str  # 'evolve' | 'train'
  config: Any
  labels: List[str]
  genomes: Optional[np.ndarray] = None  # (controllers, genome_size)
  trials: Optional[List[int]] = None  # the trial of each genome (a sweep's point), or the PPO seed
  run: Optional[pathlib.Path] = None
  recipe: Any = None  # the recipes.Recipe whose config() is ``config``


def _recipe(run: Optional[pathlib.Path], args, kind: Optional[str] = None):
  """The recipe of ``run`` (or of ``--preset``, which takes precedence) with ``--set`` after
  its own overrides."""
  from mjxswarm.experiments import presets, recipes

  if args.preset is not None:
    kind = presets.get(args.preset, kind).kind
    return recipes.Recipe(kind, args.preset, args.setting, tuple(args.set))
  if run is None:
    raise ValueError('no run directory: name the config with --preset (and --setting, --set)')
  recipe = recipes.Recipe.load(run)
  return dataclasses.replace(recipe, overrides=recipe.overrides + tuple(args.set))


def _recipe_config(run: pathlib.Path, args) -> Tuple[str, Any]:
  recipe = _recipe(run, args)
  return recipe.kind, recipe.config()


def _rows(spec: str, n: int, what: str) -> List[int]:
  """The indices ``'0,3'`` after a source's ``:`` (all ``n`` when empty)."""
  if not spec:
    return list(range(n))
  picks = spec.split(',')
  if not all(p.strip().isdigit() and int(p) < n for p in picks):
    raise ValueError(f'{what} {spec!r}: allowed 0..{n - 1}, or a comma list of them')
  return [int(p) for p in picks]


def best_by(run: pathlib.Path, column: str, among: Sequence[int]) -> int:
  """The trial (evolution) or seed (PPO) of ``among`` whose ``column`` of the run's metrics.csv
  has the highest mean over the last ``LAST_FRACTION`` of its generations (updates): the rows
  whose generation (update) is at least (1 - LAST_FRACTION) x the last one."""
  from mjxswarm import runio

  rows = runio.read_csv(run / 'metrics.csv')
  if not rows:
    raise ValueError(f'--best-by {column}: {run}/metrics.csv is missing or has no rows')
  header = list(rows[0])
  x, who = ('update', 'seed') if 'update' in header else ('generation', 'trial')
  if column not in header:
    raise ValueError(f'--best-by {column}: {run}/metrics.csv has no such column; columns: {", ".join(header)}')
  last = max(float(r[x]) for r in rows)
  values: dict = {}
  for r in rows:
    v = float(r[column]) if r[column] not in ('', None) else float('nan')
    if float(r[x]) >= (1.0 - LAST_FRACTION) * last and np.isfinite(v):
      values.setdefault(int(r[who]), []).append(v)
  means = {k: float(np.mean(values[k])) for k in among if k in values}
  if not means:
    raise ValueError(f'--best-by {column}: no finite value of {who}s {list(among)} in {run}/metrics.csv')
  return max(means, key=means.get)


def _evolve_sources(run: pathlib.Path, rows: str, recipe, args) -> Source:
  from mjxswarm.evo import seeding

  name, config = run.name, recipe.config()
  if args.population or args.top:
    pop = seeding.final_population(run, config)  # (trials, individuals, dim)
    trials = _rows(rows, pop.shape[0], f'{run}: trials')
    if args.best_by:
      trials = [best_by(run, args.best_by, trials)]
    labels = [f'{name}:{t}:{i}' for t in trials for i in range(pop.shape[1])]
    per = [t for t in trials for _ in range(pop.shape[1])]
    return Source(name, 'evolve', config, labels, pop[trials].reshape(-1, pop.shape[-1]), per, run, recipe)
  path = run / 'best_genomes.npy'
  if not path.is_file():
    raise ValueError(f'{run}: no best_genomes.npy (the run has not finished a chunk)')
  best = np.load(path)
  best = best.reshape(-1, best.shape[-1])
  trials = _rows(rows, len(best), f'{run}: trials')
  if args.best_by:
    trials = [best_by(run, args.best_by, trials)]
  return Source(name, 'evolve', config, [f'{name}:{t}' for t in trials], best[trials], trials, run, recipe)


def load_sources(args: argparse.Namespace) -> List[Source]:
  """The controllers named on the command line (raises ValueError saying which is wrong)."""
  from mjxswarm import runio
  from mjxswarm.experiments import presets, recipes

  out = []
  for spec in args.sources:
    head, _, rows = spec.partition(':')
    path = pathlib.Path(head)
    if path.is_dir():
      recipe = _recipe(path, args)
      if recipe.kind == 'train':
        config = recipe.config()
        seeds = _rows(rows, config.seeds, f'{path}: seeds')
        if args.best_by:
          seeds = [best_by(path, args.best_by, seeds)]
        labels = [f'{path.name}:{s}' for s in seeds]
        out.append(Source(path.name, 'train', config, labels, trials=seeds, run=path, recipe=recipe))
      else:
        out.append(_evolve_sources(path, rows, recipe, args))
    elif head.endswith('.npy'):
      if args.preset is None:
        raise ValueError(f'{spec}: a .npy file of genomes needs --preset (and --setting, --set) to say its config')
      presets.get(args.preset, 'evolve')
      recipe = recipes.Recipe('evolve', args.preset, args.setting, tuple(args.set))
      try:
        genomes, labels = runio.load_genomes(spec)
      except OSError as e:
        raise ValueError(f'{spec}: {e}') from None
      genomes = genomes.reshape(len(labels), -1)
      out.append(Source(path.stem, 'evolve', recipe.config(), list(labels), genomes, None, recipe=recipe))
    else:
      raise ValueError(f'{spec}: neither a run directory nor a .npy file')
  return out


# --------------------------------------------------------------------------- evaluate
class Series(NamedTuple):
  """One PPO policy's factors over time under one condition (``evaluate.reevaluate_policy``)."""

  label: str
  condition: Any  # evaluate.Condition
  recipe: Any  # recipes.Recipe of the evaluated config (the condition's overrides included)
  data: Dict[str, np.ndarray]  # {factor: (episodes, T)}, xy (episodes, T, robots, 2)


def _evaluate_source(src: Source, conds, ev, args) -> Tuple[list, List[Series]]:
  """(tables, series): the source's tables per condition; for a PPO run also each seed's
  factors over time."""
  from mjxswarm.analysis import evaluate
  from mjxswarm.evo import configs

  if src.kind == 'train':
    from mjxswarm.rl import train

    import jax

    state = train.load_run(src.config, src.run)
    tables, series = [], []
    for s, label in zip(src.trials, src.labels):
      pick = lambda x, s=s: x[s]
      for c in conds:
        t0 = time.perf_counter()
        tab, data = evaluate.reevaluate_policy(
          src.config,
          label,
          jax.tree.map(pick, state.net),
          jax.tree.map(pick, state.obs_stats),
          c,
          episodes=args.evaluations,
          seed=args.seed,
          steps=args.steps,
          rough=args.rough,
        )
        _log(f'{label} condition {c.label!r}: {args.evaluations} episodes in {time.perf_counter() - t0:.1f} s')
        tables.append(tab)
        recipe = dataclasses.replace(src.recipe, overrides=src.recipe.overrides + tuple(c.overrides))
        series.append(Series(label, c, recipe, data))
    return tables, series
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
  return tables, []


def _file_name(label: str) -> str:
  return re.sub(r'[^A-Za-z0-9._-]+', '_', label)


def save_series(path: PathLike, series: Series, seed: int, rough: bool) -> pathlib.Path:
  """Writes one policy's factors over time as ``.npz``: every array of ``series.data``, and as
  JSON text ``recipe`` (the evaluated config's), ``label``, ``condition``, with ``seed`` and
  ``rough``: what ``analyze figures --series`` draws (Ch7 Fig 7.7, 7.8)."""
  from mjxswarm.sim import physics

  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  np.savez_compressed(
    path,
    **{k: np.asarray(v) for k, v in series.data.items()},
    recipe=json.dumps(dataclasses.asdict(series.recipe)),
    label=series.label,
    condition=series.condition.label,
    seed=seed,
    rough=rough,
    control_dt=physics.CONTROL_DT,
  )
  return path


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
    if args.series and src.kind != 'train':
      raise ValueError(
        f'--series: {src.name} is an evolve source; series are recorded of PPO runs '
        '(an evolved genome: analyze record, then figures --recording)'
      )
    if args.rough and src.kind != 'train':
      raise ValueError(f'--rough: {src.name} is an evolve source; --rough is the rough task of a PPO run (D″)')
    for c in conds:
      if src.kind == 'evolve':
        evaluate.Reevaluator(args.evaluations).config_of(src.config, c, 1)
      else:
        _train_condition(src.config, c)
  out = pathlib.Path(args.out)
  try:
    out.mkdir(parents=True, exist_ok=True)
  except OSError as e:
    raise ValueError(f'--out {out}: {e.strerror or e}') from None
  ev = evaluate.Reevaluator(args.evaluations, args.seed, args.batch, log=_log)
  t0 = time.perf_counter()
  tables, series = [], []
  for src in sources:
    tabs, ser = _evaluate_source(src, conds, ev, args)
    tables += tabs
    series += ser
  wall = time.perf_counter() - t0
  result = table.concat(tables)
  csv = table.write_csv(out / 'evaluation.csv', result)
  written = []
  if args.series:
    for s in series:
      name = _file_name(s.label) + (f'_c{conds.index(s.condition)}' if len(conds) > 1 else '')
      written.append(save_series(out / 'series' / f'{name}.npz', s, args.seed, args.rough))
  meta = dict(
    sources=[
      dict(name=s.name, kind=s.kind, run=str(s.run) if s.run else None, controllers=len(s.labels)) for s in sources
    ],
    conditions=[dict(label=c.label, overrides=list(c.overrides)) for c in conds],
    evaluations=args.evaluations,
    seed=args.seed,
    set=list(args.set),
    rows=table.rows(result),
    flagged_rows=_flagged(result),
    series=[
      dict(file=str(w.relative_to(out)), controller=s.label, condition=s.condition.label)
      for w, s in zip(written, series)
    ],
    rough=bool(args.rough),
    wall_s=wall,
    timings=[t._asdict() for t in ev.timings],
    environment=runio.environment(_physics_backend(sources)),
  )
  runio.atomic_write(out / 'evaluation.json', json.dumps(runio.plain(meta), indent=2))
  if meta['flagged_rows']:
    _log(
      f"warning: {meta['flagged_rows']} of {table.rows(result)} evaluations flagged by the physics "
      '(physics_ok = 0, total = NaN; the flags column names the bits: mjxswarm.sim.physics.FLAG_NAMES)'
    )
  _log(f'{table.rows(result)} rows in {wall:.1f} s -> {csv}')
  print(csv)
  for w in written:
    print(w)
  return 0


def _train_condition(config, condition):
  """``config`` (a PPO run's) under ``condition``; ValueError naming the condition."""
  from mjxswarm.rl import train

  try:
    return train.apply_overrides(config, list(condition.overrides))
  except ValueError as e:
    raise ValueError(f'condition {condition.label!r}: {e}') from None


def _flagged(t) -> int:
  """Rows whose scene the physics flagged (NaN, a budget overflow), or whose policy episode was."""
  if 'physics_ok' in t:
    return int(np.sum(np.asarray(t['physics_ok']) < 1))
  return int(np.sum(np.asarray(t.get('flagged', [])) > 0))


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
  if args.paired:
    res['paired'] = stats.pairwise_paired(
      t, args.value, args.group, pair=args.paired, by=args.by, correction=args.correction, alpha=args.alpha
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


# --------------------------------------------------------------------------- recordings
RECORDING_KEYS = ('qpos', 'leds', 'terms', 'flags', 'recipe', 'trial', 'seed', 'steps', 'genome', 'label')
"""What ``analyze record`` writes: qpos (T+1, nq), leds (T+1, N, 2), terms (JSON), flags, the
recipe (JSON), trial (-1: a genome file's), seed, steps, the genome and its label."""


def _narrow(config, trial: int):
  """The sweep-free config of ``trial`` (``config`` itself without a sweep)."""
  from mjxswarm.evo import configs

  return configs.trial_config(config, trial) if config.sweep and trial >= 0 else config


def _among(text: Optional[str], n: int) -> Optional[Tuple[int, int]]:
  if text is None:
    return None
  lo, colon, hi = text.partition(':')
  if not (colon and lo.strip().isdigit() and hi.strip().isdigit() and 0 <= int(lo) < int(hi) <= n):
    raise ValueError(f'--among {text!r}: expected LO:HI with 0 <= LO < HI <= {n} (the run has {n} trials)')
  return int(lo), int(hi)


def _trial_genome(run: pathlib.Path, config, trial: Optional[int], among: Optional[str] = None):
  """(trial, its config, genome): the best-so-far genome of ``trial`` (None: the trial with the
  best best-so-far fitness, among trials LO..HI-1 with ``among='LO:HI'``)."""
  path = run / 'best_genomes.npy'
  if not path.is_file():
    raise ValueError(f'{run}: no best_genomes.npy (the run has not finished a chunk)')
  best = np.load(path)
  best = best.reshape(-1, best.shape[-1])
  span = _among(among, len(best))
  if trial is None:
    if not (run / 'best_fitness.npy').is_file():
      raise ValueError(f'{run}: no best_fitness.npy to pick the best trial from; name one with --trial')
    fit = np.load(run / 'best_fitness.npy').reshape(-1).astype(float)
    lo, hi = span or (0, len(fit))
    trial = lo + int(np.argmax(np.where(np.isfinite(fit[lo:hi]), fit[lo:hi], -np.inf)))
  if not 0 <= trial < len(best):
    raise ValueError(f'--trial {trial}; allowed 0..{len(best) - 1}')
  return trial, _narrow(config, trial), best[trial]


def _genome_to_record(args) -> Tuple[Any, Any, int, np.ndarray, str]:
  """(recipe, sweep-free config, trial, genome, label) of ``record``/``video``'s source."""
  from mjxswarm import runio

  head = args.source.partition(':')[0]
  path = pathlib.Path(head)
  if path.is_dir():
    recipe = _recipe(path, args)
    if recipe.kind != 'evolve':
      raise ValueError(
        f'{path}: a {recipe.kind} run; recordings are of evolved genomes (a PPO policy: analyze evaluate --series)'
      )
    trial, cfg, genome = _trial_genome(path, recipe.config(), args.trial, args.among)
    return recipe, cfg, trial, genome, f'{path.name}:{trial}'
  if head.endswith('.npy'):
    if args.preset is None:
      raise ValueError(f'{args.source}: a .npy genome needs --preset (and --setting, --set) to say its config')
    if args.trial is not None or args.among is not None:
      raise ValueError('--trial/--among pick a run directory\'s trial; pick a row of a .npy file as FILE.npy:ROW')
    recipe = _recipe(None, args, 'evolve')
    try:
      genomes, labels = runio.load_genomes(args.source)
    except OSError as e:
      raise ValueError(f'{args.source}: {e}') from None
    if len(labels) != 1:
      raise ValueError(f'{args.source}: {len(labels)} genomes; record one (FILE.npy:ROW)')
    config = recipe.config()
    return recipe, _narrow(config, 0), -1, np.asarray(genomes).reshape(-1), labels[0]
  raise ValueError(f'{args.source}: neither a run directory nor a .npy file')


def _replay(args):
  """Replays ``args.source``'s genome: (recipe, config, trial, label, genome, qpos, leds, terms, flags)."""
  import jax

  from mjxswarm.evo import program

  recipe, cfg, trial, genome, label = _genome_to_record(args)
  t0 = time.perf_counter()
  qpos, leds, terms, flags = program.Replay(cfg, steps=args.steps)(genome, jax.random.key(args.seed))
  _log(f'{label}: {len(qpos) - 1} steps replayed in {time.perf_counter() - t0:.1f} s (compilation included)')
  return recipe, cfg, trial, label, genome, qpos, leds, terms, flags


def cmd_record(args: argparse.Namespace) -> int:
  """One replay of an evolved genome, saved for figures and videos made elsewhere."""
  out = pathlib.Path(args.out)
  if out.suffix != '.npz':
    raise ValueError(f'--out {out}: a recording is an .npz file')
  recipe, cfg, trial, label, genome, qpos, leds, terms, flags = _replay(args)
  out.parent.mkdir(parents=True, exist_ok=True)
  np.savez_compressed(
    out,
    qpos=qpos,
    leds=leds,
    terms=json.dumps(terms),
    flags=flags,
    recipe=json.dumps(dataclasses.asdict(recipe)),
    trial=trial,
    seed=args.seed,
    steps=len(qpos) - 1,
    genome=np.asarray(genome, np.float32),
    label=label,
  )
  _log(f'{label}: flags {flags}; ' + ', '.join(f'{k} {v:.4g}' for k, v in sorted(terms.items())))
  print(out)
  return 0


class Recorded(NamedTuple):
  """A recording read back: its arrays, its sweep-free config and the scene it ran in."""

  name: str  # the file's stem
  label: str
  data: Dict[str, Any]  # the .npz's entries (JSON text decoded: terms, recipe)
  config: Any
  scene: Any  # mjxswarm.sim.scene.Scene (C MuJoCo model and index; nothing compiled)


def _stored_recipe(path: pathlib.Path, z, args, kind: str):
  from mjxswarm.experiments import recipes

  if args.preset is not None:
    return _recipe(None, args, kind)
  if 'recipe' not in z:
    raise ValueError(f'{path}: holds no recipe; name its config with --preset (and --setting, --set)')
  recipe = recipes.Recipe(**json.loads(str(z['recipe'])))
  if recipe.kind != kind:
    raise ValueError(f'{path}: the recipe of a {recipe.kind} run; expected a {kind} run\'s')
  return dataclasses.replace(recipe, overrides=recipe.overrides + tuple(args.set))


def _npz(path: PathLike, need: Sequence[str], what: str) -> Tuple[pathlib.Path, Dict[str, Any]]:
  path = pathlib.Path(path)
  try:
    with np.load(path, allow_pickle=False) as z:
      data = {k: z[k] for k in z.files}
  except (OSError, ValueError) as e:
    raise ValueError(f'{path}: not readable as .npz ({e})') from None
  missing = [k for k in need if k not in data]
  if missing:
    raise ValueError(f'{path}: no {", ".join(missing)}; not {what}')
  return path, data


def read_recording(path: PathLike, args: argparse.Namespace) -> Recorded:
  """A recording of ``analyze record`` (or any .npz with qpos, and leds; ``--preset``
  names the config of one without a recipe), with its scene rebuilt from the recipe."""
  from mjxswarm.sim import scene as scene_lib

  path, z = _npz(path, ('qpos',), 'a recording (analyze record writes one)')
  recipe = _stored_recipe(path, z, args, 'evolve')
  trial = int(z['trial']) if 'trial' in z else -1
  config = _narrow(recipe.config(), trial)
  sc = scene_lib.build_scene(config.stages[-1].scene)
  if z['qpos'].ndim != 2 or z['qpos'].shape[1] != sc.model.nq:
    raise ValueError(
      f'{path}: qpos of shape {z["qpos"].shape}; its config\'s scene has nq = {sc.model.nq} (another --preset/--set?)'
    )
  for k in ('terms', 'recipe'):
    if k in z:
      z[k] = json.loads(str(z[k]))
  label = str(z['label']) if 'label' in z else path.stem
  return Recorded(path.stem, label, z, config, sc)


def read_series(path: PathLike, args: argparse.Namespace) -> Recorded:
  """A policy's factors over time (``analyze evaluate --series``), with the scene its
  episodes ran in (the rough task's with ``rough``)."""
  from mjxswarm.analysis import evaluate
  from mjxswarm.sim import scene as scene_lib

  path, z = _npz(path, ('xy',) + evaluate.FACTORS, 'a series (analyze evaluate --series writes one)')
  config = _stored_recipe(path, z, args, 'train').config()
  task = config.rough_task if bool(z.get('rough', False)) and config.rough_task is not None else config.task
  sc = scene_lib.build_scene(task.scene)
  label = str(z['label']) if 'label' in z else path.stem
  return Recorded(path.stem, label, z, config, sc)


# --------------------------------------------------------------------------- figures
def _marks(text: Optional[str]) -> Optional[List[int]]:
  if text is None:
    return None
  try:
    marks = [int(v) for v in text.split(',') if v.strip()]
  except ValueError:
    raise ValueError(f'--marks {text!r}: expected steps, e.g. 400,800') from None
  if any(m < 0 for m in marks):
    raise ValueError(f'--marks {text!r}: steps are >= 0')
  return marks


def _recording_figures(recs: List[Recorded], out: pathlib.Path, marks) -> List[pathlib.Path]:
  """Per recording its robots' paths over the arena and a heat map; the torso roll and pitch
  of every recording over time (mean ± sd over its robots); recordings.csv: per recording
  and robot the path's end, the torso's steadiness, flipped (|roll| or |pitch| past 90°),
  the flags and the fitness terms."""
  from mjxswarm.analysis import figures, table, torso

  written, rows, axes = [], [], None
  for r in recs:
    qpos = np.asarray(r.data['qpos'])
    roots = np.asarray(r.scene.index.root_qpos)
    xy = torso.torso_xy(qpos, roots)
    model = r.scene.model
    written.append(
      figures.trajectories(xy, out / f'{r.name}_trajectories.png', model=model, every=marks, title=r.label)
    )
    written.append(figures.heat_map(xy, out / f'{r.name}_heat_map.png', model=model, title=f'{r.label}: occupancy'))
    rp = np.stack([torso.torso_roll_pitch(qpos, int(k)) for k in roots])  # (robots, T, 2)
    axes = figures.factor_series(
      {'torso roll (deg)': rp[..., 0], 'torso pitch (deg)': rp[..., 1]}, label=r.name, ax=axes, columns=2
    )
    terms = r.data.get('terms', {})
    for i, k in enumerate(roots):
      row = dict(recording=r.name, controller=r.label, robot=i, flags=int(r.data.get('flags', 0)))
      row.update(torso.torso_stats(qpos, int(k)))
      row['flipped'] = int(np.abs(rp[i]).max() > 90.0)
      row.update({t: float(v) for t, v in sorted(terms.items())})
      rows.append(row)
  if axes is not None:
    axes = axes if isinstance(axes, list) else [axes]
    axes[0].figure.suptitle('torso roll and pitch (mean ± sd over robots)', fontsize=10)
    path = out / 'torso.png'
    axes[0].figure.savefig(path, dpi=figures.DPI)
    written.append(path)
    cols = list(dict.fromkeys(k for row in rows for k in row))
    text = ('recording', 'controller')
    t = table.make_table({c: [row.get(c, '' if c in text else np.nan) for row in rows] for c in cols})
    written.append(table.write_csv(out / 'recordings.csv', t))
  return written


def _series_figures(sers: List[Recorded], out: pathlib.Path, marks, episodes: int) -> List[pathlib.Path]:
  """Per series its first ``episodes`` episodes' paths over the arena (Ch7 Fig 7.7) and a heat
  map of all; factors.png: the measurement factors over time of every series, mean ± sd
  over its episodes (Fig 7.8)."""
  from mjxswarm.analysis import evaluate, figures

  written, axes = [], None
  for s in sers:
    xy = np.transpose(np.asarray(s.data['xy'], float), (0, 2, 1, 3))  # (episodes, robots, T, 2)
    model = s.scene.model
    shown = xy[:episodes]
    written.append(
      figures.trajectories(
        shown,
        out / f'{s.name}_trajectories.png',
        model=model,
        every=marks,
        labels=[f'episode {e}' for e in range(len(shown))],
        title=s.label,
      )
    )
    written.append(figures.heat_map(xy, out / f'{s.name}_heat_map.png', model=model, title=f'{s.label}: occupancy'))
    axes = figures.factor_series({f: s.data[f] for f in evaluate.FACTORS}, label=s.name, ax=axes)
  if axes is not None:
    axes[0].figure.suptitle('measurement factors (mean ± sd over episodes)', fontsize=10)
    path = out / 'factors.png'
    axes[0].figure.savefig(path, dpi=figures.DPI)
    written.append(path)
  return written


def cmd_figures(args: argparse.Namespace) -> int:
  """Curves of run directories, box plots of a table (with its pairwise tests), paths, heat
  maps and torso attitude of recordings, factors over time of PPO series."""
  from mjxswarm.analysis import figures, stats, table

  if not (args.sources or args.recording or args.series):
    raise ValueError('nothing to draw: give run directories, .csv tables, --recording or --series')
  runs = [pathlib.Path(s) for s in args.sources if pathlib.Path(s).is_dir()]
  tables = [pathlib.Path(s) for s in args.sources if s.endswith('.csv')]
  other = [s for s in args.sources if pathlib.Path(s) not in runs + tables]
  if other:
    raise ValueError(f'{other[0]}: neither a run directory nor a .csv table')
  marks = _marks(args.marks)
  recs = [read_recording(p, args) for p in args.recording]  # read (and checked) before drawing
  sers = [read_series(p, args) for p in args.series]
  for name in [r.name for r in recs] + [s.name for s in sers]:
    if ([r.name for r in recs] + [s.name for s in sers]).count(name) > 1:
      raise ValueError(f'--recording/--series: two files named {name}.npz; their figures would overwrite each other')
  out = pathlib.Path(args.out)
  out.mkdir(parents=True, exist_ok=True)
  written = []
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
  written += _recording_figures(recs, out, marks)
  written += _series_figures(sers, out, marks, args.episodes)
  for w in written:
    print(w)
  return 0


# --------------------------------------------------------------------------- video
def _size(text: str) -> Tuple[int, int]:
  w, x, h = text.lower().partition('x')
  if not (x and w.isdigit() and h.isdigit() and int(w) > 0 and int(h) > 0):
    raise ValueError(f'--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 640x360')
  return int(w), int(h)


def render_recording(
  scene: Any,
  qpos: np.ndarray,
  leds: Optional[np.ndarray],
  paths: Sequence[PathLike],
  camera: str = 'swarm',
  every: int = 1,
  size: Tuple[int, int] = (640, 360),
  per_row: int = 4,
  **camera_overrides: Any,
) -> Tuple[int, float]:
  """Draws a recorded rollout (``qpos`` (T, nq), ``leds`` (T, N, 2) of ``scene``) a frame every
  ``every`` steps into each of ``paths``: ``.mp4`` (real time, 30 / every fps), ``.gif`` (every
  second frame at the same pace, at most 320 px wide) or ``.png`` (an image strip, ``per_row``
  frames a row, the last row padded white).  Each frame is drawn once.  Returns (frames, fps)."""
  from mjxswarm.analysis import video
  from mjxswarm.sim import physics, render

  kinds = [pathlib.Path(p).suffix.lower() for p in paths]
  for p, k in zip(paths, kinds):
    if k not in video.FORMATS + ('.png',):
      raise ValueError(f'path={str(p)!r}: suffix {k!r}; allowed: {list(video.FORMATS + (".png",))}')
  if isinstance(per_row, bool) or not isinstance(per_row, int) or per_row < 1:
    raise ValueError(f'per_row={per_row!r}; must be an int >= 1')
  fps = 1.0 / (every * physics.CONTROL_DT)
  writers = [
    video.VideoWriter(p, fps, stride=2, max_width=320) if k == '.gif' else video.VideoWriter(p, fps)
    for p, k in zip(paths, kinds)
    if k != '.png'
  ]
  strip: List[np.ndarray] = [] if '.png' in kinds else None
  frames = 0
  try:
    for frame in video.rollout_frames(scene, qpos, leds, camera, every, size, **camera_overrides):
      for w in writers:
        w.append(frame)
      if strip is not None:
        strip.append(frame)
      frames += 1
  except BaseException:
    for w in writers:
      w.discard()
    raise
  for w in writers:
    w.close()
  if strip is not None:
    blank = np.full_like(strip[0], 255)
    strip += [blank] * (-len(strip) % per_row)
    rows = [render.render_strip(strip[i : i + per_row], axis=1) for i in range(0, len(strip), per_row)]
    for p, k in zip(paths, kinds):
      if k == '.png':
        pathlib.Path(p).parent.mkdir(parents=True, exist_ok=True)
        render.render_strip(rows, p, axis=0)
  return frames, fps


def cmd_video(args: argparse.Namespace) -> int:
  """An mp4, GIF or image strip of an evolved genome's replay (or of a recording)."""
  if (args.source is None) == (args.recording is None):
    raise ValueError('give a RUN_DIR (or FILE.npy) to replay, or --recording FILE.npz; one of them')
  size = _size(args.size)
  out = pathlib.Path(args.out)
  paths = [out] + ([out.with_suffix('.gif')] if args.gif else [])
  if args.recording is not None:
    if args.trial is not None or args.among is not None or args.steps is not None:
      raise ValueError('--trial/--among/--steps choose a replay; a --recording is drawn as it was recorded')
    rec = read_recording(args.recording, args)
    scene, qpos, leds, label = rec.scene, rec.data['qpos'], rec.data.get('leds'), rec.label
    terms, flags = rec.data.get('terms', {}), int(rec.data.get('flags', 0))
  else:
    from mjxswarm.sim import scene as scene_lib

    _, cfg, _, label, _, qpos, leds, terms, flags = _replay(args)
    scene = scene_lib.build_scene(cfg.stages[-1].scene)
  stop = len(qpos) if args.stop is None else min(args.stop, len(qpos))
  if not 0 <= args.start < stop:
    raise ValueError(f'--start {args.start} / --stop {args.stop}: allowed 0 <= start < stop <= {len(qpos)}')
  qpos = np.asarray(qpos)[args.start : stop]
  leds = None if leds is None else np.asarray(leds)[args.start : stop]
  overrides = {k: getattr(args, k) for k in ('azimuth', 'elevation', 'distance') if getattr(args, k) is not None}
  frames, fps = render_recording(scene, qpos, leds, paths, args.camera, args.every, size, args.per_row, **overrides)
  _log(f'{label}: {frames} frames at {fps:g} fps; terms {terms}; flags {flags}')
  for path in paths:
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
  if args.video and recipe.kind != 'evolve':
    raise ValueError(f'--video: {run} is a {recipe.kind} run; videos are of evolved genomes (an evolve run)')
  if args.rough and recipe.kind != 'train':
    raise ValueError(f'--rough: {run} is an {recipe.kind} run; --rough is the rough task of a PPO run (D″)')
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
  tables, series = _evaluate_source(src, conds, ev, args)
  result = table.concat(tables)
  table.write_csv(out / 'evaluation.csv', result)
  value = 'total' if recipe.kind == 'evolve' else 'return'
  group, by = ('controller', None) if len(conds) == 1 else ('condition', 'controller')
  res = stats.compare(result, value, group, by=by, reference=args.reference)
  if len(set(result['controller'])) > 1:  # every controller ran on the same placements: paired
    res['paired'] = stats.pairwise_paired(
      result, value, 'controller', pair='evaluation', by='condition' if len(conds) > 1 else None
    )
  md += [
    '## Re-evaluation',
    '',
    f'{args.evaluations} fresh placements (seed {args.seed}) per controller and condition; '
    f'conditions: {", ".join(c.label for c in conds)}. Table: [evaluation.csv](evaluation.csv).',
    '',
  ]
  for name in ('describe', 'kruskal', 'pairwise', 'paired', 'count'):
    if name in res:
      md += [f'### {name}', '', stats.markdown(res[name]), '']
  figures.box_plot(result, value, group, by=by, pairwise=res['pairwise'], out=out / 'box.png')
  md += ['![box plot](box.png)', '']
  md += ['## Pictures', '']
  first = table.where(result, condition=conds[0].label)  # the best under the first condition
  means = {lab: np.nanmean(table.where(first, controller=lab)[value]) for lab in src.labels}
  best_label = max(means, key=lambda k: -np.inf if not np.isfinite(means[k]) else means[k])
  if recipe.kind == 'evolve':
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
      paths = [out / 'replay.mp4', out / 'replay.gif']
      frames, fps = render_recording(rep.env.scene, qpos, leds, paths)
      md += [f'Video: [replay.mp4](replay.mp4) ({frames} frames, {fps:g} fps), ![replay](replay.gif)', '']
  else:
    from mjxswarm.sim import scene as scene_lib

    best = next(s for s in series if s.label == best_label and s.condition == conds[0])
    save_series(out / 'series.npz', best, args.seed, args.rough)
    cfg = _train_condition(src.config, conds[0])
    task = cfg.rough_task if args.rough and cfg.rough_task is not None else cfg.task
    shown = Recorded('policy', best_label, best.data, cfg, scene_lib.build_scene(task.scene))
    _series_figures([shown], out, None, 3)
    md += [
      f'`{best_label}` (best mean {value} {means[best_label]:.4g}) in its {args.evaluations} episodes under '
      f'{conds[0].label!r}: the measurement factors over time (mean ± sd over the episodes; Ch7 Fig 7.8), the '
      'paths of its first episodes (Fig 7.7) and where the robots were. Series: [series.npz](series.npz).',
      '',
      '![factors](factors.png)',
      '',
      '![trajectories](policy_trajectories.png) ![heat map](policy_heat_map.png)',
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
  if args.rough:
    tail.append('--rough')
  return tail


# --------------------------------------------------------------------------- parser
def _config_args(p: argparse.ArgumentParser, what: str) -> None:
  p.add_argument('--preset', default=None, help=f'the config of {what} (instead of a recipe.json)')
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
    '--best-by',
    default=None,
    metavar='COLUMN',
    help='of each run only the trial/seed with the highest mean metrics.csv COLUMN over the last 20 %% of its run',
  )
  e.add_argument(
    '--vary', action='append', default=[], metavar='KEY=V1,V2,...', help='conditions: the product of all --vary'
  )
  e.add_argument('--fixed', action='append', default=[], metavar='KEY=VALUE', help='an override of every condition')
  e.add_argument(
    '--evaluations', type=int, default=100, help='K placements (PPO: episodes) per controller and condition'
  )
  e.add_argument('--seed', type=int, default=0, help='the seed of the placements')
  e.add_argument('--batch', type=int, default=None, help='controllers per compiled call (memory)')
  e.add_argument('--series', action='store_true', help='PPO runs: also OUT/series/<policy>.npz, the factors over time')
  e.add_argument('--rough', action='store_true', help='PPO runs of setting D″: evaluate on its rough task')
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
  f.add_argument('--x', default=None, choices=['generation', 'stage_generation', 'update'])
  f.add_argument('--value', default='total', help='the column of the box plots')
  f.add_argument('--group', default='condition')
  f.add_argument('--by', default=None)
  f.add_argument('--correction', default='bonferroni', choices=['bonferroni', 'holm', 'none'])
  f.add_argument(
    '--recording', action='append', default=[], metavar='FILE.npz', help='paths, heat map and torso of a recording'
  )
  f.add_argument(
    '--series', action='append', default=[], metavar='FILE.npz', help='paths, heat map and factors of a PPO series'
  )
  f.add_argument('--marks', default=None, metavar='S1,S2,...', help='mark every path at these steps')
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
  for name in ('evaluations', 'batch', 'top', 'screen_evaluations', 'steps', 'every', 'per_row', 'episodes'):
    v = getattr(args, name, None)
    if v is not None and v < 1:
      p.error(f'argument --{name.replace("_", "-")}: {v}; must be >= 1')
  for name in ('seed', 'start', 'trial'):
    v = getattr(args, name, None)
    if v is not None and v < 0:
      p.error(f'argument --{name}: {v}; must be >= 0')
  if getattr(args, 'top', None) and getattr(args, 'population', False):
    p.error('argument --top: not allowed with --population')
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
