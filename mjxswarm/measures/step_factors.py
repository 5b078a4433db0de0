"""Measurement factors of collective step climbing (thesis Ch6 §6.2, Eq 6.1-6.5, Fig 6.3):
Σ (a robot stands on the floor just in front of the step, facing it), M_kp (keeping the
posture there), M_pn2 / M_pn3 (two / three robots side by side there) and M_to (turned
over), accumulated once per control step inside the rollout scan::

    acc = init(robots)                        # O(1) memory in the episode length T
    acc = update(acc, info, params)           # info: a StepInfo (robot axis first)
    factors = finalize(acc)                   # {'sigma_box', 'm_kp', 'm_pn2', 'm_pn3', 'm_to'}

Everything is read from :class:`~mjxswarm.measures.stepinfo.StepInfo` as it is (torso
position, roll, pitch, front axis); no field was added for these factors.

Conventions (where §6.2 is silent, ours):

* θ_pitch of Ch6 is positive when the robot tilts forward (nose down): §6.2 says M_kp
  "will become negative or close to zero" for robots that keep their posture and §6.3 reads
  its decrease as robots that "stopped tilting forward".  StepInfo's pitch is nose up > 0,
  so the factors use θ_pitch = -StepInfo.pitch (:func:`forward_pitch`).
* θ_yaw is the heading of the robot's front axis measured from +x, the direction of the
  step face (:func:`yaw_to_step`), so |θ_yaw| < θ_y_Σ means "facing toward the step".
* The Σ box is x_Σ < x and z < z_Σ with the thesis's z_Σ = 0.19 m (the torso on the floor,
  not on another robot or the step top).  The thesis's x_Σ = 15.2 m belongs to its step,
  whose position it does not print; here x_Σ is placed ``depth`` before the front of the
  face of a :class:`~mjxswarm.sim.arenas.Step` (:func:`factor_params`), so the box is
  always the floor just in front of the face (and under an acute face's overhang), 4 m
  wide (the corridor) and 1 m deep by default: two robot lengths, room for a row of
  stepping stones and the robot behind it.
* §6.2 prints (θ_p_pn lower, upper) = (-45°, 15°) and says their absolute values are below
  θ_p_Σ = 30°, which -45° is not; the equations are implemented as printed, so a robot
  counted by M_pn2 / M_pn3 also satisfies Σ (|θ_pitch| < 30°) and the effective range is
  (-30°, 15°).
* "Just two" / "just three" robots satisfy Σ (§6.2): f_pn2,t needs exactly two robots in
  the Σ box, f_pn3,t exactly three.  The distance of f_pn2 (r_pn2 = 0.8 m) is between torso
  centres in 3-D; f_pn3 has no distance condition in Eq 6.4 and none is added.
* Angles are in radians in the sums (M_kp is a sum of pitch angles); thresholds are given in
  degrees, as printed.  The sums run over the T control steps after the reset.
"""

from __future__ import annotations

import jax
import jax.numpy as jp
from flax import struct

from mjxswarm.config import check_leaf, check_leaves, is_number
from mjxswarm.measures.stepinfo import StepInfo
from mjxswarm.sim import arenas

SIGMA_DEPTH = 1.0
"""Depth (m) of the Σ box in front of the step face (ours; module docstring)."""
FACTORS = ('sigma_box', 'm_kp', 'm_pn2', 'm_pn3', 'm_to')
"""Names of the factor terms :func:`finalize` returns (table and metrics columns).  Σ's is
``sigma_box``: metrics.csv already has the ES's ``sigma_mean``."""


