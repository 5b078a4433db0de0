"""Fitness kernels for evolution, accumulated inside the rollout scan (thesis Ch3 §3.2.3,
Ch4 §4.2.3 with App. A.1 and Table B.1, Ch5 §5.2.2).

Each thesis fitness is a pure accumulator triple (:class:`Fitness`)::

    fit = ch4_fitness()
    acc = fit.init(robots)                    # O(1) memory in the episode length T
    acc = fit.update(acc, info, params)       # once per 30 Hz control step, inside lax.scan
    terms = fit.finalize(acc, params)         # {'f1', 'delta1'..'delta5', 'fitness_1', ..., 'total'}

``info`` is a :class:`StepInfo` (robot axis first).  Every constant of the printed formulas
(weights K_j, c1, c2, α, S, x_t, I, the δ constants, ρ, v_max, ...) lives in a Params pytree
(:class:`Ch3Params`, :class:`Ch4Params`, :class:`Ch5Params`) with the thesis defaults, so a
sweep over weights is ``jax.vmap`` over params.  Higher fitness is better.

The thesis's ``Fitness = 1/M Σ_M ...`` (Eq 3.5, 4.7) averages M evaluations; that average
belongs to the caller (vmap M scenes, mean of ``total``), not to these kernels.

Conventions where the thesis is silent (all "(ours)"):

* Time: the t = 0 state (reset) is the reference for differences (θ_{t-1} in Eq A.1, the
  area a robot was in before a Ch5 entry).  Pass it as ``init(robots, reference=info0)``;
  without it the first update is the reference: it adds no joint-angle difference and its
  target area is not an entry.  All other sums (Eq 3.3, A.2-A.4) run over every update.
* δ1 (Eq 4.2) and Ch5's v̄ (Eq 5.2) need one velocity per robot; by default
  (``FitnessConfig.velocity='mean'``) δ1 uses the time mean of the per-step cosine between
  the front axis and the velocity (as App. A.2's reward version sums per-step cosines) and
  v̄ the time mean of the per-step speed; ``'final'`` uses the last step's velocity instead.
  A velocity slower than ``DeltaParams.v_eps`` has no direction: its cosine is 0.
* δ5 (Eq A.4) sign of a zero velocity: |θ̇| <= ``sign_eps`` has no direction and keeps
  the joint's last direction, so + 0 − is one reversal and a joint's first move is none.
* Text fixes: App. A.1 prints "θ_{i,j,max} and θ_{i,j,max}" for the range of Eq A.1 (the
  second is θ_min) and "θ_{i,j,t}" for the angular velocity of Eq A.4 (θ̇); read so here.
* A non-finite value anywhere in a StepInfo makes every term of that scene NaN (and
  ``valid`` False) so the caller ranks it worst instead of a NaN hiding in a comparison.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, NamedTuple, Optional, Sequence, Tuple

import jax
import jax.numpy as jp
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import check_choice, check_curve, check_instance, check_leaf, check_leaves, check_vector
from mjxswarm.measures import stepinfo
from mjxswarm.sim.physics import CONTROL_DT
from mjxswarm.sim.robot import N_JOINTS
from mjxswarm.measures.stepinfo import DeltaCurve, StepInfo, delta_curve, legs_size_cos, speed_trapezoid


def _check_walk(owner: str, p: Any) -> None:
  """Eq 3.2 / 4.1's constants: 1 / (c1 + |x_t - x̃|^α) stays finite for c1 > 0, α >= 0."""
  check_leaf(owner, 'c1', p.c1, 0.0, low_open=True)
  check_leaves(owner, p, ('c2', 'alpha'), 0.0)
  check_leaf(owner, 'x_limit', p.x_limit, note=' (m)')
  check_vector(owner, 'x_target', p.x_target, 3, note=' (m)')
  check_instance(owner, 'delta', p.delta, DeltaParams)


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


