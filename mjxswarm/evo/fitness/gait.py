"""δ1-δ5 of the thesis's walking terms (Ch4 Eq 4.2-4.4, App. A.1; Table B.1) as a running
accumulator (:class:`GaitAcc`, :func:`gait_init`, :func:`gait_update`, :func:`delta_terms`),
and the parts the Ch3/Ch4/Ch5 fitnesses share (Eq 3.2 / 4.1's walk term, the gate g of
Eq 4.5 / 5.3).  A fitness of one's own builds on these the way
:mod:`mjxswarm.evo.fitness.thesis` does."""

from __future__ import annotations

import math
from typing import Optional, Sequence

import jax
import jax.numpy as jp
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import check_curve, check_leaf, check_leaves
from mjxswarm.evo.fitness.core import FitnessConfig
from mjxswarm.measures import stepinfo
from mjxswarm.measures.stepinfo import DeltaCurve, StepInfo, delta_curve, legs_size_cos
from mjxswarm.sim.robot import N_JOINTS


# ---------------------------------------------------------------------------- params
@struct.dataclass
class DeltaParams:
  """δ1-δ5 constants (Ch4 Eq 4.2-4.4, App. A.1; defaults Table B.1, shared by Ch5/Ch6).

  Attributes:
    k_forward, k_legs: K_δ1, K_δ2.
    c3, beta: c3, β of Eq 4.3.
    posture, height, reversal: Eq 4.4 constants of δ3 (roll/pitch), δ4 (bottom IR),
      δ5 (joint reversals).
    b_roll, b_pitch: standard roll, pitch (rad), Eq A.2.
    b_irb: standard bottom IR value b_IRb, Eq A.3.
    v_eps: speed (m/s) below which a velocity has no direction for δ1 (ours).
    chi_reference_steps: > 0 rescales the episode sums φ (δ2) and χ3-χ5 to this many steps,
      ``sum · reference / T`` (ours).  Table B.1's c3 and c5 are tuned for T = 5000 sums; a
      shortened evaluation (e.g. T = 500) with reference 5000 keeps the intended pressure,
      where the raw sums would leave δ3-δ5 at their maxima.  0 (default): the printed sums.
    sign_eps: |θ̇| (rad/s) at or below which a joint has no direction for δ5 (ours).
  """

  k_forward: float = 1.0
  k_legs: float = 1.0
  c3: float = 200.0
  beta: float = 4.0
  posture: DeltaCurve = DeltaCurve(c4=10.0, c5=1.5e-4, gamma=2.0, a=0.7, b=0.9)
  height: DeltaCurve = DeltaCurve(c4=300.0, c5=2.0e-3, gamma=2.0, a=0.66, b=0.94)
  reversal: DeltaCurve = DeltaCurve(c4=4.0e11, c5=8.0e-8, gamma=6.0, a=1.1, b=0.9)
  b_roll: float = 0.0
  b_pitch: float = 0.0
  b_irb: float = 0.5224
  v_eps: float = 1e-6
  sign_eps: float = 0.0
  chi_reference_steps: float = 0.0

  def __post_init__(self):
    # see config.check_leaf: numbers are checked here, swept arrays where the config is built
    check_leaves('DeltaParams', self, ('k_forward', 'k_legs', 'c3', 'v_eps', 'sign_eps', 'chi_reference_steps'), 0.0)
    check_leaf('DeltaParams', 'beta', self.beta, 0.0, whole=True, note=' (cos^β of a negative cosine needs a whole β)')
    check_leaves('DeltaParams', self, ('b_roll', 'b_pitch'), -math.pi, high=math.pi, note=' (rad)')
    check_leaf('DeltaParams', 'b_irb', self.b_irb, 0.0, 1.0, note=' (an IR value)')
    for curve in ('posture', 'height', 'reversal'):
      check_curve('DeltaParams', curve, getattr(self, curve), DeltaCurve)


