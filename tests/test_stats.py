"""mjxswarm.measures.stats: statistics over finite entries equal numpy's over the kept values."""
import jax.numpy as jp
import numpy as np

from mjxswarm.measures.stats import finite_stats


def test_finite_stats_leave_out_nan_and_inf():
  x = np.array([[1.0, np.nan, 3.0], [np.inf, -2.0, -np.inf]], np.float32)
  s = {k: float(v) for k, v in finite_stats(jp.asarray(x)).items()}
  kept = np.array([1.0, 3.0, -2.0])
  assert s['n'] == 3
  np.testing.assert_allclose([s['mean'], s['std'], s['max'], s['min']],
                             [kept.mean(), kept.std(), kept.max(), kept.min()], rtol=1e-6)
  none = finite_stats(jp.full(4, jp.nan))
  assert int(none['n']) == 0 and float(none['mean']) == 0.0 and float(none['max']) == -np.inf