@struct.dataclass
class Ch3Params:
  """Ch3 Eq 3.2-3.5 constants; defaults Table 3.2, Environment 2 (``ch3_params('env1')``).

  Attributes:
    c1, c2, alpha: c1, c2, α of Eq 3.2.
    x_limit: S, the upper limit of x in x̃_i (m).
    x_target: x_t (m).  Table 3.2 does not give it; (10000, 0, 0) is ours: with it the
      printed c2 = 9.895e-2 is about the start value of the sum, 10 / (1 + √10⁴) = 0.0990
      for 10 robots near x = 0, so c2 cancels it and fitness_1 grows almost linearly with
      progress (the "pseudo-linearization" Ch3 gives c2 for; Table B.1's x_t = (1000, 0, 0)
      would leave fitness_1 ≈ 0.21 at the start).
    follow_x: I, fitness_2 counts only while x_i > I (m).
    x_step: x beyond which a robot has climbed the step (m).
    k1, k2, k3: K_1..K_3.
    delta: δ1, δ2 constants.  Ch3 says only that they are cosine similarities, so ours:
      δ1 as Eq 4.2 with K_δ1 = 1 and δ2 as Eq 4.3 with K_δ2 = 1, c3 = 0, β = 1 (the plain
      cosine of φ_i and 1).
  """

  c1: float = 1.0
  c2: float = 9.895e-2
  alpha: float = 0.5
  x_limit: float = 45.0
  x_target: Tuple[float, float, float] = (10000.0, 0.0, 0.0)
  follow_x: float = 12.5
  x_step: float = 16.5
  k1: float = 50.0
  k2: float = 4.0e-4
  k3: float = 3.0
  delta: DeltaParams = DeltaParams(c3=0.0, beta=1.0)

  def __post_init__(self):
    _check_walk('Ch3Params', self)
    check_leaves('Ch3Params', self, ('follow_x', 'x_step'))
    check_leaves('Ch3Params', self, ('k1', 'k2', 'k3'), note=' (a weight K_j; negative penalises the term)')


@struct.dataclass
class Ch4Params:
  """Ch4 Eq 4.1-4.7 constants; defaults Table B.1, Exp-1 (setting 1-A).

  Attributes:
    c1, c2, alpha, x_limit (S), x_target (x_t), follow_x (I): as Eq 4.1 / 4.6.
    k1, k2: K_1, K_2 of Eq 4.7.
    rho: ρ of the gate g(x, y, ρ), Eq 4.5.
    x_max: the theoretical maximum of x = f1 δ1 δ2; <= 0 derives it from the other
      constants and the robot count (:func:`theoretical_x_max`).
    use_deltas: > 0.5 multiplies f1 by δ1 δ2 (off in setting 0-A).
    use_gate: > 0.5 multiplies by g(f1 δ1 δ2, δ3 δ4 δ5, ρ) (on in 0-C and Exp-1).
    delta: δ1-δ5 constants.
  """

  c1: float = 1.0
  c2: float = 0.01
  alpha: float = 0.5
  x_limit: float = 80.0
  x_target: Tuple[float, float, float] = (1000.0, 0.0, 0.0)
  follow_x: float = 40.0
  k1: float = 3190.7
  k2: float = 4.0e-4
  rho: float = 0.6
  x_max: float = 0.0
  use_deltas: float = 1.0
  use_gate: float = 1.0
  delta: DeltaParams = DeltaParams()

  def __post_init__(self):
    _check_walk('Ch4Params', self)
    check_leaves('Ch4Params', self, ('follow_x', 'x_max'))
    check_leaves('Ch4Params', self, ('k1', 'k2'), note=' (a weight K_j; negative penalises the term)')
    check_leaves('Ch4Params', self, ('rho', 'use_deltas', 'use_gate'), 0.0, high=1.0)


