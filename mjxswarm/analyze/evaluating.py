"""``mjxswarm analyze evaluate`` and ``compare``: re-evaluation tables and their statistics."""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import re
import time
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from mjxswarm.analyze.common import PathLike, Source, load_sources, log, per_rows, read_tables


# --------------------------------------------------------------------------- evaluate
class Series(NamedTuple):
  """One PPO policy's factors over time under one condition (``evaluate.reevaluate_policy``)."""

  label: str
  condition: Any  # evaluate.Condition
  recipe: Any  # recipes.Recipe of the evaluated config (the condition's overrides included)
  data: Dict[str, np.ndarray]  # {factor: (episodes, T)}, xy (episodes, T, robots, 2)


def evaluate_source(src: Source, conds: Sequence[Any], ev: Any, args: argparse.Namespace) -> Tuple[list, List[Series]]:
  """(tables, series): the source's tables per condition; for a PPO run also each seed's
  factors over time.  A PPO policy is evaluated with its training's reward setting (the
  table's ``setting`` column)."""
  from mjxswarm.analysis import evaluate

  if src.kind == 'train':
    from mjxswarm.rl import train

    import jax

    programs = train.Programs(src.config)  # one env for the checkpoint's and the untrained policies' shapes
    net, obs_stats, update = train.load_policy(src.config, src.run, programs)
    seeds = np.asarray(src.trials)
    pick = lambda x: x[seeds]
    labels, trial_of = list(src.labels), dict(zip(src.labels, src.trials))
    nets, stats, updates = [jax.tree.map(pick, net)], [jax.tree.map(pick, obs_stats)], [update] * len(seeds)
    settings = [src.config.training_settings[s] for s in src.trials]
    if getattr(args, 'untrained', False):  # each seed's policy before its first update
      net0, stats0 = train.initial_policy(src.config, programs)
      labels += [f'{label}:untrained' for label in src.labels]
      trial_of.update(zip(labels[len(src.labels) :], src.trials))
      nets.append(jax.tree.map(pick, net0))
      stats.append(jax.tree.map(pick, stats0))
      updates += [0] * len(seeds)
      settings += settings
    stack = lambda *xs: jax.numpy.concatenate(xs)
    nets, stats = jax.tree.map(stack, *nets), jax.tree.map(stack, *stats)
    tables, series = [], []
    for c in conds:
      results = evaluate.reevaluate_policies(
        src.config,
        labels,
        nets,
        stats,
        c,
        episodes=args.evaluations,
        seed=args.seed,
        steps=args.steps,
        rough=args.rough,
        updates=updates,
        batch=args.batch,
        log=log,
        settings=settings,
      )
      recipe = dataclasses.replace(src.recipe, overrides=src.recipe.overrides + tuple(c.overrides))
      for label, (tab, data) in zip(labels, results):
        tables.append(_with_trial(tab, trial_of))  # the PPO seed, trained or not
        series.append(Series(label, c, recipe, data))
    return tables, series
  tables = []
  for job in evolve_jobs(src, conds, args):
    tables += run_job(job, ev)
  return tables, []


class Job(NamedTuple):
  """Evolved controllers to evaluate under one config and one condition list: one source's
  sweep point, or (:func:`merge_jobs`) several sources of the same config."""

  config: Any
  labels: List[str]
  genomes: np.ndarray
  conds: List[Any]
  trial_of: Dict[str, int]
  point: Optional[str]  # the sweep point of a swept run (its ``sweep`` column), else None
  gen_of: Optional[Dict[str, int]]  # with --initial: each genome's generation


