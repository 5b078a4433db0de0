"""A test task for PPO (ours): Gym's ``Pendulum-v1`` swing-up in JAX with ``agents``
independent pendulums per env, in the ``VecAgentEnv`` shape the trainer takes (reset/step
pure and vmappable).  It checks that PPO learns before it meets the swarm."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jp
from flax import struct

from mjxswarm.config import check_ints


@struct.dataclass
class PendulumState:
  theta: jax.Array  # (agents,) rad, 0 = upright
  omega: jax.Array  # (agents,) rad/s
  t: jax.Array  # () int32 steps since reset


@dataclasses.dataclass(frozen=True)
class Pendulum:
  """Gym's ``Pendulum-v1`` swing-up in JAX, ``agents`` independent pendulums per env (ours).

  θ̇' = θ̇ + (3g/(2l) sin θ + 3/(m l²) u) dt clipped to ±8, θ' = θ + θ̇' dt, torque
  u = 2·action; reward -(θ² + 0.1 θ̇² + 0.001 u²) with θ wrapped to [-π, π); obs (cos θ,
  sin θ, θ̇); start θ ~ U(-π, π), θ̇ ~ U(-1, 1); the episode ends (truncated) after
  ``max_steps``.  A random policy scores about -1200 per 200-step episode, a good swing-up
  policy -200 or better (-150 on average is near optimal).
  """

  agents: int = 1
  max_steps: int = 200
  action_size: int = 1
  max_speed: float = 8.0
  max_torque: float = 2.0
  dt: float = 0.05
  g: float = 10.0
  m: float = 1.0
  l: float = 1.0

  def __post_init__(self):
    check_ints('Pendulum', self, ('agents', 'max_steps'))
    if self.action_size != 1:
      raise ValueError(f'Pendulum.action_size={self.action_size!r}; must be 1 (one torque)')

  def _obs(self, s: PendulumState) -> jax.Array:
    return jp.stack([jp.cos(s.theta), jp.sin(s.theta), s.omega], -1)

  def reset(self, key: jax.Array) -> tuple[PendulumState, jax.Array]:
    k_th, k_om = jax.random.split(key)
    s = PendulumState(
      theta=jax.random.uniform(k_th, (self.agents,), minval=-jp.pi, maxval=jp.pi),
      omega=jax.random.uniform(k_om, (self.agents,), minval=-1.0, maxval=1.0),
      t=jp.zeros((), jp.int32),
    )
    return s, self._obs(s)

  def step(
    self, s: PendulumState, action: jax.Array, key: jax.Array
  ) -> tuple[PendulumState, jax.Array, jax.Array, jax.Array, dict]:
    del key  # deterministic dynamics
    u = jp.clip(action[:, 0], -1.0, 1.0) * self.max_torque
    wrapped = (s.theta + jp.pi) % (2 * jp.pi) - jp.pi
    reward = -(wrapped**2 + 0.1 * s.omega**2 + 0.001 * u**2)
    omega = s.omega + (3 * self.g / (2 * self.l) * jp.sin(s.theta) + 3.0 / (self.m * self.l**2) * u) * self.dt
    omega = jp.clip(omega, -self.max_speed, self.max_speed)
    s = PendulumState(theta=s.theta + omega * self.dt, omega=omega, t=s.t + 1)
    done = s.t >= self.max_steps
    return s, self._obs(s), reward, done, {'truncated': done}