@struct.dataclass
class Ch5Params:
  """Ch5 Eq 5.1-5.5 constants (path formation).

  Attributes:
    k1: K_1.  Ch5 gives none; 100 is ours (K_1 fitness_1 <= 100 · v_max · 5.12 ≈ 12 against
      about 200 target arrivals, so "K_2 fitness_2 ≫ K_1 fitness_1").
    k2: K_2 = 1.0 (Ch5 §5.3).
    a, v_max: trapezoid slope and target speed (m/step) of f_v, Eq 5.2.  Ch5 gives no
      values; Table B.3's a = 1.25, v_max = 0.024 m/step (0.72 m/s) are ours.
    alpha: α of g(x, y), Eq 5.3.  Ours: 0.6 · v_max · K_δ1 · K_δ2 = 0.0144, Ch4's ρ = 0.6
      of the largest x = f_v δ1 δ2 (Table B.3's α = 0.04 is for Ch7's r1 and exceeds it).
    control_dt: seconds per step, converting StepInfo.vel (m/s) to m/step.
    alternate: > 0.5 (default) counts an entry into a target area only when it is not the
      area the robot visited last (§5.1.1, §5.2.2: robots "visit two target areas
      alternately"); <= 0.5 counts every entry from outside, Eq 5.4 read literally ("if
      robot i enters a target area").  Ours: alternation, because with every entry counted
      a robot that steps in and out at one area's rim scores without travelling.  Either
      way a robot standing inside an area does not count again.
    delta: δ1-δ5 constants (Table B.1, "shared in Chapter 5").
  """

  k1: float = 100.0
  k2: float = 1.0
  a: float = 1.25
  v_max: float = 0.024
  alpha: float = 0.0144
  control_dt: float = CONTROL_DT
  alternate: float = 1.0
  delta: DeltaParams = DeltaParams()

  def __post_init__(self):
    check_leaves('Ch5Params', self, ('k1', 'k2'), note=' (a weight K_j; negative penalises the term)')
    check_leaves('Ch5Params', self, ('a', 'v_max', 'control_dt'), 0.0, low_open=True)
    check_leaf('Ch5Params', 'alpha', self.alpha, 0.0)
    check_leaf('Ch5Params', 'alternate', self.alternate, 0.0, 1.0)
    check_instance('Ch5Params', 'delta', self.delta, DeltaParams)


CH3_ENVS = ('env1', 'env2')
CH4_SETTINGS = ('0-A', '0-B', '0-C', '1-A', '1-B', '1-C')
CH5_STAGES = ('preliminary', 'path')


def ch3_params(env: str = 'env2') -> Ch3Params:
  """Table 3.2 columns: ``'env1'`` (corridor) or ``'env2'`` (step).  M (1 or 3) is the caller's."""
  if env not in CH3_ENVS:
    raise ValueError(f'ch3_params(env={env!r}); allowed: {list(CH3_ENVS)}')
  if env == 'env1':
    return Ch3Params(follow_x=20.0, k2=2.0e-3, k3=0.0)
  return Ch3Params()


def ch4_params(setting: str) -> Ch4Params:
  """Params of a Ch4 setting (§4.2.4, Table B.1).

  Exp-0 (single robot, K_2 = 0, c2 = 1e-3): ``'0-A'`` fitness_1 = f1; ``'0-B'`` f1 δ1 δ2;
  ``'0-C'`` f1 δ1 δ2 · g(f1 δ1 δ2, δ3 δ4 δ5, ρ).  Exp-1 (10 robots, c2 = 0.01, I = 40,
  K_2 = 4e-4, 0-C's fitness_1): ``'1-A'`` standard; ``'1-B'`` the same fitness (it differs
  only in starting from a fresh population); ``'1-C'`` K_2 = 0 (fitness_2 still reported).
  Table B.1 gives no I for Exp-0; 40 is kept (ours; irrelevant with K_2 = 0).
  """
  if setting not in CH4_SETTINGS:
    raise ValueError(f'ch4_params(setting={setting!r}); allowed: {list(CH4_SETTINGS)}')
  if setting.startswith('0'):
    return Ch4Params(c2=1.0e-3, k2=0.0, use_deltas=float(setting != '0-A'), use_gate=float(setting == '0-C'))
  return Ch4Params(k2=0.0 if setting == '1-C' else 4.0e-4)


def ch5_params(stage: str = 'path') -> Ch5Params:
  """``'preliminary'`` (one robot learns to walk, K_2 = 0) or ``'path'`` (K_2 = 1), §5.2.3."""
  if stage not in CH5_STAGES:
    raise ValueError(f'ch5_params(stage={stage!r}); allowed: {list(CH5_STAGES)}')
  return Ch5Params(k2=0.0) if stage == 'preliminary' else Ch5Params()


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


