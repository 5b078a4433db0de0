"""Statistics over the finite entries of an array: the one rule by which NaN and ±inf (a
scene that physics flagged, an invalid fitness) are left out of a mean instead of being
averaged in.  Pure and jittable; used by the strategies' metrics and the fitness-term logs."""

from __future__ import annotations

from typing import Dict

import jax
import jax.numpy as jp


def finite_stats(x: jax.Array) -> Dict[str, jax.Array]:
  """Over the finite entries of ``x`` (all axes): ``n`` (their count), ``mean``, ``std``
  (population std), ``max``, ``min``.  With none finite: n 0, mean and std 0, max -inf,
  min +inf (callers say what that means for them, e.g. NaN)."""
  finite = jp.isfinite(x)
  n = finite.sum()
  safe = jp.where(finite, x, 0.0)
  count = jp.maximum(n, 1)
  mean = safe.sum() / count
  std = jp.sqrt(jp.where(finite, (safe - mean) ** 2, 0.0).sum() / count)
  return dict(n=n, mean=mean, std=std, max=jp.where(finite, x, -jp.inf).max(), min=jp.where(finite, x, jp.inf).min())
