"""The fitness registry: name -> factory, the names a ``Stage(fitness=...)`` accepts."""

from __future__ import annotations

from typing import Callable

from mjxswarm.evo.fitness.core import Fitness
from mjxswarm.evo.fitness.ch6 import Ch6Params, ch6_fitness
from mjxswarm.evo.fitness.distance import DistanceParams, distance_fitness
from mjxswarm.evo.fitness.thesis import Ch3Params, Ch4Params, Ch5Params, ch3_fitness, ch4_fitness, ch5_fitness

FITNESSES = {
  'ch3': ch3_fitness,
  'ch4': ch4_fitness,
  'ch5': ch5_fitness,
  'ch6': ch6_fitness,
  'distance': distance_fitness,
}
"""Fitness name -> factory ``(FitnessConfig) -> Fitness``; :func:`register` adds one."""
PARAMS = {'ch3': Ch3Params, 'ch4': Ch4Params, 'ch5': Ch5Params, 'ch6': Ch6Params, 'distance': DistanceParams}
"""Built-in fitness name -> the Params type its ``finalize`` reads (``Stage`` checks it)."""


_BUILT_IN = frozenset(FITNESSES)


def register(name: str, factory: Callable[..., Fitness], replace: bool = False) -> None:
  """Adds a fitness under ``name`` (then ``Stage(fitness=name, ...)`` evolves on it).
  ``factory()`` must return a :class:`Fitness`.  A taken name is refused unless ``replace``
  (a notebook cell run again); the thesis's fitnesses cannot be replaced."""
  if not isinstance(name, str) or not name:
    raise ValueError(f'register name={name!r}; must be a non-empty string')
  if name in _BUILT_IN and FITNESSES[name] is not factory:
    raise ValueError(f'register: {name!r} is a built-in fitness; built-ins: {sorted(_BUILT_IN)}')
  if name in FITNESSES and FITNESSES[name] is not factory and not replace:
    raise ValueError(
      f'register: fitness {name!r} is already registered (replace=True to replace it); names taken: {sorted(FITNESSES)}'
    )
  if not callable(factory):
    raise ValueError(f'register factory={factory!r}; must be callable, returning a Fitness')
  FITNESSES[name] = factory