# ---------------------------------------------------------------------------- δ1-δ5
@struct.dataclass
class GaitAcc:
  """Running sums behind δ1-δ5 of one scene (robot axis first, J = 12 joints)."""

  steps: jax.Array  # () int32 updates seen
  forward: jax.Array  # (N,) Σ_t cos(f_t, v_t)
  speed: jax.Array  # (N,) Σ_t |v_t| (m/s)
  last_forward: jax.Array  # (N,) cos(f, v) at the latest update
  last_speed: jax.Array  # (N,) |v| (m/s) at the latest update
  phi: jax.Array  # (N, J) φ_i,j, Eq A.1
  chi_posture: jax.Array  # (N,) χ_i,δ3, Eq A.2
  chi_height: jax.Array  # (N,) χ_i,δ4, Eq A.3
  reversals: jax.Array  # (N, J) Σ_t f_s, Eq A.4 before the 1/N_J
  direction: jax.Array  # (N, J) int32 last nonzero sign of θ̇, 0 before the first move
  prev_angle: jax.Array  # (N, J) θ_{t-1}
  started: jax.Array  # () bool: prev_angle holds a reference
  finite: jax.Array  # () bool: every input so far was finite


def gait_init(robots: int, reference: Optional[StepInfo] = None) -> GaitAcc:
  """Empty sums for ``robots`` robots; ``reference`` (the t = 0 state) is θ_{t-1} of the
  first update (without it the first update adds no joint-angle difference)."""
  z = jp.zeros(robots)
  zj = jp.zeros((robots, N_JOINTS))
  prev = zj if reference is None else jp.asarray(reference.joint_angle, zj.dtype)
  finite = jp.asarray(True) if reference is None else stepinfo.finite(reference)
  return GaitAcc(
    steps=jp.zeros((), jp.int32),
    forward=z,
    speed=z,
    last_forward=z,
    last_speed=z,
    phi=zj,
    chi_posture=z,
    chi_height=z,
    reversals=zj,
    direction=jp.zeros((robots, N_JOINTS), jp.int32),
    prev_angle=prev,
    started=jp.asarray(reference is not None),
    finite=finite,
  )


def gait_update(g: GaitAcc, info: StepInfo, d: DeltaParams) -> GaitAcc:
  """Adds one control step's cosine, speed, φ, χ3, χ4 and joint reversals (Eq 4.2, A.1-A.4)."""
  speed = jp.linalg.norm(info.vel, axis=-1)
  fnorm = jp.linalg.norm(info.front, axis=-1)
  moving = speed > d.v_eps
  cos = jp.where(moving, (info.front * info.vel).sum(-1) / jp.where(moving, fnorm * speed, 1.0), 0.0)
  prev = jp.where(g.started, g.prev_angle, info.joint_angle)
  span = info.joint_range[:, 1] - info.joint_range[:, 0]
  sign = stepinfo.sign(info.joint_vel, d.sign_eps)
  reversed_ = (sign != 0) & (g.direction != 0) & (sign != g.direction)
  return g.replace(
    steps=g.steps + 1,
    forward=g.forward + cos,
    speed=g.speed + speed,
    last_forward=cos,
    last_speed=speed,
    phi=g.phi + jp.abs(info.joint_angle - prev) / span,
    chi_posture=g.chi_posture + jp.abs(d.b_roll - info.roll) + jp.abs(d.b_pitch - info.pitch),
    chi_height=g.chi_height + jp.abs(d.b_irb - info.ir_bottom),
    reversals=g.reversals + reversed_,
    direction=jp.where(sign != 0, sign, g.direction),
    prev_angle=info.joint_angle,
    started=jp.asarray(True),
    finite=g.finite & stepinfo.finite(info),
  )


def robot_cos(g: GaitAcc, config: FitnessConfig) -> jax.Array:
  """(N,) cos(front, velocity) per robot: the time mean, or the last step's (``config.velocity``)."""
  if config.velocity == 'final':
    return g.last_forward
  return g.forward / jp.maximum(g.steps, 1)


