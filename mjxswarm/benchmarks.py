"""Helpers of the benchmarks in scripts/ (``bench_physics.py``, ``bench_evolve.py``,
``bench_ppo.py``, ``bench_analyze.py``): package versions, the CPU model, median timing, peak device memory, a
quiet Warp, and one JSON line per measurement (docs/benchmarks.jsonl).  Speed is measured
by these scripts, never asserted in tests."""

from __future__ import annotations

import datetime
import json
import os
import statistics
import sys
import time

from typing import Any, Callable, Optional, Tuple

import jax

from mjxswarm import runio


def versions() -> dict:
  """The package versions a benchmark line records (``runio.versions``)."""
  return runio.versions()


def cpu_model() -> str:
  """The host CPU's model name and thread count (for C MuJoCo benchmark lines)."""
  try:
    with open('/proc/cpuinfo') as f:
      names = [l.split(':', 1)[1].strip() for l in f if l.startswith('model name')]
    return f'{names[0]} ({os.cpu_count()} threads)'
  except (OSError, IndexError):
    return f'cpu ({os.cpu_count()} threads)'


def median_time(fn: Callable[[], Any], repeats: int) -> Tuple[float, Any]:
  """Median wall time of ``repeats`` calls of ``fn`` (which must block) and its last result."""
  times = []
  for _ in range(repeats):
    t = time.perf_counter()
    out = fn()
    times.append(time.perf_counter() - t)
  return statistics.median(times), out


def peak_bytes() -> Optional[int]:
  """Peak bytes in use on the first device (None where the backend does not say)."""
  stats = jax.devices()[0].memory_stats() or {}
  return stats.get('peak_bytes_in_use')


def quiet_warp() -> None:
  """Warp logs every kernel-module load to stdout; keep stdout for JSON lines."""
  try:
    import warp  # pylint: disable=import-outside-toplevel

    warp.config.log_level = warp.LOG_WARNING
  except ImportError:
    pass


def scene_row(
  pipeline: str, backend: str, preset: str, setting: Optional[str], scene: Any, physics: Any, **fields: Any
) -> dict:
  """The line of a benchmark of a preset's scene (``sim.scene.SceneConfig``) under ``physics``
  (``sim.physics.PhysicsConfig``): date, versions, pipeline, device, backend, preset,
  setting, arena, N (robots) and physics settings, then ``fields`` and the command line."""
  return dict(
    date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds'),
    versions=versions(),
    pipeline=pipeline,
    device=jax.devices()[0].device_kind,
    backend=backend,
    preset=preset,
    setting=setting,
    arena=scene.arena.name,
    N=scene.robots,
    dt=physics.timestep,
    substeps=physics.substeps,
    solver=physics.solver,
    iterations=physics.iterations,
    ls_iterations=physics.ls_iterations,
    **fields,
    command='python ' + ' '.join(sys.argv),
  )


def stage_row(pipeline: str, backend: str, preset: str, setting: Optional[str], stage: Any, **fields: Any) -> dict:
  """:func:`scene_row` of one preset stage (``evo.configs.Stage``), with T (its control
  steps per evaluation)."""
  return scene_row(pipeline, backend, preset, setting, stage.scene, stage.physics, T=stage.steps, **fields)


def emit(row: dict, path: Optional[str]) -> dict:
  """Prints the JSON line of ``row`` and appends it to ``path`` (if given)."""
  row.pop('seconds', None)
  line = json.dumps(row)
  print(line, flush=True)
  if path:
    if os.path.dirname(path):
      os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'a') as f:
      f.write(line + '\n')
  if 'warning' in row:
    print(f"WARNING {row['backend']} N={row['N']} B={row['B']}: {row['warning']}", file=sys.stderr)
  return row
