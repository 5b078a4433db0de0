"""The fitness protocol: an accumulator triple run inside the rollout scan, its static choices
(:class:`FitnessConfig`), how a kernel marks a non-finite scene, and :func:`accumulate` (one
whole trajectory).  The package docstring (:mod:`mjxswarm.evo.fitness`) states the conventions."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, NamedTuple, Optional

import jax
import jax.numpy as jp

from mjxswarm.config import check_choice
from mjxswarm.measures.stepinfo import StepInfo


@dataclasses.dataclass(frozen=True)
class FitnessConfig:
  """Static choices the thesis leaves open (ours).

  Attributes:
    velocity: how one velocity per robot is taken for δ1 and Ch5's v̄: ``'mean'`` (time
      mean of the per-step cosine / speed) or ``'final'`` (the last step's velocity).
  """

  velocity: str = 'mean'

  def __post_init__(self):
    check_choice('FitnessConfig', 'velocity', self.velocity, ['final', 'mean'])


class Fitness(NamedTuple):
  """``init(robots, reference=None) -> Acc``, ``update(acc, info, params) -> Acc``,
  ``finalize(acc, params) -> {term: ()}``.  All pure; vmap over scenes and params."""

  init: Callable
  update: Callable
  finalize: Callable


def mark_invalid(terms: dict, finite: jax.Array) -> dict:
  """Every term NaN where ``finite`` is False, plus ``valid`` = ``finite``: how a fitness says
  that its inputs were not finite (the engine then ranks the scene worst)."""
  out = {k: jp.where(finite, jp.asarray(v, jp.float32), jp.nan) for k, v in terms.items()}
  out['valid'] = finite
  return out


def accumulate(fitness: Fitness, infos: StepInfo, params: Any, reference: Optional[StepInfo] = None) -> dict:
  """Runs ``fitness`` over a stacked trajectory (every StepInfo leaf has a leading T axis)
  with ``lax.scan``; returns the finalized terms.  Pure: vmap it over scenes or params."""
  acc = fitness.init(infos.pos.shape[1], reference)
  acc, _ = jax.lax.scan(lambda a, info: (fitness.update(a, info, params), None), acc, infos)
  return fitness.finalize(acc, params)
