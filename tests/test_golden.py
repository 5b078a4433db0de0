"""Fixed-seed tiny runs of ch4-exp0, ch4-exp1 (both stages) and ch7-line reproduce their
golden files bit for bit on the CPU (tests/golden_runs.py says how they are made).

They guard refactors of the machinery: a move or a merge that changes any number of a
registered preset's run fails here.  The three runs compile three programs (about eight
minutes on a 2-core CPU), so they are marked ``golden`` and run on demand:

    python -m pytest -q -m golden
"""
from __future__ import annotations

import golden_runs as record
import numpy as np
import pytest

pytestmark = pytest.mark.golden


@pytest.mark.parametrize('name', [*record.EVOLVE_RUNS, *record.TRAIN_RUNS])
def test_preset_run_is_bit_identical_to_its_golden_file(name):
  golden = dict(np.load(record.HERE / f'{name}.npz'))
  now = record.run(name)
  assert sorted(now) == sorted(golden), set(now) ^ set(golden)
  for key, want in golden.items():
    np.testing.assert_array_equal(now[key], want, err_msg=f'{name}: {key}')
