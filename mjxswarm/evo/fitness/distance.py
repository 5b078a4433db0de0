"""Distance walked: the built-in demo's fitness (ours, not a thesis formula)."""

from __future__ import annotations

import math
from typing import Optional

import jax
import jax.numpy as jp
from flax import struct

from mjxswarm.config import check_leaf
from mjxswarm.evo.fitness.core import Fitness, FitnessConfig, mark_invalid
from mjxswarm.measures.stepinfo import StepInfo


@struct.dataclass
class DistanceParams:
  """Distance walked (ours: the built-in demo's fitness, not a thesis formula).

  Attributes:
    heading: direction of travel (rad, 0 = world +x).
    lateral_weight: ``total = forward - lateral_weight |lateral|``.
  """

  heading: float = 0.0
  lateral_weight: float = 0.0

  def __post_init__(self):
    check_leaf('DistanceParams', 'heading', self.heading, -2 * math.pi, 2 * math.pi, note=' (rad)')
    check_leaf('DistanceParams', 'lateral_weight', self.lateral_weight)


@struct.dataclass
class DistanceAcc:
  start: jax.Array  # (N, 3) torso position at the reference step
  pos: jax.Array  # (N, 3) latest torso position
  started: jax.Array  # () bool: ``start`` is set
  finite: jax.Array  # () bool: every position so far was finite


def _distance_init(robots: int, reference: Optional[StepInfo] = None) -> DistanceAcc:
  start = jp.zeros((robots, 3)) if reference is None else jp.asarray(reference.pos, jp.float32)
  return DistanceAcc(start=start, pos=start, started=jp.asarray(reference is not None), finite=jp.isfinite(start).all())


def _distance_update(acc: DistanceAcc, info: StepInfo, p: DistanceParams) -> DistanceAcc:
  del p
  start = jp.where(acc.started, acc.start, info.pos)
  return DistanceAcc(
    start=start, pos=info.pos, started=jp.asarray(True), finite=acc.finite & jp.isfinite(info.pos).all()
  )


def distance_fitness(config: FitnessConfig = FitnessConfig()) -> Fitness:
  """Mean torso displacement of the robots along ``heading`` (:class:`DistanceParams`).

  Terms: ``forward`` and ``lateral`` (m, along and to the left of ``heading``), ``total``,
  ``valid`` (NaN terms for a non-finite position, as the thesis fitnesses)."""
  del config

  def finalize(acc: DistanceAcc, p: DistanceParams) -> dict:
    d = (acc.pos - acc.start)[:, :2]
    c, s = jp.cos(p.heading), jp.sin(p.heading)
    forward = (d[:, 0] * c + d[:, 1] * s).mean()
    lateral = (-d[:, 0] * s + d[:, 1] * c).mean()
    terms = dict(forward=forward, lateral=lateral, total=forward - p.lateral_weight * jp.abs(lateral))
    return mark_invalid(terms, acc.finite)

  return Fitness(_distance_init, _distance_update, finalize)
