"""Sharding the population axis over devices with JAX's own machinery.

A 1-D :class:`jax.sharding.Mesh` with axis ``'pop'`` over the first ``devices`` devices;
:func:`over_population` wraps a batched function in :func:`jax.shard_map` so that each device
evaluates its slice of the leading (population) axis while everything else (the strategy
update, the optimiser) stays replicated.  One device is the default and adds nothing.

Several hosts: call ``jax.distributed.initialize()`` (one process per host) before building
anything; ``jax.devices()`` then lists every host's devices and the same mesh spans them
(docs/sharding.md).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional, Sequence

import jax
import jax.numpy as jp
from jax.sharding import Mesh, PartitionSpec as P

from mjxswarm.config import check_int

AXIS = 'pop'


def check(config: str, axis: str, size: int, devices: int) -> None:
  """Static check of ``<config>.devices`` (no device query) and of the sharded axis
  ``<config>.<axis>`` of ``size``: it must split evenly.  We refuse rather than pad: a padded
  individual would cost a whole evaluation and need masking in the strategy."""
  check_int(config, 'devices', devices, note=' (1 = no sharding)')
  if size % devices:
    options = divisors(size, up_to=max(64, 2 * devices))
    raise ValueError(
      f'{config}.{axis}={size} is not divisible by devices={devices}; '
      f'use a devices value that divides it ({options}) or change {axis}'
    )


def divisors(n: int, up_to: int) -> list:
  """The divisors of ``n`` that are <= ``up_to``, ascending (O(√n) steps: ``n`` may be a
  population of 10⁹)."""
  small = [d for d in range(1, math.isqrt(n) + 1) if n % d == 0]
  return sorted({d for s in small for d in (s, n // s) if d <= up_to})


def mesh(devices: int, name: str = 'devices') -> Optional[Mesh]:
  """The 1-D ``'pop'`` mesh over the first ``devices`` devices (None for 1)."""
  if devices == 1:
    return None
  have = jax.devices()
  if devices > len(have):
    raise ValueError(
      f'{name}={devices} but JAX sees {len(have)} device(s) ({have[0].platform}); '
      f'allowed: 1..{len(have)} (on CPU, XLA_FLAGS=--xla_force_host_platform_device_count=N)'
    )
  # Auto axes: XLA moves the replicated inputs onto the mesh (an Explicit mesh would demand
  # inputs already laid out as in_specs say)
  return jax.make_mesh((devices,), (AXIS,), devices=have[:devices], axis_types=(jax.sharding.AxisType.Auto,))


def over_population(fn: Callable, m: Optional[Mesh], sharded: Sequence[bool]) -> Callable:
  """``fn(*args)`` with the leading axis of the args flagged in ``sharded`` (and of every
  output) split over the mesh; the other args are replicated.  Identity when ``m`` is None."""
  if m is None:
    return fn
  in_specs = tuple(P(AXIS) if s else P() for s in sharded)
  # check_vma off: the physics' lax.cond branches mix per-device and replicated values
  return jax.shard_map(fn, mesh=m, in_specs=in_specs, out_specs=P(AXIS), check_vma=False)


def vmap_product(fn: Callable, sizes: Sequence[int], args: tuple = (), m: Optional[Mesh] = None) -> Any:
  """``fn(i_0, ..., i_k, *args)`` for every index tuple of the grid ``sizes`` (row-major) in
  one ``vmap`` over the flat grid, each output reshaped to ``sizes + its shape``.

  One flat vmap rather than one per axis: JAX batches a ``lax.scan`` (an episode's time loop)
  and everything traced under ``vmap`` once per level, so nested vmaps around an episode
  multiply its tracing time.  ``m``: the flat grid is split over the mesh's devices
  (:func:`over_population`), ``args`` replicated; pass traced values as ``args`` there."""
  sizes = tuple(int(n) for n in sizes)

  def flat(idx, *args):
    return jax.vmap(lambda i: fn(*jp.unravel_index(i, sizes), *args))(idx)

  out = over_population(flat, m, (True,) + (False,) * len(args))(jp.arange(math.prod(sizes)), *args)
  return jax.tree.map(lambda x: x.reshape(sizes + x.shape[1:]), out)
