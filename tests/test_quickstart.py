"""examples/quickstart.ipynb runs end to end at tiny sizes: custom arena and picture, custom
fitness, an evolution and a σ sweep with one curve per σ.

The notebook runs in its own kernel in a temporary working directory, so that nothing is
written into the repository (tests/notebooks.py).
"""

from __future__ import annotations

import pytest

import notebooks

NOTEBOOK = notebooks.EXAMPLES / 'quickstart.ipynb'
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


def test_notebook_is_committed_small_and_cleared():
  notebooks.check_committed(NOTEBOOK, ('GENERATIONS', 'POPULATION', 'PARENTS', 'STEPS', 'SIGMAS'))


def test_quickstart_runs_at_tiny_size(tmp_path, monkeypatch):
  if not notebooks.has_offscreen_gl():
    pytest.skip('no offscreen OpenGL (EGL or OSMesa) for the arena picture')
  plot = tmp_path / 'sweep.png'
  monkeypatch.setenv('QUICKSTART_PLOT', str(plot))
  summary = notebooks.run(NOTEBOOK, TINY, tmp_path, monkeypatch)
  assert summary['sigmas'] == list(SIGMAS)
  assert summary['curves'] == len(SIGMAS), summary
  assert summary['generations'] == 2
  assert set(summary['final_best']) == {f'{s:g}' for s in SIGMAS}
  assert plot.stat().st_size > 0 and (tmp_path / 'arena.png').stat().st_size > 0
