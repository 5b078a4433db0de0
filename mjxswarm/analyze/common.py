"""What the analyze commands share: the log line, run recipes, and the controllers named on
the command line (:func:`load_sources`)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import pathlib
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np


PathLike = Union[str, os.PathLike]
COMMANDS = ('evaluate', 'compare', 'figures', 'record', 'video', 'report')
LAST_FRACTION = 0.2
"""``--best-by`` ranks trials and seeds by the mean of a metrics.csv column over this last
fraction of the generations (updates): rows whose x is at least (1 - LAST_FRACTION) x the last."""


def log(msg: str) -> None:
  print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- sources
@dataclasses.dataclass
class Source:
  """Controllers of one config: ``labels`` and either ``genomes`` (evolution) or a PPO run
  whose seeds ``trials`` are evaluated (a run of several reward settings: the training indices,
  ``config.training_settings`` saying each one's setting)."""

  name: str
  kind: str  # 'evolve' | 'train'
  config: Any
  labels: List[str]
  genomes: Optional[np.ndarray] = None  # (controllers, genome_size)
  trials: Optional[List[int]] = None  # the trial of each genome (a sweep's point), or the PPO seed
  run: Optional[pathlib.Path] = None
  recipe: Any = None  # the recipes.Recipe whose config() is ``config``
  generation: Optional[List[int]] = None  # with --initial: each genome's generation (0: the initial draws)


def recipe_of(run: Optional[pathlib.Path], args: argparse.Namespace, kind: Optional[str] = None) -> Any:
  """The recipe of ``run`` (or of ``--preset``: for .npy genomes, and for a run directory of an
  older version, which has no recipe.json) with ``--set`` after its own overrides.  A run
  directory that has its recipe.json refuses ``--preset``: its genomes evaluated under another
  config are its ``best_genomes.npy`` with that ``--preset``."""
  from mjxswarm.experiments import presets, recipes

  if run is not None and args.preset is not None and (pathlib.Path(run) / recipes.FILE).is_file():
    raise ValueError(
      f'--preset {args.preset}: {run} has its own {recipes.FILE}, which says its config; to evaluate its '
      f'genomes under another config, give {pathlib.Path(run) / "best_genomes.npy"} with --preset instead'
    )
  if args.preset is not None:
    kind = presets.get(args.preset, kind).kind
    return recipes.Recipe(kind, args.preset, args.setting, tuple(args.set))
  if run is None:
    raise ValueError('no run directory: name the config with --preset (and --setting, --set)')
  recipe = recipes.Recipe.load(run)
  return dataclasses.replace(recipe, overrides=recipe.overrides + tuple(args.set))


def recipe_config(run: pathlib.Path, args: argparse.Namespace) -> Tuple[str, Any]:
  recipe = recipe_of(run, args)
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


def best_genomes(run: pathlib.Path) -> np.ndarray:
  """(trials, genome_size): an evolution run's best-so-far genome per trial."""
  path = run / 'best_genomes.npy'
  if not path.is_file():
    raise ValueError(f'{run}: no best_genomes.npy (the run has not finished a chunk)')
  best = np.load(path)
  return best.reshape(-1, best.shape[-1])


def genome_file(spec: str) -> Tuple[np.ndarray, List[str]]:
  """``runio.load_genomes`` of ``FILE.npy[:ROWS]``, an unreadable file a ValueError naming it."""
  from mjxswarm import runio

  try:
    return runio.load_genomes(spec)
  except OSError as e:
    raise ValueError(f'{spec}: {e}') from None


def _evolve_sources(run: pathlib.Path, rows: str, recipe, args) -> Source:
  from mjxswarm.evo import seeding

  name, config = run.name, recipe.config()
  initial = getattr(args, 'initial', None)
  if initial is not None:  # before any genome is read or program built
    _check_initial(run, recipe, config, initial)
  if args.population or args.top:
    pop = seeding.final_population(run, config)  # (trials, individuals, dim)
    trials = _rows(rows, pop.shape[0], f'{run}: trials')
    if args.best_by:
      trials = [best_by(run, args.best_by, trials)]
    labels = [f'{name}:{t}:{i}' for t in trials for i in range(pop.shape[1])]
    per = [t for t in trials for _ in range(pop.shape[1])]
    genomes = pop[trials].reshape(-1, pop.shape[-1])
  else:
    best = best_genomes(run)
    trials = _rows(rows, len(best), f'{run}: trials')
    if args.best_by:
      trials = [best_by(run, args.best_by, trials)]
    labels, per, genomes = [f'{name}:{t}' for t in trials], list(trials), best[trials]
  if initial is None:
    return Source(name, 'evolve', config, labels, genomes, per, run, recipe)
  first = seeding.initial_population(config)[trials, :initial]  # (trials, K, dim)
  done = [generations_done(run, config)] * len(labels)
  labels += [f'{name}:{t}:initial:{i}' for t in trials for i in range(initial)]
  per += [t for t in trials for _ in range(initial)]
  genomes = np.concatenate([genomes, first.reshape(-1, first.shape[-1])])
  return Source(name, 'evolve', config, labels, genomes, per, run, recipe, done + [0] * (len(trials) * initial))


def _check_initial(run: pathlib.Path, recipe, config, k: int) -> None:
  if not recipe.seeded:
    raise ValueError(
      f'--initial: {run} began from --init-from / --init-genome, so its generation 0 is that population, '
      'not a draw from its seed; re-test the run it came from instead'
    )
  if k > config.population:
    raise ValueError(f'--initial {k}: {run} has a population of {config.population}; allowed 1..{config.population}')


def generations_done(run: pathlib.Path, config: Any) -> int:
  """The generations an evolution run has done, over all its stages (its checkpoint's)."""
  from mjxswarm import runio

  meta = runio.checkpoint_meta(run)
  return int(sum(s.generations for s in config.stages[: meta['stage']]) + meta['generation'])


def load_sources(args: argparse.Namespace) -> List[Source]:
  """The controllers named on the command line (raises ValueError saying which is wrong)."""
  from mjxswarm.experiments import presets, recipes

  out = []
  for spec in args.sources:
    head, _, rows = spec.partition(':')
    path = pathlib.Path(head)
    if path.is_dir():
      recipe = recipe_of(path, args)
      if recipe.kind == 'train':
        if getattr(args, 'initial', None) is not None:
          raise ValueError(f'--initial: {path} is a PPO run; its untrained policies are --untrained')
        config = recipe.config()
        seeds = _rows(rows, config.trainings, f'{path}: seeds')
        if args.best_by:  # of a run of several reward settings, the best of each setting
          of = config.training_settings
          groups = [[s for s in seeds if of[s] == name] for name in dict.fromkeys(of)]
          seeds = [best_by(path, args.best_by, g) for g in groups if g]
        labels = [f'{path.name}:{s}' for s in seeds]
        out.append(Source(path.name, 'train', config, labels, trials=seeds, run=path, recipe=recipe))
      else:
        out.append(_evolve_sources(path, rows, recipe, args))
    elif head.endswith('.npy'):
      if args.preset is None:
        raise ValueError(f'{spec}: a .npy file of genomes needs --preset (and --setting, --set) to say its config')
      if getattr(args, 'initial', None) is not None:
        raise ValueError(f"--initial: {spec} is a file of genomes; generation 0 is drawn from a run directory's seed")
      presets.get(args.preset, 'evolve')
      recipe = recipes.Recipe('evolve', args.preset, args.setting, tuple(args.set))
      genomes, labels = genome_file(spec)
      genomes = genomes.reshape(len(labels), -1)
      out.append(Source(path.stem, 'evolve', recipe.config(), list(labels), genomes, None, recipe=recipe))
    else:
      raise ValueError(f'{spec}: neither a run directory nor a .npy file')
  return out


def read_tables(
  paths: Sequence[str], value: Union[str, Sequence[str], None], command: str, source: Optional[str] = None
) -> Tuple[Dict[str, np.ndarray], List[str]]:
  """The rows of one or more tidy CSVs as one table (the columns they share; a column that only
  some have, a newer table's, is left out and said so on stderr) and the ``--value`` columns
  (default ``total``), each checked to be in it before any statistic or figure is made.
  ``source``: a column of that name, first, holding each table's label -- the name of the
  folder it lies in, or its path where two folders share a name -- to compare tables that
  share their other columns (two re-evaluations of one checkpoint, e.g. before and after a
  sensor fix, on the same placements)."""
  from mjxswarm.analysis import table

  parts = [table.read_csv(p) for p in paths]
  if source is not None:
    if len(paths) < 2:
      raise ValueError(f'--source-column {source}: give two or more tables to label')
    taken = [str(p) for p, t in zip(paths, parts) if source in t]
    if taken:
      raise ValueError(f'--source-column {source}: {taken[0]} already has a column {source!r}; choose another name')
    names = [pathlib.Path(p).parent.name or str(p) for p in paths]
    if len(set(names)) < len(names):
      names = [str(p) for p in paths]
    parts = [{source: np.full(table.rows(t), n), **t} for t, n in zip(parts, names)]
  t, left_out = table.concat_shared(parts)
  if left_out:
    print(f'{command}: left out, not in every table: {", ".join(left_out)}', file=sys.stderr)
  values = [value] if isinstance(value, str) else list(value or ['total'])
  for v in values:
    if v not in t:
      lacking = [str(p) for p, part in zip(paths, parts) if v not in part]
      raise ValueError(f'--value {v}: {", ".join(lacking)} has no such column; columns: {", ".join(t)}')
  return t, values


def per_rows(
  t: Dict[str, np.ndarray], values: Sequence[str], per: Optional[str], keep: Sequence[Optional[str]], command: str
) -> Dict[str, np.ndarray]:
  """``--per COLUMN``: the table with one row per value of COLUMN (and of the ``keep`` columns:
  the ``--group`` and ``--by`` that the tests and figures use), each ``--value`` the median of
  its rows (``table.aggregate``); the table unchanged without ``--per``.  Tests over the
  result count controllers, not placements: a re-evaluation's K rows of one controller are
  not K independent trials of the setting it was evolved in."""
  from mjxswarm.analysis import table

  if per is None:
    return t
  if per not in t:
    raise ValueError(f'{command} --per {per}: no such column; columns: {", ".join(t)}')
  cols = list(dict.fromkeys([per] + [k for k in keep if k]))
  for k in cols:
    if k not in t:
      raise ValueError(f'{command} --per {per}: no column {k!r} to keep; columns: {", ".join(t)}')
  return table.aggregate(t, cols, [v for v in values if v not in cols])