@struct.dataclass
class FactorParams:
  """Thresholds of Eq 6.1-6.5 (defaults §6.2, except ``x_sigma``: :func:`factor_params`).

  Attributes:
    x_sigma: x_Σ (m): the Σ box begins here (thesis: 15.2 m for its step).
    z_sigma: z_Σ = 0.19 m: torso centres below it stand on the floor.
    roll_sigma, pitch_sigma, yaw_sigma: θ_r_Σ = 40°, θ_p_Σ = 30°, θ_y_Σ = 60° (degrees).
    pitch_pn_low, pitch_pn_high: (θ_p_pn lower, upper) = (-45°, 15°) of Eq 6.3 and 6.4.
    r_pn2: r_pn2 = 0.8 m, the largest distance of the two robots of Eq 6.3.
    roll_to: θ_r_to = 135°, the roll beyond which a robot is turned over (Eq 6.5).
  """

  x_sigma: float = 15.2
  z_sigma: float = 0.19
  roll_sigma: float = 40.0
  pitch_sigma: float = 30.0
  yaw_sigma: float = 60.0
  pitch_pn_low: float = -45.0
  pitch_pn_high: float = 15.0
  r_pn2: float = 0.8
  roll_to: float = 135.0

  def __post_init__(self):
    check_leaf('FactorParams', 'x_sigma', self.x_sigma, note=' (m)')
    check_leaf('FactorParams', 'z_sigma', self.z_sigma, note=' (m)')
    check_leaf('FactorParams', 'r_pn2', self.r_pn2, 0.0, note=' (m)')
    angles = ('roll_sigma', 'pitch_sigma', 'yaw_sigma', 'roll_to')
    check_leaves('FactorParams', self, angles, 0.0, high=180.0, note=' (degrees)')
    check_leaves('FactorParams', self, ('pitch_pn_low', 'pitch_pn_high'), -90.0, high=90.0, note=' (degrees)')
    low, high = self.pitch_pn_low, self.pitch_pn_high
    if is_number(low) and is_number(high) and not low < high:
      raise ValueError(
        f'FactorParams.pitch_pn_low={low}, FactorParams.pitch_pn_high={high}; the pitch range needs low < high'
      )


def sigma_x(arena: arenas.Step, depth: float = SIGMA_DEPTH) -> float:
  """x_Σ of ``arena``: ``depth`` metres before the front of its step face (the top edge of an
  acute face, the foot of an obtuse one), so the Σ box is the floor just in front of it."""
  if not isinstance(arena, arenas.Step):
    raise ValueError(f'sigma_x arena={arena!r}; the Σ box needs a Step arena (arenas.Step)')
  check_leaf('sigma_x', 'depth', depth, 0.0, low_open=True, note=' (m)')
  return float(arena.face_front - depth)


def factor_params(arena: arenas.Step, depth: float = SIGMA_DEPTH) -> FactorParams:
  """§6.2's thresholds with the Σ box in front of ``arena``'s face (:func:`sigma_x`)."""
  return FactorParams(x_sigma=sigma_x(arena, depth))


# ---------------------------------------------------------------------------- kernels
def forward_pitch(pitch: jax.Array) -> jax.Array:
  """Ch6's θ_pitch (rad, tilting forward > 0) from StepInfo's pitch (nose up > 0)."""
  return -pitch


def yaw_to_step(front: jax.Array) -> jax.Array:
  """(N,) θ_yaw (rad, in (-π, π]): heading of the front axis ``front`` (N, 3) from +x."""
  return jp.arctan2(front[..., 1], front[..., 0])


def in_sigma(info: StepInfo, p: FactorParams) -> jax.Array:
  """(N,) bool Σ of Eq 6.1: x_Σ < x, z < z_Σ, |θ_roll| < θ_r_Σ, |θ_pitch| < θ_p_Σ and
  |θ_yaw| < θ_y_Σ (each robot standing in front of the step, facing it)."""
  x, z = info.pos[:, 0], info.pos[:, 2]
  return (
    (p.x_sigma < x)
    & (z < p.z_sigma)
    & (jp.abs(info.roll) < jp.deg2rad(p.roll_sigma))
    & (jp.abs(forward_pitch(info.pitch)) < jp.deg2rad(p.pitch_sigma))
    & (jp.abs(yaw_to_step(info.front)) < jp.deg2rad(p.yaw_sigma))
  )


def f_kp(sigma: jax.Array, info: StepInfo) -> jax.Array:
  """(N,) f_kp,t,i of Eq 6.2: θ_pitch of each robot with Σ = 1, else 0 (rad)."""
  return jp.where(sigma, forward_pitch(info.pitch), 0.0)