def _gait_init(robots: int, reference: Optional[StepInfo]) -> GaitAcc:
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


def _gait_update(g: GaitAcc, info: StepInfo, d: DeltaParams) -> GaitAcc:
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


def _robot_cos(g: GaitAcc, config: FitnessConfig):
  if config.velocity == 'final':
    return g.last_forward
  return g.forward / jp.maximum(g.steps, 1)


def _robot_speed(g: GaitAcc, config: FitnessConfig):
  if config.velocity == 'final':
    return g.last_speed
  return g.speed / jp.maximum(g.steps, 1)


def delta_forward(g: GaitAcc, d: DeltaParams, config: FitnessConfig = FitnessConfig()) -> jax.Array:
  """δ1 = K_δ1 · max(mean_i cos(f, v_i), 0), Ch4 Eq 4.2."""
  return d.k_forward * jp.maximum(_robot_cos(g, config).mean(), 0.0)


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


def mark_invalid(terms: dict, finite: jax.Array) -> dict:
  """Every term NaN where ``finite`` is False, plus ``valid`` = ``finite``: how a fitness says
  that its inputs were not finite (the engine then ranks the scene worst)."""
  out = {k: jp.where(finite, jp.asarray(v, jp.float32), jp.nan) for k, v in terms.items()}
  out['valid'] = finite
  return out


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


def theoretical_x_max(params: Ch4Params, robots: int) -> jax.Array:
  """Largest f1 δ1 δ2 (ours; Eq 4.5 says only "theoretical maximum of x").

  Every robot at the clamp point nearest x_t (distance max(x_t,x - S, 0)), δ1 = K_δ1 and
  δ2 -> K_δ2 (its supremum).
  """
  d = jp.maximum(jp.asarray(params.x_target[0]) - params.x_limit, 0.0)
  f1 = jp.maximum(robots / (params.c1 + d**params.alpha) - params.c2, 0.0)
  return f1 * params.delta.k_forward * params.delta.k_legs


def gate(x: ArrayLike, y: ArrayLike, threshold: ArrayLike) -> jax.Array:
  """g(x, y) = y if x >= threshold else 1 (Ch4 Eq 4.5 with threshold ρ x_max; Ch5 Eq 5.3, α)."""
  return jp.where(x >= threshold, y, 1.0)


# ---------------------------------------------------------------------------- accumulators
class Fitness(NamedTuple):
  """``init(robots, reference=None) -> Acc``, ``update(acc, info, params) -> Acc``,
  ``finalize(acc, params) -> {term: ()}``.  All pure; vmap over scenes and params."""

  init: Callable
  update: Callable
  finalize: Callable


@struct.dataclass
class SwarmAcc:
  """Ch3 / Ch4 accumulator of one scene."""

  gait: GaitAcc
  follow: jax.Array  # (N,) int32 Σ_t f_2,t,i
  pos: jax.Array  # (N, 3) latest position
  climbs: jax.Array  # (N,) int32 latest cumulative climbs


def _swarm_init(robots: int, reference: Optional[StepInfo] = None) -> SwarmAcc:
  return SwarmAcc(
    gait=_gait_init(robots, reference),
    follow=jp.zeros(robots, jp.int32),
    pos=jp.zeros((robots, 3)),
    climbs=jp.zeros(robots, jp.int32),
  )


def _swarm_update(acc: SwarmAcc, info: StepInfo, p) -> SwarmAcc:
  follow = info.sees_led_front & (info.pos[:, 0] > p.follow_x)
  return acc.replace(
    gait=_gait_update(acc.gait, info, p.delta),
    follow=acc.follow + follow.astype(jp.int32),
    pos=info.pos,
    climbs=jp.asarray(info.climbs, jp.int32),
  )


def climbs_total(acc: SwarmAcc, x_step: ArrayLike) -> jax.Array:
  """fitness_3 of Eq 3.4 in the re-placing step arena: Σ_i (climbs_i + [x_i > x_step]) at
  the end (every re-placement is a climb; a robot still past x_step counts once more)."""
  return (acc.climbs + (acc.pos[:, 0] > x_step)).sum().astype(jp.float32)


