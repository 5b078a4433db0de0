"""What every controller shares: the :class:`Controller` interface, the action layout, the
activations, the observation's IR indices and the genome codec."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, NamedTuple, Tuple

import jax
import jax.numpy as jp
import numpy as np
from jax.flatten_util import ravel_pytree

from mjxswarm.config import (
  check_choice,
)
from mjxswarm.sim import robot
from mjxswarm.sim.robot import N_JOINTS  # joint outputs of an action; the 2 LED outputs follow

N_ACTION = N_JOINTS + 2
"""Controller outputs of one robot: 12 joint target velocities, LED front, LED rear."""

ACTIVATIONS = {
  'tanh': jp.tanh,
  'sigmoid': jax.nn.sigmoid,
  'relu': jax.nn.relu,
  'linear': lambda x: x,
}

# Observation layout of Ch3/4/6: camera 12, then IR 10 = 5 sensors (robot.IR_SITES
# order) x 2 channels (robot hit, other object hit).  Ch5's 55 inputs keep the IR block here.
IR_OFFSET = 12
IR_CHANNELS = ('robot', 'other')


def ir_index(site: str, channel: str) -> int:
  """Index of an IR channel in the observation vector (``ir_index('ir_shell_f', 'robot')``)."""
  if site not in robot.IR_SITES:
    raise ValueError(f'ir_index site={site!r}; allowed: {list(robot.IR_SITES)}')
  if channel not in IR_CHANNELS:
    raise ValueError(f'ir_index channel={channel!r}; allowed: {list(IR_CHANNELS)}')
  return IR_OFFSET + len(IR_CHANNELS) * robot.IR_SITES.index(site) + IR_CHANNELS.index(channel)


# ---------------------------------------------------------------------------- interface
class Controller(NamedTuple):
  """A controller as pure functions (no state lives here; build it once, jit its users).

  Attributes:
    name: registry name (:data:`CONTROLLERS`).
    config: the frozen config it was built from.
    n_in, n_out: observation and action sizes of one robot.
    genome_size: number of evolvable parameters.
    init: ``init(key) -> params``.
    init_carry: ``init_carry(robots) -> carry`` (per-robot state, leading axis robots).
    apply: ``apply(params, carry, obs (robots, n_in), t) -> (action (robots, n_out), carry)``;
      ``t`` is the control step (int, may be traced).
    flatten: ``flatten(params) -> genome (genome_size,)``.
    unflatten: ``unflatten(genome (genome_size,)) -> params``; jittable and vmappable.
    switches: boolean config fields that may also come as traced values, so that runs which
      differ only in them share one compiled program (a sweep: Ch3's settings A and C).  A
      controller with switches takes ``apply(..., t, switches={name: value})``: each value a
      scalar (> 0.5 is on) that replaces the config's field; without ``switches`` the config
      decides, as for a controller without any.  Either way the action is the same for the
      same switch values.
  """

  name: str
  config: Any
  n_in: int
  n_out: int
  genome_size: int
  init: Callable[[jax.Array], Any]
  init_carry: Callable[[int], Any]
  apply: Callable[[Any, Any, jax.Array, jax.Array], Tuple[jax.Array, Any]]
  flatten: Callable[[Any], jax.Array]
  unflatten: Callable[[jax.Array], Any]
  switches: Tuple[str, ...] = ()


def switch_values(controller: Controller) -> dict:
  """``{name: float32 0/1}``: the config's values of ``controller.switches`` (what a run
  passes as ``apply(..., switches=)`` when no sweep varies them)."""
  return {name: np.float32(bool(getattr(controller.config, name))) for name in controller.switches}


def check_activation(owner: str, name: str, v: Any) -> None:
  check_choice(owner, name, v, sorted(ACTIVATIONS))


def check_obs(name: str, obs: jax.Array, n_in: int) -> None:
  if obs.ndim < 1 or obs.shape[-1] != n_in:
    raise ValueError(f'{name} controller: obs shape {obs.shape}; expected (robots, n_in={n_in})')


def genome_codec(init: Callable[[jax.Array], Any]) -> Tuple[int, Callable, Callable]:
  """``(genome_size, flatten, unflatten)`` from the params' shapes (``eval_shape``: no init run)."""
  shapes = jax.eval_shape(init, jax.random.key(0))
  zeros = jax.tree.map(lambda s: jp.zeros(s.shape, s.dtype), shapes)
  flat, unflatten = ravel_pytree(zeros)
  flatten = lambda params: ravel_pytree(params)[0]
  return int(flat.size), flatten, unflatten


def build_config(cls: type, kwargs: dict) -> Any:
  """``cls(**kwargs)``, refusing unknown field names with the allowed ones."""
  allowed = [f.name for f in dataclasses.fields(cls)]
  unknown = sorted(set(kwargs) - set(allowed))
  if unknown:
    raise ValueError(f'{cls.__name__}: unknown field(s) {unknown}; allowed: {allowed}')
  return cls(**kwargs)
