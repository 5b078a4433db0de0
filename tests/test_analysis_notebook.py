"""examples/analysis.ipynb runs end to end at tiny sizes: two settings of the demo evolved as
run directories, their curves, a re-evaluation of every trial's best and the tripod at two
motor torques, the statistics, a box plot, a path, a frame strip and a GIF.

Like test_quickstart.py, the notebook runs in its own kernel in a temporary working
directory (tests/notebooks.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import notebooks
from mjxswarm.analysis import table

NOTEBOOK = notebooks.EXAMPLES / 'analysis.ipynb'
TINY = """
GENERATIONS = 2
POPULATION = 4
PARENTS = 2
STEPS = 20
TRIALS = 2
EVALUATIONS = 3
"""


def test_notebook_is_committed_small_and_cleared():
  names = ('GENERATIONS', 'POPULATION', 'PARENTS', 'STEPS', 'TRIALS', 'SIGMAS', 'TORQUES', 'EVALUATIONS')
  notebooks.check_committed(NOTEBOOK, names)


@pytest.mark.slow
def test_analysis_notebook_runs_at_tiny_size(tmp_path, monkeypatch):
  if not notebooks.has_offscreen_gl():
    pytest.skip('no offscreen OpenGL (EGL or OSMesa) for the frame strip and GIF')
  summary = notebooks.run(NOTEBOOK, TINY, tmp_path, monkeypatch, timeout=900)
  # 2 settings x 2 trials + the tripod, under 2 torques, 3 placements each
  assert summary['controllers'] == 5 and summary['evaluations'] == 3
  assert summary['rows'] == 5 * 2 * 3
  assert summary['conditions'] == ['scene.robot.max_torque=8.0', 'scene.robot.max_torque=4.0']
  assert summary['champion'] != 'tripod' and summary['champion'].startswith('sigma_')
  assert 0.0 < summary['kruskal_p'] <= 1.0
  assert summary['frames'] == 20 // 15 + 1  # control steps 0 and 15 of a 20-step replay
  out = tmp_path / 'analysis_runs'
  assert {'curves.png', 'torque.png', 'path.png', 'walk.png', 'walk.gif', 'evaluation.csv'} <= set(summary['files'])
  for name in summary['files']:
    assert (out / name).stat().st_size > 0, name
  for run in ('sigma_0.3', 'sigma_0.05'):
    assert (out / run / 'recipe.json').is_file() and np.load(out / run / 'best_genomes.npy').shape == (2, 37)
  t = table.read_csv(out / 'evaluation.csv')
  assert table.rows(t) == 30 and np.all(t['physics_ok'] == 1)
  # the same placements for every controller and condition: the tripod's half-torque rows
  # differ from its full-torque rows (the condition reaches the physics), and its
  # placements differ from each other (fresh headings)
  tri = table.where(t, controller='tripod')
  full = table.where(tri, condition='scene.robot.max_torque=8.0')['total']
  half = table.where(tri, condition='scene.robot.max_torque=4.0')['total']
  assert not np.allclose(full, half)
  assert np.ptp(full) > 0