def ch3_fitness(config: FitnessConfig = FitnessConfig()) -> Fitness:
  """Ch3 Eq 3.2-3.5 with :class:`Ch3Params`.

  Terms: ``f1`` (the max(...) part of Eq 3.2 at the final positions), ``delta1``,
  ``delta2``, ``fitness_1`` = f1 δ1 δ2, ``fitness_2`` (Eq 3.3: robot-steps with an LED in
  the front two camera sectors while x_i > I), ``fitness_3`` (Eq 3.4), ``total`` =
  Σ_j K_j fitness_j (Eq 3.5 for one evaluation), plus ``chi3``-``chi5``, ``delta3``-``delta5``
  (logged only) and ``valid``.

  fitness_3 (ours for the re-placing step arena): Σ_i (climbs_i + [x_i > x_step]) at the
  end, i.e. every re-placement counts one climb and a robot still beyond x_step at the
  last step counts once more (literally Eq 3.4 when robots are never re-placed).
  """

  def finalize(acc: SwarmAcc, p: Ch3Params) -> dict:
    terms = delta_terms(acc.gait, p.delta, config)
    f1 = walk_base(acc.pos, p.c1, p.c2, p.alpha, p.x_limit, p.x_target)
    fit1 = f1 * terms['delta1'] * terms['delta2']
    fit2 = acc.follow.sum().astype(jp.float32)
    fit3 = climbs_total(acc, p.x_step)
    terms.update(f1=f1, fitness_1=fit1, fitness_2=fit2, fitness_3=fit3, total=p.k1 * fit1 + p.k2 * fit2 + p.k3 * fit3)
    return mark_invalid(terms, acc.gait.finite)

  return Fitness(_swarm_init, _swarm_update, finalize)


def ch4_fitness(config: FitnessConfig = FitnessConfig()) -> Fitness:
  """Ch4 Eq 4.1-4.7 with :class:`Ch4Params` (settings via :func:`ch4_params`).

  fitness_1 = f1 · [δ1 δ2] · [g(f1 δ1 δ2, δ3 δ4 δ5, ρ)], the bracketed factors switched by
  ``use_deltas`` / ``use_gate``; g opens (= δ3 δ4 δ5) when f1 δ1 δ2 >= ρ x_max.
  fitness_2 as Eq 4.6; total = K_1 fitness_1 + K_2 fitness_2 (Eq 4.7, one evaluation).
  Terms: ``f1``, ``delta1``-``delta5``, ``chi3``-``chi5``, ``x_max``, ``gate`` (g's value),
  ``gate_open``, ``fitness_1``, ``fitness_2``, ``total``, ``valid``.
  """

  def finalize(acc: SwarmAcc, p: Ch4Params) -> dict:
    terms = delta_terms(acc.gait, p.delta, config)
    f1 = walk_base(acc.pos, p.c1, p.c2, p.alpha, p.x_limit, p.x_target)
    d12 = terms['delta1'] * terms['delta2']
    x = f1 * d12
    x_max = jp.where(p.x_max > 0, p.x_max, theoretical_x_max(p, acc.pos.shape[0]))
    g = gate(x, terms['delta3'] * terms['delta4'] * terms['delta5'], p.rho * x_max)
    fit1 = f1 * jp.where(p.use_deltas > 0.5, d12, 1.0) * jp.where(p.use_gate > 0.5, g, 1.0)
    fit2 = acc.follow.sum().astype(jp.float32)
    terms.update(
      f1=f1,
      x_max=x_max,
      gate=g,
      gate_open=(x >= p.rho * x_max).astype(jp.float32),
      fitness_1=fit1,
      fitness_2=fit2,
      total=p.k1 * fit1 + p.k2 * fit2,
    )
    return mark_invalid(terms, acc.gait.finite)

  return Fitness(_swarm_init, _swarm_update, finalize)


