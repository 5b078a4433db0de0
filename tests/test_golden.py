"""Fixed-seed tiny runs of ch4-exp0, ch4-exp1 (both stages) and ch7-line reproduce their
golden files on the CPU (tests/golden_runs.py says how they are made): integers exactly,
floats to float32 round-off (relative 1e-4, or 1e-7 absolute for values that are 0 up to
round-off, such as the policy loss of advantages normalised to mean 0).  Bit identity does not survive a new jaxlib
build or a change of XLA's fusion choices (both move the last bits of reductions such as
chi3's std over a population); a change of what the runs compute moves them far more.

They guard refactors of the machinery: a move or a merge that changes a
registered preset's run beyond round-off fails here.  The three runs compile three programs (about eight
minutes on a 2-core CPU), so they are marked ``golden`` and run on demand:

    python -m pytest -q -m golden
"""
from __future__ import annotations

import golden_runs as record
import numpy as np
import pytest

pytestmark = pytest.mark.golden


@pytest.mark.parametrize('name', [*record.EVOLVE_RUNS, *record.TRAIN_RUNS])
def test_preset_run_reproduces_its_golden_file(name):
  golden = dict(np.load(record.HERE / f'{name}.npz'))
  now = record.run(name)
  assert sorted(now) == sorted(golden), set(now) ^ set(golden)
  for key, want in golden.items():
    if want.dtype.kind == 'f':
      np.testing.assert_allclose(now[key], want, rtol=1e-4, atol=1e-7, err_msg=f'{name}: {key}')
    else:
      np.testing.assert_array_equal(now[key], want, err_msg=f'{name}: {key}')