def _pitch_pn(info: StepInfo, p: FactorParams) -> jax.Array:
  pitch = forward_pitch(info.pitch)
  return (jp.deg2rad(p.pitch_pn_low) < pitch) & (pitch < jp.deg2rad(p.pitch_pn_high))


def f_pn2(sigma: jax.Array, info: StepInfo, p: FactorParams) -> jax.Array:
  """() bool f_pn2,t of Eq 6.3: just two robots i ≠ j satisfy Σ, both pitches lie in
  (θ_p_pn lower, upper) and ‖x_i - x_j‖ < r_pn2."""
  ok = sigma & _pitch_pn(info, p)
  d = jp.linalg.norm(info.pos[:, None, :] - info.pos[None, :, :], axis=-1)
  n = sigma.shape[0]
  pair = ok[:, None] & ok[None, :] & (d < p.r_pn2) & ~jp.eye(n, dtype=bool)
  return (sigma.sum() == 2) & pair.any()


def f_pn3(sigma: jax.Array, info: StepInfo, p: FactorParams) -> jax.Array:
  """() bool f_pn3,t of Eq 6.4: just three robots satisfy Σ and all three pitches lie in
  (θ_p_pn lower, upper)."""
  ok = sigma & _pitch_pn(info, p)
  return (sigma.sum() == 3) & (ok.sum() == 3)


def f_to(info: StepInfo, p: FactorParams) -> jax.Array:
  """(N,) bool f_to,t,i of Eq 6.5: θ_r_to < |θ_roll| (turned over), regardless of Σ."""
  return jp.abs(info.roll) > jp.deg2rad(p.roll_to)


# ---------------------------------------------------------------------------- accumulator
@struct.dataclass
class FactorAcc:
  """Running sums of Eq 6.1-6.5 over the control steps of one scene."""

  sigma: jax.Array  # (N,) Σ_t Σ_t,i
  kp: jax.Array  # (N,) Σ_t f_kp,t,i (rad)
  pn2: jax.Array  # () Σ_t f_pn2,t
  pn3: jax.Array  # () Σ_t f_pn3,t
  to: jax.Array  # (N,) Σ_t f_to,t,i


def init(robots: int) -> FactorAcc:
  """Zero sums for ``robots`` robots."""
  z = jp.zeros(robots)
  return FactorAcc(sigma=z, kp=z, pn2=jp.zeros(()), pn3=jp.zeros(()), to=z)


def update(acc: FactorAcc, info: StepInfo, p: FactorParams) -> FactorAcc:
  """``acc`` plus one control step ``info``."""
  sigma = in_sigma(info, p)
  return FactorAcc(
    sigma=acc.sigma + sigma,
    kp=acc.kp + f_kp(sigma, info),
    pn2=acc.pn2 + f_pn2(sigma, info, p),
    pn3=acc.pn3 + f_pn3(sigma, info, p),
    to=acc.to + f_to(info, p),
  )


def finalize(acc: FactorAcc) -> dict:
  """{'sigma_box': (1/N_r) Σ_t Σ_i Σ_t,i (robot-steps in the Σ box per robot), 'm_kp' (Eq 6.2,
  rad), 'm_pn2' (Eq 6.3, steps), 'm_pn3' (Eq 6.4, steps), 'm_to' (Eq 6.5, robot-steps per
  robot)}, each a () float32."""
  n = acc.sigma.shape[0]
  out = dict(sigma_box=acc.sigma.sum() / n, m_kp=acc.kp.sum() / n, m_pn2=acc.pn2, m_pn3=acc.pn3, m_to=acc.to.sum() / n)
  return {k: jp.asarray(v, jp.float32) for k, v in out.items()}


def accumulate(infos: StepInfo, p: FactorParams) -> dict:
  """The factors of a stacked trajectory (every StepInfo leaf with a leading T axis), by
  ``lax.scan`` over :func:`update`.  Pure: vmap it over scenes or params."""
  acc, _ = jax.lax.scan(lambda a, info: (update(a, info, p), None), init(infos.pos.shape[1]), infos)
  return finalize(acc)
