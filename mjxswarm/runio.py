"""Run-directory I/O shared by ``mjxswarm evolve`` and ``mjxswarm train``: atomic writes,
the per-step metrics CSV (appended; truncated on resume), JSON-able configs, and pytree
checkpoints."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import math
import os
import pathlib
import signal
import sys
import threading
import time
from typing import Any, Callable, Collection, Iterable, Iterator, List, Optional, Sequence, Tuple, Union

import jax
import jax.numpy as jp
import numpy as np
from flax import serialization


def atomic_write(path: pathlib.Path, data: Union[bytes, str]) -> None:
  """Writes ``data`` (bytes or str) to ``path`` through a temporary file and a rename, so a
  reader (or a resume after a crash) sees the old file or the new one, never half of one."""
  tmp = path.with_name(path.name + '.tmp')
  if isinstance(data, str):
    tmp.write_text(data)
  else:
    tmp.write_bytes(data)
  os.replace(tmp, path)


def check_writable(path: os.PathLike, folder: bool = True) -> None:
  """Raises ``ValueError`` saying why ``path`` (a run folder, or with ``folder=False`` a file)
  cannot be written, before a run spends minutes compiling and then fails on its first write.
  Creates nothing: a missing folder must be creatable, i.e. its nearest existing parent is a
  writable folder."""
  path = pathlib.Path(path)
  if path.exists():
    if folder and not path.is_dir():
      raise ValueError(f'{str(path)!r} is a file, not a folder')
    if not folder and path.is_dir():
      raise ValueError(f'{str(path)!r} is a folder, not a file')
    if not os.access(path if folder else path.parent, os.W_OK | os.X_OK):
      raise ValueError(f'{str(path)!r}: no permission to write there')
    if not folder and not os.access(path, os.W_OK):
      raise ValueError(f'{str(path)!r}: no permission to overwrite it')
    return
  parent = path.absolute().parent
  while not parent.exists():
    parent = parent.parent
  if not parent.is_dir():
    raise ValueError(f'{str(path)!r} cannot be created: {str(parent)!r} is a file, not a folder')
  if not os.access(parent, os.W_OK | os.X_OK):
    raise ValueError(f'{str(path)!r} cannot be created: no permission to write in {str(parent)!r}')


def save_array(path: pathlib.Path, array: Any) -> None:
  """``np.save`` through :func:`atomic_write`: an interrupted write leaves the old file."""
  buf = io.BytesIO()
  np.save(buf, np.asarray(array))
  atomic_write(path, buf.getvalue())


def versions() -> dict:
  """Installed versions of mjxswarm and the packages its numbers depend on (None: absent)."""
  from importlib import metadata  # pylint: disable=import-outside-toplevel

  out = {}
  for name in ('mjxswarm', 'jax', 'jaxlib', 'mujoco', 'mujoco-mjx', 'warp-lang'):
    try:
      out[name] = metadata.version(name)
    except metadata.PackageNotFoundError:
      out[name] = None
  return out


def enable_compile_cache(path: os.PathLike) -> pathlib.Path:
  """Turns on JAX's persistent compilation cache in folder ``path`` (created if missing) for
  every program compiled after the call, however short its compilation: a second process that
  builds a program of the same shape reads the executable instead of compiling it (tracing
  still runs).  JAX does not store programs with host callbacks: an ``evo.evolve.Evolver`` keeps
  its programs free of them with ``live_progress=False`` (what ``evolve(..., progress=False)``
  and the CLI's ``--compile-cache`` use).  Raises ``ValueError`` naming the folder where it
  cannot be written."""
  path = pathlib.Path(path)
  check_writable(path)
  path.mkdir(parents=True, exist_ok=True)
  jax.config.update('jax_compilation_cache_dir', str(path))
  jax.config.update('jax_persistent_cache_min_compile_time_secs', 0.0)
  jax.config.update('jax_persistent_cache_min_entry_size_bytes', 0)
  return path


def environment(physics_backend: str) -> dict:
  """Where a run ran (for its summary.json): device, JAX platform, device count, the physics
  backend and package versions."""
  return dict(
    device=jax.devices()[0].device_kind,
    jax_backend=jax.default_backend(),
    device_count=jax.device_count(),
    physics_backend=physics_backend,
    versions=versions(),
  )


def plain(tree: Any) -> Any:
  """A dataclass / flax struct, dict, list or tuple (nested), with NumPy / JAX arrays and
  scalars in it, as plain Python values, for JSON."""
  if dataclasses.is_dataclass(tree):
    return {f.name: plain(getattr(tree, f.name)) for f in dataclasses.fields(tree)}
  if isinstance(tree, dict):
    return {k: plain(v) for k, v in tree.items()}
  if isinstance(tree, (tuple, list)):
    return [plain(v) for v in tree]
  if isinstance(tree, (np.ndarray, jax.Array)):
    return np.asarray(tree).tolist()
  if isinstance(tree, np.generic):
    return tree.item()
  return tree


def as_json(obj: Any) -> dict:
  """``obj`` as it reads back from JSON (what config.json holds, for resume checks)."""
  return json.loads(json.dumps(obj, default=str))


def read_csv(path: pathlib.Path) -> list:
  if not path.exists():
    return []
  with open(path) as f:
    return list(csv.DictReader(f))


def _rewrite_csv(path: pathlib.Path, rows: list) -> None:
  tmp = path.with_name(path.name + '.tmp')
  with open(tmp, 'w', newline='') as f:
    w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
    w.writeheader()
    w.writerows(rows)
  os.replace(tmp, path)


def append_csv(path: pathlib.Path, rows: list) -> None:
  """Appends rows; the file is rewritten only when the rows bring new columns (a stage
  with other fitness terms)."""
  if not rows:
    return
  header = None
  if path.exists():
    with open(path) as f:
      header = next(csv.reader(f), None)
  fields = list(dict.fromkeys(k for r in rows for k in r))
  if header is None:
    _rewrite_csv(path, rows)
  elif set(fields) <= set(header):
    with open(path, 'a', newline='') as f:
      csv.DictWriter(f, fieldnames=header).writerows(rows)
  else:
    _rewrite_csv(path, read_csv(path) + rows)


def truncate_csv(path: pathlib.Path, column: str, before: int) -> None:
  """Keeps the rows whose ``column`` is < ``before`` (rows written after the checkpoint a
  run resumes from are dropped, so the resumed run writes them again)."""
  rows = read_csv(path)
  kept = [r for r in rows if int(r[column]) < before]
  if len(kept) != len(rows):
    _rewrite_csv(path, kept) if kept else path.unlink()


def save_tree(path: pathlib.Path, tree: Any) -> None:
  """Atomic msgpack of a pytree's leaves in flatten order.  Works for any pytree (mjx.Data
  included, which flax's state-dict serialisation does not know); the structure comes from a
  template on load.  Typed PRNG keys must be turned into key data first."""
  leaves = {str(i): np.asarray(x) for i, x in enumerate(jax.tree.leaves(jax.device_get(tree)))}
  atomic_write(path, serialization.msgpack_serialize(leaves))


def load_tree(path: pathlib.Path, template: Any, prefix: bool = False) -> Any:
  """The pytree :func:`save_tree` wrote, with ``template``'s structure (arrays or
  ``jax.ShapeDtypeStruct`` s), checked leaf by leaf.  ``prefix``: ``template`` describes the
  first leaves of the saved tree only (a PPO policy, which precedes the backend-specific
  physics state); the rest are not read."""
  saved = serialization.msgpack_restore(path.read_bytes())
  flat, treedef = jax.tree.flatten(template)
  if len(saved) < len(flat) or (len(saved) != len(flat) and not prefix):
    raise ValueError(f'{path}: {len(saved)} arrays, the configuration needs {len(flat)}')
  leaves = []
  for i, t in enumerate(flat):
    x = np.asarray(saved[str(i)])
    if x.shape != tuple(t.shape):
      raise ValueError(f'{path}: array {i} has shape {x.shape}, expected {tuple(t.shape)}')
    leaves.append(jp.asarray(x, t.dtype))
  return jax.tree.unflatten(treedef, leaves)


def save_checkpoint(run_dir: pathlib.Path, tree: Any, **meta: Any) -> None:
  """checkpoint.msgpack (the tree) then checkpoint.json (where the run stands), both atomic;
  the JSON goes last, so it never points past the arrays."""
  save_tree(run_dir / 'checkpoint.msgpack', tree)
  atomic_write(run_dir / 'checkpoint.json', json.dumps(meta))


def checkpoint_meta(run_dir: pathlib.Path) -> dict:
  return json.loads((run_dir / 'checkpoint.json').read_text())


def holds_run(run_dir: pathlib.Path) -> bool:
  """Whether ``run_dir`` holds (part of) a run: a checkpoint or a metrics.csv (also one of a
  run directory from an older version, which a new run must not append to)."""
  run_dir = pathlib.Path(run_dir)
  return (run_dir / 'checkpoint.json').exists() or (run_dir / 'metrics.csv').exists()


def check_run_dir(run_dir: os.PathLike, resume: bool) -> pathlib.Path:
  """``run_dir`` as the ``--out`` of a run command, checked before anything compiles: writable
  (:func:`check_writable`), holding a checkpoint with ``resume`` and no run without it.
  ``ValueError`` names the option to change (``argument --out:`` / ``argument --resume:``)."""
  run_dir = pathlib.Path(run_dir)
  try:
    check_writable(run_dir)
  except ValueError as e:
    raise ValueError(f'argument --out: {e}') from None
  if resume and not (run_dir / 'checkpoint.json').exists():
    raise ValueError(f'argument --resume: no checkpoint in {run_dir}')
  if not resume and holds_run(run_dir):
    raise ValueError(f'argument --out: {run_dir} already holds a run; pass --resume or another --out')
  return run_dir


def without_added(old: Any, new: Any, path: str = '') -> Tuple[Any, List[str]]:
  """``new`` without the dict keys that ``old`` lacks (recursing into dicts and equal-length
  lists), and those keys' paths (``stages[0].robot``)."""
  if isinstance(old, dict) and isinstance(new, dict):
    out, added = {}, []
    for k, v in new.items():
      where = f'{path}.{k}' if path else k
      if k not in old:
        added.append(where)
        continue
      out[k], more = without_added(old[k], v, where)
      added += more
    return out, added
  if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
    pairs = [without_added(o, n, f'{path}[{i}]') for i, (o, n) in enumerate(zip(old, new))]
    return [p for p, _ in pairs], [a for _, more in pairs for a in more]
  return new, []