def robot_speed(g: GaitAcc, config: FitnessConfig) -> jax.Array:
  """(N,) speed per robot (m/s): the time mean, or the last step's (``config.velocity``)."""
  if config.velocity == 'final':
    return g.last_speed
  return g.speed / jp.maximum(g.steps, 1)


def delta_forward(g: GaitAcc, d: DeltaParams, config: FitnessConfig = FitnessConfig()) -> jax.Array:
  """δ1 = K_δ1 · max(mean_i cos(f, v_i), 0), Ch4 Eq 4.2."""
  return d.k_forward * jp.maximum(robot_cos(g, config).mean(), 0.0)


def _rescale(g: GaitAcc, d: DeltaParams):
  """Factor turning episode sums into sums over ``chi_reference_steps`` steps (1 if off)."""
  return jp.where(d.chi_reference_steps > 0, d.chi_reference_steps / jp.maximum(g.steps, 1), 1.0)


def delta_legs(g: GaitAcc, d: DeltaParams) -> jax.Array:
  """δ2 = K_δ2 · mean_i |φ_i| / (|φ_i| + c3) · (φ_i·1 / (|φ_i| |1|))^β, Ch4 Eq 4.3.

  A robot whose joints never moved (φ_i = 0) scores 0 (the cosine is 0/0 there).
  """
  size, cos = legs_size_cos(g.phi * _rescale(g, d), d.c3)
  return d.k_legs * (size * cos**d.beta).mean()


def _curve(chi, c: DeltaCurve):
  """Ch4 Eq 4.4 for one robot state χ (N,) -> mean over robots."""
  return delta_curve(chi, c).mean()


def chi_reversal(g: GaitAcc) -> jax.Array:
  """(N,) χ_i,δ5 = 1/N_J Σ_j Σ_t f_s(θ̇_t, θ̇_{t-1}), Eq A.4."""
  return g.reversals.mean(-1)


def delta_terms(g: GaitAcc, d: DeltaParams, config: FitnessConfig = FitnessConfig()) -> dict:
  """δ1-δ5 (Eq 4.2-4.4, App. A.1) and the swarm means of χ3-χ5."""
  k = _rescale(g, d)
  chi3, chi4, chi5 = g.chi_posture * k, g.chi_height * k, chi_reversal(g) * k
  return dict(
    delta1=delta_forward(g, d, config),
    delta2=delta_legs(g, d),
    delta3=_curve(chi3, d.posture),
    delta4=_curve(chi4, d.height),
    delta5=_curve(chi5, d.reversal),
    chi3=chi3.mean(),
    chi4=chi4.mean(),
    chi5=chi5.mean(),
  )


# ---------------------------------------------------------------------------- shared parts
def walk_base(
  pos: jax.Array, c1: ArrayLike, c2: ArrayLike, alpha: ArrayLike, x_limit: ArrayLike, x_target: Sequence[ArrayLike]
) -> jax.Array:
  """max(Σ_i 1 / (c1 + |x_t - x̃_i|^α) - c2, 0), x̃_i = (min(x_i, S), y_i, z_i); Eq 3.2 / 4.1.

  ``pos``: (N, 3) final positions (m).
  """
  clamped = pos.at[:, 0].set(jp.minimum(pos[:, 0], x_limit))
  dist = jp.linalg.norm(jp.stack([jp.asarray(v) for v in x_target]) - clamped, axis=-1)
  return jp.maximum((1.0 / (c1 + dist**alpha)).sum() - c2, 0.0)


def gate(x: ArrayLike, y: ArrayLike, threshold: ArrayLike) -> jax.Array:
  """g(x, y) = y if x >= threshold else 1 (Ch4 Eq 4.5 with threshold ρ x_max; Ch5 Eq 5.3, α)."""
  return jp.where(x >= threshold, y, 1.0)