def evolve_jobs(src: Source, conds: Sequence[Any], args: argparse.Namespace) -> List[Job]:
  """The jobs of an evolve source: one per sweep point (each trial is evaluated with its own
  point's params), under ``--steps``, after the ``--top K`` screening."""
  from mjxswarm.evo import configs

  groups = {}  # sweep point -> indices
  for i, t in enumerate(src.trials or [0] * len(src.labels)):
    key = configs.sweep_label(configs.trial_point(src.config, t)) if src.trials is not None else ''
    groups.setdefault(key, (t, []))[1].append(i)
  trial_of = dict(zip(src.labels, src.trials if src.trials is not None else [-1] * len(src.labels)))
  gen_of = None if src.generation is None else dict(zip(src.labels, src.generation))
  jobs = []
  for point, (trial, idx) in groups.items():
    cfg = configs.trial_config(src.config, trial) if src.trials is not None else src.config
    if args.steps is not None:
      cfg = configs.apply_overrides(cfg, [f'steps={args.steps}'])
    labels = [src.labels[i] for i in idx]
    genomes = src.genomes[idx]
    if args.top:
      labels, genomes = _screen(cfg, labels, genomes, src.trials, idx, args)
    jobs.append(Job(cfg, labels, genomes, list(conds), trial_of, point if src.config.sweep else None, gen_of))
  return jobs


def merge_jobs(jobs: Sequence[Job]) -> List[Job]:
  """``jobs`` with those of one config, one condition list, one sweep point and distinct
  labels joined into one (in order of first appearance): their controllers share each
  condition's program calls, so a flexibility test of three settings' best genomes runs as
  one batch of all of them per terrain instead of one per setting.  Rows are the same
  evaluations (the placements come from the seed alone); only the batch is larger."""
  out: List[Job] = []
  where: Dict[str, int] = {}
  for job in jobs:
    key = repr((job.config, [(c.label, c.overrides) for c in job.conds], job.point, job.gen_of is None))
    i = where.get(key)
    if i is not None and not set(out[i].labels) & set(job.labels):
      a = out[i]
      out[i] = a._replace(
        labels=a.labels + job.labels,
        genomes=np.concatenate([a.genomes, job.genomes]),
        trial_of={**a.trial_of, **job.trial_of},
        gen_of=None if a.gen_of is None else {**a.gen_of, **job.gen_of},
      )
    else:
      where[key] = len(out)
      out.append(job)
  return out


def run_job(job: Job, ev: Any) -> list:
  """The tables of ``job``, one per condition, with the trial (and sweep, generation) columns."""
  tables = []
  for c in job.conds:
    tab = _with_trial(ev(job.config, job.labels, job.genomes, c), job.trial_of, job.point)
    if job.gen_of is not None:
      after = 'sweep' if 'sweep' in tab else 'trial'
      tab = _insert_after(
        tab, after, 'generation', np.asarray([job.gen_of[str(k)] for k in tab['controller']], np.int64)
      )
    tables.append(tab)
  return tables


def identical_evaluations(t: Dict[str, np.ndarray]) -> List[Dict[str, str]]:
  """The (controller, condition) pairs whose evaluations (two or more) gave equal rows: every
  score and measurement (``total``, ``x_final``, ...) the same.  A placement without
  randomness replays one scene, and such rows are not independent samples for a test."""
  from mjxswarm.analysis import table

  labels = {'controller', 'condition', 'evaluation', 'seed', 'trial', 'generation', 'update', 'sweep', 'setting'}
  out = []
  for (c, k), sub in table.group_by(t, ['controller', 'condition']):
    values = [
      np.asarray(v, np.float64) for n, v in sub.items() if n not in labels and np.asarray(v).dtype.kind in 'fiub'
    ]
    if table.rows(sub) > 1 and values and all(np.array_equal(v, np.full_like(v, v[0]), equal_nan=True) for v in values):
      out.append(dict(controller=str(c), condition=str(k)))
  return out


def evaluation_checks(t: Dict[str, np.ndarray], policies: bool) -> Dict[str, Any]:
  """What evaluation.json records of a re-evaluation table's soundness: ``flagged_rows``,
  ``nonfinite_factor_rows`` (of PPO policies' episodes, ``policies``; else None) and
  ``identical_evaluations``."""
  return dict(
    flagged_rows=flagged_rows(t),
    nonfinite_factor_rows=nonfinite_factor_rows(t) if policies else None,
    identical_evaluations=identical_evaluations(t),
  )


