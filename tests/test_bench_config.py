"""The benchmarks build a preset's config as ``mjxswarm evolve`` does: ``--trials`` counts per
setting of a settings list (``ch4-exp0 --setting 0-A,0-B,0-C``, ``ch3-step --setting A,C``)."""

from __future__ import annotations

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'scripts'))
import bench_evolve  # noqa: E402


@pytest.mark.parametrize(
  'preset, setting, trials, total',
  [
    ('ch4-exp0', '0-A,0-B,0-C', 5, 15),
    ('ch4-exp0', '0-C', 5, 5),
    ('ch3-step', 'A,C', 2, 4),
    ('ch3-step', 'C', None, 5),
  ],
)
def test_trials_count_per_setting_as_in_a_run(preset, setting, trials, total):
  config = bench_evolve.bench_config(preset, setting, ['steps=300'], trials)
  assert config.trials == total and config.stages[-1].steps == 300
