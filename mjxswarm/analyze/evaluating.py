"""``mjxswarm analyze evaluate`` and ``compare``: re-evaluation tables and their statistics."""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import re
import time
from typing import Any, Dict, List, NamedTuple, Sequence, Tuple

import numpy as np
from mjxswarm.analyze.common import PathLike, Source, load_sources, log


# --------------------------------------------------------------------------- evaluate
class Series(NamedTuple):
  """One PPO policy's factors over time under one condition (``evaluate.reevaluate_policy``)."""

  label: str
  condition: Any  # evaluate.Condition
  recipe: Any  # recipes.Recipe of the evaluated config (the condition's overrides included)
  data: Dict[str, np.ndarray]  # {factor: (episodes, T)}, xy (episodes, T, robots, 2)


def evaluate_source(src: Source, conds: Sequence[Any], ev: Any, args: argparse.Namespace) -> Tuple[list, List[Series]]:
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
        log(f'{label} condition {c.label!r}: {args.evaluations} episodes in {time.perf_counter() - t0:.1f} s')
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

  scr = evaluate.Reevaluator(args.screen_evaluations, args.seed + 1, args.batch, log=log)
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
        evaluate.policy_config(src.config, c)
  out = pathlib.Path(args.out)
  try:
    out.mkdir(parents=True, exist_ok=True)
  except OSError as e:
    raise ValueError(f'--out {out}: {e.strerror or e}') from None
  ev = evaluate.Reevaluator(args.evaluations, args.seed, args.batch, log=log)
  t0 = time.perf_counter()
  tables, series = [], []
  for src in sources:
    tabs, ser = evaluate_source(src, conds, ev, args)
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
    log(
      f"warning: {meta['flagged_rows']} of {table.rows(result)} evaluations flagged by the physics "
      '(physics_ok = 0, total = NaN; the flags column names the bits: mjxswarm.sim.physics.FLAG_NAMES)'
    )
  log(f'{table.rows(result)} rows in {wall:.1f} s -> {csv}')
  print(csv)
  for w in written:
    print(w)
  return 0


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
