"""Running the example notebooks inside the suite (tests/test_quickstart.py,
tests/test_analysis_notebook.py): each runs in its own kernel (nbclient) in a temporary
working directory, with the test's tiny sizes inserted after the cell tagged ``parameters``.

The kernel is another process, so conftest.py's ``jax_disable_most_optimizations`` does not
reach it: the environment variable ``JAX_DISABLE_MOST_OPTIMIZATIONS`` does (same
``MJXSWARM_TEST_XLA_OPT`` switch as conftest).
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

EXAMPLES = pathlib.Path(__file__).parents[1] / 'examples'


def has_offscreen_gl() -> bool:
  if os.environ.get('MUJOCO_GL') or os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'):
    return True
  return bool(ctypes.util.find_library('EGL') or ctypes.util.find_library('OSMesa'))


def parameters_cells(nb) -> list:
  return [c for c in nb.cells if 'parameters' in c.get('metadata', {}).get('tags', ())]


def check_committed(path: pathlib.Path, names) -> None:
  """The notebook is valid, small, committed with outputs cleared, and has one ``parameters``
  cell that sets every name in ``names``."""
  nb = nbformat.read(path, as_version=4)
  nbformat.validate(nb)
  assert path.stat().st_size < 200_000
  assert not any(c.get('outputs') for c in nb.cells if c.cell_type == 'code'), 'commit it with outputs cleared'
  tagged = parameters_cells(nb)
  assert len(tagged) == 1, 'one cell tagged "parameters" holds the sizes'
  for name in names:
    assert f'{name} =' in tagged[0].source, name


def _stream(cell) -> str:
  return ''.join(o.get('text', '') for o in cell.get('outputs', ()) if o.get('output_type') == 'stream')


def run(path: pathlib.Path, tiny: str, workdir: pathlib.Path, monkeypatch, timeout: int = 600) -> dict:
  """Runs the notebook at ``path`` with ``tiny`` after its parameters cell, in ``workdir``;
  asserts no cell failed and returns the JSON its last cell printed on its last line."""
  nb = nbformat.read(path, as_version=4)
  k = nb.cells.index(parameters_cells(nb)[0])
  nb.cells.insert(k + 1, nbformat.v4.new_code_cell(tiny.strip()))
  # the kernel inherits this process's environment
  monkeypatch.setenv('MPLBACKEND', 'Agg')
  monkeypatch.setenv('JAX_PLATFORMS', 'cpu')
  if os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') != '1':
    monkeypatch.setenv('JAX_DISABLE_MOST_OPTIMIZATIONS', '1')
  client = nbclient.NotebookClient(nb, timeout=timeout, kernel_name='python3', resources={'metadata': {'path': str(workdir)}})
  t0 = time.perf_counter()
  client.execute()
  wall = time.perf_counter() - t0
  errors = [o for c in nb.cells if c.cell_type == 'code' for o in c.outputs if o.get('output_type') == 'error']
  assert not errors, errors
  last = [c for c in nb.cells if c.cell_type == 'code'][-1]
  print(f'{path.name}: {wall:.0f} s')
  return json.loads(_stream(last).strip().splitlines()[-1])