def evaluation_warnings(t: Dict[str, np.ndarray], meta: Dict[str, Any]) -> List[str]:
  """What a reader of a re-evaluation table must know before testing it, one sentence each:
  evaluations flagged by the physics, PPO episodes with a non-finite measurement factor, and
  (controller, condition) pairs whose evaluations replayed one scene (``meta``: the
  :func:`evaluation_checks` of ``t``, as evaluation.json holds them).  ``analyze evaluate``
  logs them; ``analyze report`` also puts them on its page."""
  from mjxswarm.analysis import table

  n = table.rows(t)
  out = []
  if meta.get('flagged_rows'):
    out.append(
      f"{meta['flagged_rows']} of {n} evaluations flagged by the physics "
      '(physics_ok = 0, total = NaN; the flags column names the bits: mjxswarm.sim.physics.FLAG_NAMES)'
    )
  if meta.get('nonfinite_factor_rows'):
    out.append(
      f"{meta['nonfinite_factor_rows']} of {n} unflagged episodes have a "
      'non-finite measurement factor (n_largest_cluster, mean_x, d_major, d_minor or their episode means)'
    )
  same = meta.get('identical_evaluations') or []
  if same:
    k = max(table.rows(sub) for _, sub in table.group_by(t, ['controller', 'condition']))
    out.append(
      f'all {k} evaluations gave equal rows for {len(same)} of '
      f"{len(set(zip(t['controller'], t['condition'])))} (controller, condition) pairs (e.g. "
      f"{same[0]['controller']} under {same[0]['condition']}): their placements are one scene (no heading "
      'spread or jitter, scene.placement), so a test over these rows counts one scene many times; '
      'compare across trials (compare --per controller) or vary the placement'
    )
  return out


def _with_trial(
  t: Dict[str, np.ndarray], trial_of: Dict[str, int], sweep: Optional[str] = None
) -> Dict[str, np.ndarray]:
  """``t`` with a ``trial`` column after ``controller``: each controller's evolution trial
  (-1 for genomes of a file), what Table 3.3's rows count by (``compare --count-by trial``);
  of a PPO policy, its seed (``compare --group update --by trial``: trained against untrained
  per seed).  ``sweep``: the trials' sweep point (metrics.csv's ``sweep`` label), a ``sweep``
  column after ``trial`` (``compare --group sweep``: e.g. Ch4 1-A against 1-C of one run)."""
  out = _insert_after(t, 'controller', 'trial', np.asarray([trial_of[str(c)] for c in t['controller']], np.int64))
  return out if sweep is None else _insert_after(out, 'trial', 'sweep', np.full(len(out['trial']), sweep))


def _sweep_everywhere(tables: List[Dict[str, np.ndarray]]) -> List[Dict[str, np.ndarray]]:
  """Where some sources have a sweep and others not, the others get an empty ``sweep``
  column too, so that the tables concatenate."""
  if not any('sweep' in t for t in tables):
    return tables
  return [t if 'sweep' in t else _insert_after(t, 'trial', 'sweep', np.full(len(t['trial']), '')) for t in tables]


def _insert_after(t: Dict[str, np.ndarray], after: str, name: str, values: np.ndarray) -> Dict[str, np.ndarray]:
  """``t`` with column ``name`` placed right after column ``after``."""
  out = {}
  for k, v in t.items():
    out[k] = v
    if k == after:
      out[name] = values
  return out