def check_resume(run_dir: pathlib.Path, facts: dict, resume: bool) -> None:
  """On resume: a checkpoint exists and config.json equals ``facts``; else writes config.json.

  A config.json written before a field was added to the facts (e.g. each stage's ``robot``)
  matches when it equals ``facts`` without those fields: the resume goes on, says on stderr
  which fields it could not check against the run, and config.json gets them."""
  cfg = run_dir / 'config.json'
  if resume:
    if not (run_dir / 'checkpoint.json').exists():
      raise ValueError(f'resume: no checkpoint in {run_dir}')
    old = json.loads(cfg.read_text())
    if old != facts:
      known, added = without_added(old, facts)
      if not added or known != old:
        raise ValueError(
          f'resume: {cfg} differs from this configuration; resume with the same preset, setting and --set values'
        )
      print(
        f'resume: {cfg} predates the fields {", ".join(added)}; they are not checked against the run '
        'and are written to it now',
        file=sys.stderr,
      )
      atomic_write(cfg, json.dumps(facts, indent=2))
  else:
    if holds_run(run_dir):
      raise ValueError(
        f'{run_dir} already holds a run (metrics.csv or a checkpoint); resume it or use another run directory'
      )
    atomic_write(cfg, json.dumps(facts, indent=2))


def plot_curves(
  csv_path: os.PathLike,
  png_path: os.PathLike,
  step_col: str,
  run_col: str,
  panels: Callable[[List[str]], Iterable[Tuple[str, Sequence[str]]]],
  xlabel: str,
  title: str = '',
  runs: str = 'trial(s)',
  x_of: Optional[Callable[[np.ndarray], np.ndarray]] = None,
  symlog: Collection[str] = (),
  group_col: Optional[str] = None,
  group_label: Callable[[str], str] = str,
) -> None:
  """Learning curves of a per-(step, run) metrics.csv: one panel per ``(name, columns)`` of
  ``panels(header)``, each column as its mean ± sd over the runs (NaN cells left out).

  ``x_of`` maps the step values to the x axis (default: as they are); panels named in
  ``symlog`` get a symmetric log scale.  ``group_col``: if the CSV has that column (a sweep
  point), one curve per column and value, each over its own runs, labelled
  ``group_label(value)``.  Nothing is written for an empty CSV."""
  import warnings
  import matplotlib

  matplotlib.use('Agg')
  import matplotlib.pyplot as plt

  rows = read_csv(pathlib.Path(csv_path))
  if not rows:
    return
  steps = sorted({int(r[step_col]) for r in rows})
  run_ids = sorted({int(r[run_col]) for r in rows})
  si, ri = {v: i for i, v in enumerate(steps)}, {v: i for i, v in enumerate(run_ids)}
  chosen = [(name, cols) for name, cols in panels(list(rows[0])) if cols]
  x = np.asarray(steps) if x_of is None else x_of(np.asarray(steps))
  groups = [None]
  if group_col is not None and group_col in rows[0]:
    groups = list(dict.fromkeys(r[group_col] for r in rows))
  fig, axes = plt.subplots(1, len(chosen), figsize=(4.3 * len(chosen), 3.4), squeeze=False)
  for ax, (name, cols) in zip(axes[0], chosen):
    for col, group in ((c, g) for c in cols for g in groups):
      a = np.full((len(steps), len(run_ids)), np.nan)
      for r in rows:
        if r.get(col) not in ('', None) and (group is None or r[group_col] == group):
          a[si[int(r[step_col])], ri[int(r[run_col])]] = float(r[col])
      with np.errstate(all='ignore'), warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)  # a step where no run has a value
        mu, sd = np.nanmean(a, axis=1), np.nanstd(a, axis=1)
      # a sparse column (an episode return, logged only in updates where an episode ended)
      # is drawn through the steps where some run has it, not broken at every gap
      ok = np.isfinite(mu)
      label = col.removeprefix('info_') + ('' if group is None else f' [{group_label(group)}]')
      ax.plot(x[ok], mu[ok], lw=1.0, marker='.' if ok.sum() < 30 else None, label=label)
      if np.isfinite(a).any(axis=0).sum() > 1:  # this curve has more than one run
        ax.fill_between(x[ok], (mu - sd)[ok], (mu + sd)[ok], alpha=0.25)
    if name in symlog:
      ax.set_yscale('symlog', linthresh=1e-3)
    ax.set_xlabel(xlabel)
    ax.set_title(name, fontsize=10)
    ax.legend(fontsize=7)
  per = f'{len(run_ids)} {runs}' if groups == [None] else f'{len(run_ids)} {runs} in {len(groups)} groups'
  fig.suptitle(f'{title}  (mean ± sd over {per})', fontsize=10)
  fig.tight_layout()
  fig.savefig(png_path, dpi=110)
  plt.close(fig)