@struct.dataclass
class TargetAcc:
  """Ch5 accumulator of one scene."""

  gait: GaitAcc
  entries: jax.Array  # (N,) int32 f_target,i(t), Eq 5.4
  area: jax.Array  # (N,) int32 target area at the previous step, -1 outside
  last: jax.Array  # (N,) int32 last target area visited, -1 none yet


def _target_init(robots: int, reference: Optional[StepInfo] = None) -> TargetAcc:
  area = jp.full(robots, -1, jp.int32) if reference is None else jp.asarray(reference.target, jp.int32)
  return TargetAcc(gait=_gait_init(robots, reference), entries=jp.zeros(robots, jp.int32), area=area, last=area)


def _target_update(acc: TargetAcc, info: StepInfo, p: Ch5Params) -> TargetAcc:
  target = jp.asarray(info.target, jp.int32)
  # Without a reference the first update only says where each robot starts.
  area = jp.where(acc.gait.started, acc.area, target)
  last = jp.where(acc.gait.started, acc.last, target)
  entered = (target >= 0) & (target != area)
  counted = entered & ((target != last) | (p.alternate <= 0.5))
  return acc.replace(
    gait=_gait_update(acc.gait, info, p.delta),
    entries=acc.entries + counted.astype(jp.int32),
    area=target,
    last=jp.where(entered, target, last),
  )


def ch5_fitness(config: FitnessConfig = FitnessConfig()) -> Fitness:
  """Ch5 Eq 5.1-5.5 with :class:`Ch5Params`.

  fitness_1 = f_v δ1 δ2 · g(f_v δ1 δ2, δ3 δ4 δ5) with g's threshold α (Eq 5.1, 5.3);
  v̄ = mean_i |v_i| in m/step (Eq 5.2).  fitness_2 = Σ_i f_target,i (Eq 5.4): entries into
  a target area, with ``alternate`` (default) counted only when the area differs from the
  one the robot visited last ("visit two target areas alternately"; the first entry
  counts; a robot starting inside an area has visited it), else every entry from outside.
  F = K_1 fitness_1 + K_2 fitness_2 (Eq 5.5).
  Terms: ``v_bar``, ``f_v``, ``delta1``-``delta5``, ``chi3``-``chi5``, ``gate``,
  ``gate_open``, ``fitness_1``, ``fitness_2``, ``total``, ``valid``.
  """

  def finalize(acc: TargetAcc, p: Ch5Params) -> dict:
    terms = delta_terms(acc.gait, p.delta, config)
    v_bar = _robot_speed(acc.gait, config).mean() * p.control_dt
    f_v = speed_trapezoid(v_bar, p.a, p.v_max)
    x = f_v * terms['delta1'] * terms['delta2']
    g = gate(x, terms['delta3'] * terms['delta4'] * terms['delta5'], p.alpha)
    fit1 = x * g
    fit2 = acc.entries.sum().astype(jp.float32)
    terms.update(
      v_bar=v_bar,
      f_v=f_v,
      gate=g,
      gate_open=(x >= p.alpha).astype(jp.float32),
      fitness_1=fit1,
      fitness_2=fit2,
      total=p.k1 * fit1 + p.k2 * fit2,
    )
    return mark_invalid(terms, acc.gait.finite)

  return Fitness(_target_init, _target_update, finalize)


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


FITNESSES = {'ch3': ch3_fitness, 'ch4': ch4_fitness, 'ch5': ch5_fitness, 'distance': distance_fitness}
"""Fitness name -> factory ``(FitnessConfig) -> Fitness``; :func:`register` adds one."""
PARAMS = {'ch3': Ch3Params, 'ch4': Ch4Params, 'ch5': Ch5Params, 'distance': DistanceParams}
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


def accumulate(fitness: Fitness, infos: StepInfo, params: Any, reference: Optional[StepInfo] = None) -> dict:
  """Runs ``fitness`` over a stacked trajectory (every StepInfo leaf has a leading T axis)
  with ``lax.scan``; returns the finalized terms.  Pure: vmap it over scenes or params."""
  acc = fitness.init(infos.pos.shape[1], reference)
  acc, _ = jax.lax.scan(lambda a, info: (fitness.update(a, info, params), None), acc, infos)
  return fitness.finalize(acc, params)
