"""examples/quickstart.ipynb runs end to end at tiny sizes: custom arena and picture, custom
fitness, an evolution and a σ sweep with one curve per σ.

The notebook runs in its own kernel (nbclient), in a temporary working directory so that
nothing is written into the repository.  The kernel is another process, so conftest.py's
``jax_disable_most_optimizations`` does not reach it: the environment variable
``JAX_DISABLE_MOST_OPTIMIZATIONS`` does (same ``MJXSWARM_TEST_XLA_OPT`` switch as conftest).
"""

from __future__ import annotations

import ctypes.util
import json
import os
import pathlib
import time

import pytest

try:
  import nbclient
  import nbformat
except ImportError as e:  # in the test extra: fail loudly rather than skip
  pytest.fail(f"{e.name} is not installed; it is in the test extra: pip install -e '.[test]'", pytrace=False)

NOTEBOOK = pathlib.Path(__file__).parents[1] / 'examples' / 'quickstart.ipynb'
SIGMAS = (0.1, 0.5)
TINY = f"""
GENERATIONS = 2
POPULATION = 4
PARENTS = 2
STEPS = 20
ROBOTS = 1
SIGMAS = {SIGMAS!r}
TRIALS_PER_SIGMA = 1
"""


def _has_offscreen_gl() -> bool:
  if os.environ.get('MUJOCO_GL') or os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'):
    return True
  return bool(ctypes.util.find_library('EGL') or ctypes.util.find_library('OSMesa'))


def _outputs(cell) -> str:
  return ''.join(o.get('text', '') for o in cell.get('outputs', ()) if o.get('output_type') == 'stream')


def test_notebook_is_committed_small_and_cleared():
  nb = nbformat.read(NOTEBOOK, as_version=4)
  nbformat.validate(nb)
  assert NOTEBOOK.stat().st_size < 200_000
  assert not any(c.get('outputs') for c in nb.cells if c.cell_type == 'code'), 'commit it with outputs cleared'
  tagged = [c for c in nb.cells if 'parameters' in c.get('metadata', {}).get('tags', ())]
  assert len(tagged) == 1, 'one cell tagged "parameters" holds the sizes'
  for name in ('GENERATIONS', 'POPULATION', 'PARENTS', 'STEPS', 'SIGMAS'):
    assert f'{name} =' in tagged[0].source


def test_quickstart_runs_at_tiny_size(tmp_path, monkeypatch):
  if not _has_offscreen_gl():
    pytest.skip('no offscreen OpenGL (EGL or OSMesa) for the arena picture')
  nb = nbformat.read(NOTEBOOK, as_version=4)
  k = next(i for i, c in enumerate(nb.cells) if 'parameters' in c.get('metadata', {}).get('tags', ()))
  nb.cells.insert(k + 1, nbformat.v4.new_code_cell(TINY.strip()))
  plot = tmp_path / 'sweep.png'
  # the kernel inherits this process's environment
  monkeypatch.setenv('MPLBACKEND', 'Agg')
  monkeypatch.setenv('JAX_PLATFORMS', 'cpu')
  monkeypatch.setenv('QUICKSTART_PLOT', str(plot))
  if os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') != '1':
    monkeypatch.setenv('JAX_DISABLE_MOST_OPTIMIZATIONS', '1')
  client = nbclient.NotebookClient(
    nb, timeout=600, kernel_name='python3', resources={'metadata': {'path': str(tmp_path)}}
  )
  t0 = time.perf_counter()
  client.execute()
  wall = time.perf_counter() - t0
  errors = [o for c in nb.cells if c.cell_type == 'code' for o in c.outputs if o.get('output_type') == 'error']
  assert not errors, errors
  last = [c for c in nb.cells if c.cell_type == 'code'][-1]
  summary = json.loads(_outputs(last).strip().splitlines()[-1])
  assert summary['sigmas'] == list(SIGMAS)
  assert summary['curves'] == len(SIGMAS), summary
  assert summary['generations'] == 2
  assert set(summary['final_best']) == {f'{s:g}' for s in SIGMAS}
  assert plot.stat().st_size > 0 and (tmp_path / 'arena.png').stat().st_size > 0
  print(f'quickstart notebook: {wall:.0f} s')