def load_genomes(spec: str) -> Tuple[np.ndarray, List[str]]:
  """``'FILE.npy'`` or ``'FILE.npy:ROW[,ROW...]'`` (rows of a (rows, genome) array, e.g. a
  run's best_genomes.npy) -> ``(genomes, labels)``: the saved array as it is without rows,
  one row as a (genome,) vector, several as (k, genome); a label per genome (``FILE:ROW``,
  or ``FILE`` for a single saved genome).  ``ValueError``/``OSError`` say what is wrong."""
  path, _, row = spec.partition(':')
  genomes = np.load(path)
  if not row:
    if genomes.ndim == 1:
      return genomes, [path]
    return genomes, [f'{path}:{r}' for r in range(genomes.shape[0])]
  if genomes.ndim != 2:
    raise ValueError(f'row {row!r}: a row needs a (rows, genome) array; this one has shape {genomes.shape}')
  picks = row.split(',')
  if not all(r.isdigit() and int(r) < genomes.shape[0] for r in picks):
    raise ValueError(f'row {row!r}: allowed 0..{genomes.shape[0] - 1}, or a comma list of them')
  rows = [int(r) for r in picks]
  return (genomes[rows[0]] if len(rows) == 1 else genomes[rows]), [f'{path}:{r}' for r in rows]