def source_conditions(src: Source, args: argparse.Namespace) -> List[Any]:
  """The conditions of ``src``: the ``--vary`` x ``--fixed`` product, times the named set
  ``--conditions`` built for the source's config (its step, its stages) when one is given."""
  from mjxswarm.analysis import condition_sets, evaluate

  conds = evaluate.conditions(args.vary, args.fixed)
  name = getattr(args, 'conditions', None)
  if name is None:
    return conds
  if src.kind != 'evolve':
    raise ValueError(f'--conditions {name}: {src.name} is a PPO run; the condition sets are for evolved controllers')
  return condition_sets.combine(condition_sets.condition_set(name, src.config), conds)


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

  if getattr(args, 'compile_cache', None):  # before anything is read or compiled
    try:
      runio.enable_compile_cache(args.compile_cache)
    except ValueError as e:
      raise ValueError(f'--compile-cache: {e}') from None
  if getattr(args, 'conditions', None) is not None:  # a bad name fails before any source is read
    from mjxswarm.analysis import condition_sets

    condition_sets.condition_set(args.conditions)
  sources = load_sources(args)
  conds_of = [source_conditions(src, args) for src in sources]
  for src, conds in zip(sources, conds_of):  # every condition's config is built and checked before compiling
    if args.series and src.kind != 'train':
      raise ValueError(
        f'--series: {src.name} is an evolve source; series are recorded of PPO runs '
        '(an evolved genome: analyze record, then figures --recording)'
      )
    if getattr(args, 'untrained', False) and src.kind != 'train':
      raise ValueError(
        f'--untrained: {src.name} is an evolve source; --untrained adds the untrained policies of a PPO run'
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
  tables, series, jobs = [], [], []
  for src, conds in zip(sources, conds_of):
    if src.kind == 'evolve':  # evaluated below, sources of one config together
      jobs += evolve_jobs(src, conds, args)
      continue
    tabs, ser = evaluate_source(src, conds, ev, args)
    tables += tabs
    series += ser
  for job in merge_jobs(jobs):
    tables += run_job(job, ev)
  wall = time.perf_counter() - t0
  result = table.concat(_sweep_everywhere(tables))
  csv = table.write_csv(out / 'evaluation.csv', result)
  written = []
  if args.series:
    for s in series:
      conds = conds_of[0]  # PPO sources take no condition set: every one has the same list
      name = _file_name(s.label) + (f'_c{conds.index(s.condition)}' if len(conds) > 1 else '')
      written.append(save_series(out / 'series' / f'{name}.npz', s, args.seed, args.rough))
  meta = dict(
    sources=[
      dict(
        name=s.name,
        kind=s.kind,
        run=str(s.run) if s.run else None,
        controllers=len(s.labels),
        conditions=[dict(label=c.label, overrides=list(c.overrides)) for c in conds],
      )
      for s, conds in zip(sources, conds_of)
    ],
    condition_set=getattr(args, 'conditions', None),
    conditions=[dict(label=c.label, overrides=list(c.overrides)) for c in conds_of[0]],
    evaluations=args.evaluations,
    seed=args.seed,
    set=list(args.set),
    rows=table.rows(result),
    **evaluation_checks(result, policies=all(s.kind == 'train' for s in sources)),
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
  for w in evaluation_warnings(result, meta):
    log(f'warning: {w}')
  log(f'{table.rows(result)} rows in {wall:.1f} s -> {csv}')
  print(csv)
  for w in written:
    print(w)
  return 0


def flagged_rows(t: Dict[str, np.ndarray]) -> int:
  """Rows whose scene the physics flagged (NaN, a budget overflow), or whose policy episode was."""
  if 'physics_ok' in t:
    return int(np.sum(np.asarray(t['physics_ok']) < 1))
  return int(np.sum(np.asarray(t.get('flagged', [])) > 0))


def nonfinite_factor_rows(t: Dict[str, np.ndarray]) -> int:
  """Unflagged rows of a PPO table with a non-finite measurement factor (Ch7 §7.3.4) at the
  last step or as an episode mean: a fault of the factor kernels, never of the physics."""
  from mjxswarm.analysis.evaluate import FACTORS

  names = [c for f in FACTORS for c in (f, f'{f}_mean') if c in t]
  if not names:
    return 0
  bad = np.zeros(len(t[names[0]]), bool)
  for c in names:
    bad |= ~np.isfinite(np.asarray(t[c], np.float64))
  return int(np.sum(bad & (np.asarray(t.get('flagged', np.zeros(len(bad)))) <= 0)))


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
  paths = list(args.table)  # one or more CSVs (nargs '+')
  t, values = read_tables(paths, args.value, 'compare', getattr(args, 'source_column', None))
  per = getattr(args, 'per', None)
  t = per_rows(t, values, per, [args.group, args.by, getattr(args, 'count_by', None)], 'compare')
  if per is not None and args.paired is not None and (args.paired == per or args.paired not in t):
    raise ValueError(
      f'--paired {args.paired}: with --per {per} a pair column must be constant within each {per} '
      '(e.g. a lineage column), not one that --per reduces'
    )
  name = ' + '.join(paths)
  results = [_compare_one(argparse.Namespace(**{**vars(args), 'value': v, 'table': name}), t) for v in values]
  if args.out:
    from mjxswarm.analysis import table

    table.write_csv(
      pathlib.Path(args.out) / 'stats.csv', table.stacked([(n, tab) for r in results for n, tab in r.items()])
    )
  return 0


def _compare_one(args: argparse.Namespace, t: Dict[str, np.ndarray]) -> Dict[str, Dict[str, np.ndarray]]:
  """``compare`` of one ``--value``: prints the markdown, writes the tables under ``--out``;
  returns them by name."""
  from mjxswarm.analysis import stats, table

  count_by = getattr(args, 'count_by', None)
  by = args.by
  if count_by is not None:
    if args.reference is None:
      raise ValueError(f'--count-by {count_by}: counts are of tests against a --reference group')
    if count_by not in t:
      raise ValueError(f'--count-by {count_by}: {args.table} has no such column; columns: {", ".join(t)}')
    by = [count_by] + ([args.by] if args.by and args.by != count_by else [])
  res = stats.compare(
    t,
    args.value,
    args.group,
    by=by,
    reference=args.reference,
    correction=args.correction,
    alpha=args.alpha,
    alternative=getattr(args, 'alternative', 'two-sided'),
  )
  if count_by is not None:
    res['count_total'] = res['count']
    res['count'] = stats.count_significant(res['versus_reference'], by=count_by)
    res['count_table'] = count_table(res['count'], res['count_total'], count_by)
  if args.paired:
    res['paired'] = stats.pairwise_paired(
      t, args.value, args.group, pair=args.paired, by=args.by, correction=args.correction, alpha=args.alpha
    )
  parts = [f'# {args.value} by {args.group}' + (f' per {args.by}' if args.by else ''), '']
  if count_by is not None:
    side = {'two-sided': 'two-sided', 'less': 'one-sided, lower', 'greater': 'one-sided, higher'}[args.alternative]
    parts += [
      f'## count_table: per {count_by}, the number of {args.by or "groups"} values whose {args.value} is '
      f'significantly lower than under {args.group} {args.reference} '
      f'(Mann-Whitney U, {side}, correction {args.correction}, p < {args.alpha:g})',
      '',
      table.markdown(res['count_table']),
      '',
    ]
  for name, tab in res.items():
    if name != 'count_table':
      parts += [f'## {name}', '', table.markdown(tab), '']
  if args.correlate:
    for x in args.correlate:
      c = stats.correlation(t, x, args.value, by=args.by, method=args.method)
      res[f'correlation_{x}'] = c
      parts += [f'## {args.method} correlation of {x} with {args.value}', '', table.markdown(c), '']
    # all of them in one table (x names the column): `analyze figures
    # VALUE_correlations.csv --value r --group x` draws a box of r per column (Fig 6.8)
    res['correlations'] = stats.correlations(t, args.correlate, args.value, by=args.by, method=args.method)
  text = '\n'.join(parts)
  if args.out:
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, tab in res.items():
      table.write_csv(out / f'{args.value}_{name}.csv', tab)
    (out / f'{args.value}_stats.md').write_text(text)
  print(text)
  return res


def count_table(count: Dict[str, np.ndarray], total: Dict[str, np.ndarray], rows: str) -> Dict[str, np.ndarray]:
  """The ``lower`` counts of ``stats.count_significant`` laid out as Ch3 Table 3.3: a row per
  value of ``rows`` (per evolution trial) and a ``Total`` row (``total``, counted over every
  group), a column per compared condition (in order of appearance)."""
  conds = list(dict.fromkeys(str(c) for c in total['condition']))
  keys = list(dict.fromkeys(v.item() if isinstance(v, np.generic) else v for v in count[rows]))
  cells = {(str(r), str(c)): int(n) for r, c, n in zip(count[rows], count['condition'], count['lower'])}
  out: Dict[str, Any] = {rows: [str(_plain(k)) for k in keys] + ['Total']}
  tot = {str(c): int(n) for c, n in zip(total['condition'], total['lower'])}
  for c in conds:
    out[c] = [cells.get((str(k), c), 0) for k in keys] + [tot.get(c, 0)]
  return {k: np.asarray(v) for k, v in out.items()}


def _plain(v: Any) -> Any:
  """A whole float (a column read back from CSV) as an int, for row names like 'trial 0'."""
  return int(v) if isinstance(v, float) and v.is_integer() else v
