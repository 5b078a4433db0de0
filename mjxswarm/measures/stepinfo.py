"""What the simulation measures each control step, for both learners: :class:`StepInfo` (the
per-step view of a scene that fitness (``mjxswarm.evo.fitness``) and rewards
(``mjxswarm.rl.rewards``) consume, robot axis first), :func:`step_info` that builds it from an
``EnvState`` and the sensors' readings, the gait kernels both share (thesis Ch4 Eq 4.4 and
App. A: the δ curve, the legs' alignment, the speed trapezoid of Ch5 Eq 5.2 / Ch7 Eq 7.6),
and :func:`overturned`, the one rule for a robot turned over.
"""

from __future__ import annotations

from typing import Any, Tuple

import jax
import jax.numpy as jp
import numpy as np
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.sim import physics


@struct.dataclass
class StepInfo:
  """What the evaluation loop hands the fitness or reward each control step (one scene, N robots).

  Attributes:
    pos: (N, 3) torso position (m).
    vel: (N, 3) torso linear velocity (m/s, world frame).
    front: (N, 3) unit front axis (robot local +y) in world coordinates; f of Eq 4.2.
    roll, pitch: (N,) torso roll and pitch (rad).
    ir_bottom: (N,) bottom IR value in [0, 1] (0.5224 at 0.1 m clearance, App. A.1).
    joint_angle: (N, 12) joint angles (rad).
    joint_range: (12, 2) joint (lo, hi) ranges (rad).
    joint_vel: (N, 12) joint angular velocities (rad/s).
    sees_led_front: (N,) bool, an LED seen in the front two camera sectors (Eq 3.3 / 4.6).
    climbs: (N,) int32 cumulative times each robot passed x_step and was re-placed.
    target: (N,) int32 index of the Ch5 target area the robot is in, -1 if none.
    step: () int32 control step (not used by the kernels; kept for callers).
  """

  pos: jax.Array
  vel: jax.Array
  front: jax.Array
  roll: jax.Array
  pitch: jax.Array
  ir_bottom: jax.Array
  joint_angle: jax.Array
  joint_range: jax.Array
  joint_vel: jax.Array
  sees_led_front: jax.Array
  climbs: jax.Array
  target: jax.Array
  step: jax.Array


def finite(info: StepInfo) -> jax.Array:
  """() bool: every physical quantity of ``info`` is finite (a NaN scene is ranked worst)."""
  leaves = (
    info.pos,
    info.vel,
    info.front,
    info.roll,
    info.pitch,
    info.ir_bottom,
    info.joint_angle,
    info.joint_range,
    info.joint_vel,
  )
  return jp.all(jp.stack([jp.isfinite(x).all() for x in leaves]))


def step_info(env: physics.Env, state: physics.EnvState, parts: dict) -> StepInfo:
  """The per-step view of a scene (robot axis first) from its state and the sensors' readings
  (``Sensors.observe``'s second output: ``roll_pitch``, ``ir_bottom``, ``follow``, ``target``)."""
  ix = env.scene.index
  d = state.data
  return StepInfo(
    pos=d.xpos[ix.torso_body],
    vel=d.qvel[np.asarray(ix.root_dof)[:, None] + np.arange(3)],
    front=d.xmat[ix.torso_body][:, :, 1],
    roll=parts['roll_pitch'][:, 0],
    pitch=parts['roll_pitch'][:, 1],
    ir_bottom=parts['ir_bottom'],
    joint_angle=d.qpos[ix.joint_qpos],
    joint_range=jp.asarray(ix.joint_range[0]),
    joint_vel=d.qvel[ix.joint_dof],
    sees_led_front=parts['follow'],
    climbs=state.climbs,
    target=parts['target'],
    step=state.step,
  )


def sign(x: jax.Array, eps: ArrayLike) -> jax.Array:
  """Sign of ``x`` as int32, 0 where |x| <= ``eps`` (no direction; Eq A.4's reversals)."""
  return jp.where(x > eps, 1, jp.where(x < -eps, -1, 0)).astype(jp.int32)


@struct.dataclass
class DeltaCurve:
  """Constants of Ch4 Eq 4.4 (App. A.8 for rewards) for one δ_j, j ∈ {3, 4, 5}:
  δ_j = min(c4 / (1 + c5 χ^γ), 1) · a + b."""

  c4: float
  c5: float
  gamma: float
  a: float
  b: float


def delta_curve(chi: jax.Array, c: DeltaCurve) -> jax.Array:
  """min(c4 / (1 + c5 χ^γ), 1) · a + b per robot (Ch4 Eq 4.4, App. A.8); ``chi`` (N,)."""
  return jp.minimum(c.c4 / (1.0 + c.c5 * chi**c.gamma), 1.0) * c.a + c.b


def legs_size_cos(phi: jax.Array, c: ArrayLike) -> Tuple[jax.Array, jax.Array]:
  """The two factors of the legs' δ (Ch4 Eq 4.3, App. A.6) per robot: |φ| / (|φ| + c) and the
  cosine φ·1 / (|φ| |1|) (raised to β by the caller); ``phi`` (N, J) -> two (N,); both 0 for
  a robot whose joints did not move (the cosine is 0/0 there)."""
  norm = jp.linalg.norm(phi, axis=-1)
  moved = norm > 0
  safe = jp.where(moved, norm, 1.0)
  size = jp.where(moved, norm / (safe + c), 0.0)
  cos = jp.where(moved, phi.sum(-1) / (safe * jp.sqrt(float(phi.shape[-1]))), 0.0)
  return size, cos


def speed_trapezoid(v_bar: ArrayLike, a: ArrayLike, v_max: ArrayLike) -> jax.Array:
  """f_v = min(a v̄, a (2 v_max - v̄), v_max), Ch5 Eq 5.2 / Ch7 Eq 7.6 (v̄, v_max in m/step).

  As printed there is no floor: v̄ > 2 v_max gives f_v < 0.
  """
  return jp.minimum(jp.minimum(a * v_bar, a * (2.0 * v_max - v_bar)), v_max)


OVERTURN_RAD = 0.5 * np.pi
"""A torso whose roll or pitch passes ±90° is overturned: on its side past vertical, or on its back."""


def overturned(roll: ArrayLike, pitch: ArrayLike) -> Any:
  """Bool, elementwise: the torso's |roll| or |pitch| (rad, :class:`StepInfo`'s) above 90°
  (:data:`OVERTURN_RAD`).  The one rule for a robot turned over, in the fitness terms of a
  rollout and in a recording's per-robot table; works on NumPy and JAX arrays alike."""
  return (abs(roll) > OVERTURN_RAD) | (abs(pitch) > OVERTURN_RAD)