class Runner:
  """The one chunked host loop of every driver (``evolve``, ``train``, and so the demo): a
  progress bar, a stop after ``stop_after`` units or before a chunk that would end past
  ``time_limit_s`` (a deadline: the next chunk is taken to last as long as the last one,
  scaled by the driver for a chunk of other work, plus a compilation if it has one ahead; at
  least one chunk runs), and per chunk the metrics.csv rows
  and an atomic checkpoint in ``run_dir`` (if given).  The compiled programs stay with the
  driver; the runner only does the host side.

      with Runner(run_dir, total=G, initial=g0, desc='ch4-exp0', unit='gen') as loop:
        while g < G and loop.more():
          state, metrics = chunk(state)              # the jitted chunk
          loop.record(length, seconds, rows, state, generation=g + length)

  ``advance`` moves the bar by units finished inside a chunk (a host callback per
  generation); ``record`` then does not move it again when ``advanced_inside`` is set.

  Ctrl-C (SIGINT, while the runner is open in the main thread with Python's default
  handler): the chunk in progress finishes and is recorded, no further chunk starts, and
  ``close`` raises ``KeyboardInterrupt``; a second Ctrl-C raises it at once, but never
  while ``record`` writes, so the checkpoint on disk is always a whole chunk's and
  ``resume`` continues exactly.
  """

  def __init__(
    self,
    run_dir: Optional[pathlib.Path],
    *,
    total: int,
    initial: int = 0,
    desc: str = '',
    unit: str = 'it',
    progress: bool = True,
    stop_after: Optional[int] = None,
    time_limit_s: Optional[float] = None,
    advanced_inside: bool = False,
  ):
    self.run_dir = run_dir
    self.stop_after, self.time_limit_s = stop_after, time_limit_s
    self.advanced_inside = advanced_inside
    self.done = 0  # units run by this call
    self.chunk_times: list = []  # (units, seconds) per chunk, compilation excluded
    self.first_runs: list = []  # per chunk: whether it was the first run of its compiled program
    self.compile_times: list = []  # seconds of each compilation timed (compiling, compiled)
    self._t0 = time.perf_counter()
    self._rate_t0 = self._t0  # start of the clock of the rate shown (compiles excluded)
    self._rate_done = 0
    self.bar = None
    if progress:
      from tqdm.auto import tqdm  # pylint: disable=import-outside-toplevel

      self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit, dynamic_ncols=True)
    self.interrupted = False  # a Ctrl-C came: no further chunk starts
    self._writing = False  # record is writing the run directory: a second Ctrl-C waits
    self._pending = False  # a second Ctrl-C came while writing
    self._handler = None  # the SIGINT handler to put back on close
    if threading.current_thread() is threading.main_thread():
      if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        self._handler = signal.signal(signal.SIGINT, self._on_sigint)

  def __enter__(self) -> 'Runner':
    return self

  def __exit__(self, exc_type, *exc) -> None:
    self._close(raise_interrupt=exc_type is None)  # an exception on its way out stays the one

  def close(self) -> None:
    """Closes the bar and puts the SIGINT handler back; raises ``KeyboardInterrupt`` (once)
    if a Ctrl-C stopped the loop."""
    self._close(raise_interrupt=True)

  def _close(self, raise_interrupt: bool) -> None:
    if self.bar is not None:
      self.bar.close()
      self.bar = None
    if self._handler is not None:
      signal.signal(signal.SIGINT, self._handler)
      self._handler = None
      if self.interrupted and raise_interrupt:
        raise KeyboardInterrupt

  def _on_sigint(self, signum, frame) -> None:
    del signum, frame
    if not self.interrupted:
      self.interrupted = True
      print(
        '\nCtrl-C: stopping after the chunk in progress, which is saved (Ctrl-C again stops at once, '
        'keeping the last saved chunk)',
        file=sys.stderr,
        flush=True,
      )
    elif self._writing:
      self._pending = True
    else:
      raise KeyboardInterrupt

  @property
  def wall_s(self) -> float:
    """Seconds since the runner started (compilation included)."""
    return time.perf_counter() - self._t0

  def more(self, scale: float = 1.0, compiles: bool = False) -> bool:
    """Whether another chunk may start: ``stop_after`` not reached, no Ctrl-C, and the chunk
    would end by ``time_limit_s`` (the first chunk always starts).  The chunk is taken to last
    ``scale`` times the last one (the driver's ratio of their work: a new stage with longer
    episodes), plus, if ``compiles`` (its program is not compiled yet), the longest
    compilation this runner has timed."""
    if self.interrupted:
      return False
    if self.stop_after is not None and self.done >= self.stop_after:
      return False
    if self.time_limit_s is None or self.done == 0:
      return True
    ahead = scale * self.chunk_times[-1][1] + (max(self.compile_times, default=0.0) if compiles else 0.0)
    return self.wall_s + ahead <= self.time_limit_s

  def steady(self) -> Tuple[float, float]:
    """(seconds per unit, warm-up seconds) of this call's chunks.  The first run of a compiled
    program can take much longer than later ones (MuJoCo Warp builds its CUDA kernels at their
    first launch: about 90 s for a Ch5 stage on an H200), so the rate is that of the chunks
    that were not a program's first run where there are any, else of all chunks; the warm-up
    is what the first runs took above that rate (0 without first runs, NaN without later ones;
    both NaN before any chunk)."""
    if not self.chunk_times:
      return math.nan, math.nan
    later = [c for c, first in zip(self.chunk_times, self.first_runs) if not first]
    if not later:
      return sum(t for _, t in self.chunk_times) / sum(n for n, _ in self.chunk_times), math.nan
    rate = sum(t for _, t in later) / sum(n for n, _ in later)
    firsts = [c for c, first in zip(self.chunk_times, self.first_runs) if first]
    return rate, float(sum(max(0.0, t - n * rate) for n, t in firsts))

  def compiled(self, seconds: float) -> None:
    """Leaves ``seconds`` of compilation out of the rate the bar shows, and counts them for
    the deadline of a chunk that still has to compile (:meth:`more`)."""
    self._rate_t0 += seconds
    self.compile_times.append(seconds)

  @contextlib.contextmanager
  def compiling(self, what: str) -> Iterator[None]:
    """Around the compilation of ``what`` (tens of seconds on a CPU, before the bar moves):
    with progress shown, says ``compiling <what> …`` and ``compiled in N s`` on stderr; the
    time is left out of the bar's rate either way."""
    self.say(f'compiling {what} …')
    t0 = time.perf_counter()
    yield
    seconds = time.perf_counter() - t0
    self.compiled(seconds)
    self.say(f'compiled in {seconds:.1f} s')

  def say(self, message: str) -> None:
    """``message`` on stderr, above the bar, prefixed with the bar's description; nothing
    without progress shown."""
    if self.bar is None:
      return
    from tqdm.auto import tqdm  # pylint: disable=import-outside-toplevel

    tqdm.write(f'{self.bar.desc.rstrip(": ")}: {message}' if self.bar.desc else message, file=sys.stderr)

  def advance(self, units: int = 1, postfix: str = '') -> None:
    """Moves the bar by ``units`` with ``postfix`` and the rate per minute (no-op without a bar)."""
    self._rate_done += units
    if self.bar is None:
      return
    self.bar.update(units)
    rate = 60.0 * self._rate_done / max(time.perf_counter() - self._rate_t0, 1e-9)
    self.bar.set_postfix_str(f'{postfix}  {rate:.1f} {self.bar.unit}/min'.strip(), refresh=False)

  def record(
    self,
    units: int,
    seconds: float,
    rows: Optional[list] = None,
    checkpoint: Any = None,
    postfix: str = '',
    first: bool = False,
    **meta: Any,
  ) -> None:
    """A chunk of ``units`` finished in ``seconds``: appends ``rows`` to metrics.csv and writes
    ``checkpoint`` (a pytree) with ``meta`` (where the run resumes) to ``run_dir``.  ``first``:
    the chunk was the first run of a program the driver had just compiled (:meth:`steady`)."""
    self.chunk_times.append((units, seconds))
    self.first_runs.append(bool(first))
    self.done += units
    self._writing = True
    try:
      if self.run_dir is not None:
        if rows:
          append_csv(self.run_dir / 'metrics.csv', rows)
        if checkpoint is not None:
          save_checkpoint(self.run_dir, checkpoint, **meta)
    finally:
      self._writing = False
    if self._pending:
      raise KeyboardInterrupt
    if not self.advanced_inside:
      self.advance(units, postfix)
