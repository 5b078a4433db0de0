"""Per-step PPO rewards of Ch7 §7.3.3 (Eq 7.5-7.8), with the windowed δ1-δ5 of App. A.2
and the constants of Table B.3.

A reward is a pure accumulator pair, called once per 30 Hz control step inside the
rollout's ``lax.scan``::

    p = reward_params('D')
    st = init(robots, reference=info0, params=p)   # info0: the t = 0 (reset) StepInfo
    st, r, terms = step(st, info, p, episode)       # r: (N,), terms: {name: (N,)}

``info`` is a :class:`mjxswarm.measures.stepinfo.StepInfo` (robot axis first).  ``episode`` may be a
traced int, so Setting C's switch works inside ``lax.scan``; ``init``/``step`` vmap over
scenes and over stacked :class:`RewardParams`.

The formulas, per robot i at control step t (1-based; T_r1 = ``params.window``):

* Eq 7.5  r1 = K1 · f_vx · Π_{k=1..5} δk
* Eq 7.6  f_vx = min(v_max, a v_x, a (2 v_max - v_x)), v_x in m/step.  As printed there is
  no floor: walking backwards (v_x < 0) or faster than 2 v_max gives f_vx < 0, so r1 < 0.
* Eq A.5  δ1 = K_δ1 Σ_τ max(f·v_τ / (|f| |v_τ|), 0)
* Eq A.6  δ2 = K_δ2 · |φ| / (|φ| + c) · (φ·1 / (|φ| |1|))^β,
  Eq A.7  φ_j = Σ_τ |θ_{j,τ} - θ_{j,τ-1}| / (θ_{j,max} - θ_{j,min})
* Eq A.8  δk = min(c'_δk / (1 + c''_δk χ_δk^γ_δk), 1) · a_δk + b_δk, k ∈ {3, 4, 5}, with
  Eq A.9  χ_δ3 = Σ_τ |b_roll - θ_roll,τ| + |b_pitch - θ_pitch,τ|,
  Eq A.10 χ_δ4 = Σ_τ |b_pb - I_pb,τ|,
  Eq A.11 χ_δ5 = 1/N_J Σ_j Σ_τ f_s(θ̇_{j,τ}, θ̇_{j,τ-1}), f_s = [sign x ≠ sign y]
* Eq 7.7  r2 = K2 · r_follow, r_follow = 1 if an LED is seen in A_follow (``sees_led_front``)
* Eq 7.8  g(x) = 1 if x >= α else 0
* §7.3.3  A: r = r1;  B: r = r1 + r2;  C: r = r1 if episode < E_r_change else r1 + r2;
  D: r = r1 + g(r1) r2.  §7.5: D′ ('D1') and D″ ('D2') use D's reward; they differ in
  terrain only (:func:`terrain_is_rough`).

where Σ_τ runs over the last T_r1 steps, τ = t - T_r1 + 1 .. t.

Text reconstructions: App. A.2 prints the window sums as Σ_{t}^{t+T_r1-1} x_{t-T_r1+1}
(and x_{t-T_r1+1} - x_{t-T_r1} inside φ and f_s), i.e. the summation variable and the
current step share the name t; substituting τ = k - T_r1 + 1 for the summation variable k
gives the window above.  Eq A.11 prints Σ_{i=1}^{N_J} over a summand indexed by j (read as
one joint index), and A.10's closing sentence says "I_pb,t is set as 0.5224" where b_pb is
meant (as A.3's b_IRb).

Where the thesis is silent (all "(ours)"):

* Window start.  App. A.2 pads the steps before the episode (v_{t<=0} = 0, θ_{t<=0} = 0,
  θ_roll/pitch,t<=0 = b_roll/pitch, I_pb,t<=0 = b_pb, θ̇_{t<=0} = 0), so every padded slot
  adds 0 to its sum: the ring buffers start at zero and δ1 ramps up over the first T_r1
  steps.  The first real difference (τ = 1) is taken against the ``reference`` (t = 0,
  reset) state instead of the printed θ_0 = 0, so a reset pose with bent joints is not
  rewarded as motion.  App. A.2 ends "δ1 to δ5 are available when t > T_r1";
  ``RewardConfig(window_start='wait')`` takes that literally: r1 = 0 for t <= T_r1 (the
  padded δs are still reported).  Default ``'pad'``.
* Velocity (Eq 7.6, A.5).  ``RewardConfig(velocity='instant')`` (default): v = StepInfo.vel
  (m/s) × control_dt, the torso velocity at the step; ``'displacement'``: v = pos_t -
  pos_{t-1} (the MuJoCo-benchmark style of footnote *2), the first against the reference.
  A velocity shorter than ``v_eps`` (m/s, or its m/step equivalent) has no direction: its
  cosine is 0 (as the padded v = 0).
* f_s's sign of a zero joint velocity: |θ̇| <= ``sign_eps`` has no direction and keeps the
  joint's last direction, so + 0 − is one reversal and a joint's first move is none (the
  convention of :mod:`mjxswarm.measures.stepinfo`).  The reference's velocity seeds the direction.
* |φ| = 0 (no joint moved in the window) gives δ2 = 0 (its cosine is 0/0 there).
* Episode index: 0-based, the caller's counter.  The printed C condition ``episode <
  E_r_change`` is applied literally, so with E_r_change = 50 the first 50 episodes
  (0..49) are r1 only; D″'s "rough terrain after the 70th episode" likewise is episode
  >= 70.
* A non-finite value anywhere in a scene's StepInfo (reference included) makes every term
  and the reward of every robot in that scene NaN from that step to the end of the
  episode, so it is never averaged away once it leaves the window.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Dict, NamedTuple, Tuple

import jax
import jax.numpy as jp
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import check_choice, check_curve, check_int, check_leaf, check_leaves

# The same step view, finiteness test, zero-sign rule and δ kernels as the Ch4-6 fitness.
from mjxswarm.measures import stepinfo
from mjxswarm.measures.stepinfo import DeltaCurve, StepInfo, delta_curve, speed_trapezoid
from mjxswarm.sim.physics import CONTROL_DT
from mjxswarm.sim.robot import N_JOINTS

SETTINGS = ('A', 'B', 'C', 'D', 'D1', 'D2')
"""Ch7 reward settings: §7.4's A-D, §7.5's D′ ('D1', rough terrain) and D″ ('D2', flat then rough)."""
FLAT_SETTINGS = ('A', 'B', 'C', 'D')
"""The settings of one task (the flat field): they differ in :class:`RewardParams`' ``use_*`` flags
alone, so they can train side by side in one program (``mjxswarm.rl.train.TrainConfig.settings``).
D′ and D″ change the terrain."""
E_TERRAIN_CHANGE = 70
"""D″ trains on the flat field for this many episodes, then on the rough field (§7.5)."""


# ---------------------------------------------------------------------------- params
@struct.dataclass
class RewardParams:
  """Constants of Eq 7.5-7.8 and App. A.2; defaults Table B.3 (setting D's combination).

  Attributes:
    k1, k2: K_1 (Eq 7.5), K_2 (Eq 7.7).
    a, v_max: slope and target speed (m/step) of f_vx, Eq 7.6.
    alpha: α, the threshold of g, Eq 7.8.
    e_r_change: E_r_change, Setting C's switch episode.
    window: T_r1, steps in the δ windows.  Static (it fixes the ring buffers' shape); the
      state from :func:`init` must have been built with the same value.
    k_forward: K_δ1 (Eq A.5).  k_legs, c, beta: K_δ2, c, β (Eq A.6).
    posture, height, reversal: Eq A.8 constants of δ3, δ4, δ5, stored as
      :class:`DeltaCurve` with c4 = c', c5 = c''.
    b_roll, b_pitch: standard roll, pitch (rad), Eq A.9.  b_pb: standard bottom proximity
      value, Eq A.10.
    v_eps: speed (m/s) below which a velocity has no direction (ours).
    sign_eps: |θ̇| (rad/s) at or below which a joint has no direction (ours).
    control_dt: seconds per control step (m/s -> m/step for v_x).
    use_r2, use_switch, use_gate: > 0.5 switches on the parts of the setting (see
      :func:`combine`): r2 at all; only from episode E_r_change (C); gated by g(r1) (D).
  """

  k1: float = 1.0
  k2: float = 0.3
  a: float = 1.25
  v_max: float = 0.024
  alpha: float = 0.04
  e_r_change: int = 50
  window: int = struct.field(pytree_node=False, default=50)
  k_forward: float = 0.02
  k_legs: float = 1.0
  c: float = 2.0
  beta: float = 4.0
  posture: DeltaCurve = DeltaCurve(c4=10.0, c5=1.5e-2, gamma=2.0, a=0.7, b=0.9)
  height: DeltaCurve = DeltaCurve(c4=300.0, c5=0.2, gamma=2.0, a=0.66, b=0.94)
  reversal: DeltaCurve = DeltaCurve(c4=4.0e11, c5=8.0e-6, gamma=6.0, a=1.1, b=0.9)
  b_roll: float = 0.0
  b_pitch: float = 0.0
  b_pb: float = 0.5224
  v_eps: float = 1e-6
  sign_eps: float = 0.0
  control_dt: float = CONTROL_DT
  use_r2: float = 1.0
  use_switch: float = 0.0
  use_gate: float = 1.0

  def __post_init__(self):
    # see config.check_leaf: numbers are checked here; swept arrays are left alone
    check_leaves('RewardParams', self, ('k1', 'k2'), note=' (a weight K_j; negative penalises the term)')
    check_leaves('RewardParams', self, ('alpha', 'k_forward', 'k_legs', 'c', 'v_eps', 'sign_eps'), 0.0)
    check_leaves('RewardParams', self, ('a', 'v_max', 'control_dt'), 0.0, low_open=True)
    check_leaf('RewardParams', 'e_r_change', self.e_r_change, 0.0, whole=True, note=' (episodes)')
    check_int('RewardParams', 'window', self.window, note=' (steps; static)')
    check_leaf('RewardParams', 'beta', self.beta, 0.0, whole=True, note=' (cos^β of a negative cosine needs a whole β)')
    for curve in ('posture', 'height', 'reversal'):
      check_curve('RewardParams', curve, getattr(self, curve), DeltaCurve)
    check_leaves('RewardParams', self, ('b_roll', 'b_pitch'), -math.pi, high=math.pi, note=' (rad)')
    check_leaf('RewardParams', 'b_pb', self.b_pb, 0.0, 1.0, note=' (an IR value)')
    check_leaves('RewardParams', self, ('use_r2', 'use_switch', 'use_gate'), 0.0, high=1.0)


def reward_params(setting: str, **overrides: Any) -> RewardParams:
  """Params of a Ch7 reward setting (§7.3.3, §7.5); ``overrides`` replace fields.

  'A': r1.  'B': r1 + r2.  'C': r1, then r1 + r2 from episode E_r_change.
  'D', 'D1' (D′), 'D2' (D″): r1 + g(r1) r2.
  """
  if setting not in SETTINGS:
    raise ValueError(f'reward_params(setting={setting!r}); allowed: {list(SETTINGS)}')
  fields = [f.name for f in dataclasses.fields(RewardParams)]
  unknown = sorted(set(overrides) - set(fields))
  if unknown:
    raise ValueError(f'reward_params(..., {unknown[0]}=...); allowed fields: {fields}')
  values = setting_flags(setting)
  values.update(overrides)
  return RewardParams(**values)


def setting_flags(setting: str) -> Dict[str, float]:
  """``{'use_r2': .., 'use_switch': .., 'use_gate': ..}``: the :class:`RewardParams` flags that
  make ``setting`` (see :func:`combine`)."""
  if setting not in SETTINGS:
    raise ValueError(f'setting_flags(setting={setting!r}); allowed: {list(SETTINGS)}')
  flags = dict(A=(0.0, 0.0, 0.0), B=(1.0, 0.0, 0.0), C=(1.0, 1.0, 0.0))
  use_r2, use_switch, use_gate = flags.get(setting, (1.0, 0.0, 1.0))
  return dict(use_r2=use_r2, use_switch=use_switch, use_gate=use_gate)


def terrain_is_rough(setting: str, episode: ArrayLike) -> jax.Array:
  """Whether ``setting`` trains on the rough field in (0-based) ``episode`` (§7.5).

  D′ ('D1'): always; D″ ('D2'): from episode :data:`E_TERRAIN_CHANGE`; the others: never.
  ``episode`` may be traced.
  """
  if setting not in SETTINGS:
    raise ValueError(f'terrain_is_rough(setting={setting!r}); allowed: {list(SETTINGS)}')
  episode = jp.asarray(episode)
  if setting == 'D1':
    return jp.ones(episode.shape, bool)
  if setting == 'D2':
    return episode >= E_TERRAIN_CHANGE
  return jp.zeros(episode.shape, bool)


@dataclasses.dataclass(frozen=True)
class RewardConfig:
  """Static choices the thesis leaves open (ours; see the module docstring).

  Attributes:
    window_start: ``'pad'`` (the App. A.2 padding: r1 from the first step, δs over a
      zero-padded window) or ``'wait'`` (r1 = 0 until t > T_r1).
    velocity: ``'instant'`` (StepInfo.vel × control_dt) or ``'displacement'`` (pos_t -
      pos_{t-1}) for v_x and δ1's v.
  """

  window_start: str = 'pad'
  velocity: str = 'instant'

  def __post_init__(self):
    check_choice('RewardConfig', 'window_start', self.window_start, ['pad', 'wait'])
    check_choice('RewardConfig', 'velocity', self.velocity, ['displacement', 'instant'])


# ---------------------------------------------------------------------------- state
@struct.dataclass
class RewardState:
  """Windowed history of one scene: ring buffers of the last T_r1 per-step summands
  (slot (t-1) mod T_r1 holds step t; padded slots are 0), N robots, J = 12 joints."""

  t: jax.Array  # () int32 steps seen
  forward: jax.Array  # (T_r1, N) max(cos(f, v_τ), 0), Eq A.5
  joint_move: jax.Array  # (T_r1, N, J) |θ_τ - θ_{τ-1}| / span, Eq A.7
  posture: jax.Array  # (T_r1, N) |b_roll - θ_roll| + |b_pitch - θ_pitch|, Eq A.9
  height: jax.Array  # (T_r1, N) |b_pb - I_pb|, Eq A.10
  reversal: jax.Array  # (T_r1, N) 1/N_J Σ_j f_s, Eq A.11
  prev_angle: jax.Array  # (N, J) θ_{t-1}
  direction: jax.Array  # (N, J) int32 last nonzero sign of θ̇, 0 before the first move
  prev_pos: jax.Array  # (N, 3) torso position at t-1 (for velocity='displacement')
  finite: jax.Array  # () bool every input so far was finite


def init(robots: int, reference: StepInfo, params: RewardParams = RewardParams()) -> RewardState:
  """Empty window for ``robots`` robots; ``reference`` is the t = 0 (reset) StepInfo."""
  w = params.window  # an int >= 1: RewardParams checks it
  z = jp.zeros((w, robots))
  return RewardState(
    t=jp.zeros((), jp.int32),
    forward=z,
    joint_move=jp.zeros((w, robots, N_JOINTS)),
    posture=z,
    height=z,
    reversal=z,
    prev_angle=jp.asarray(reference.joint_angle, jp.float32),
    direction=stepinfo.sign(jp.asarray(reference.joint_vel), params.sign_eps),
    prev_pos=jp.asarray(reference.pos, jp.float32),
    finite=stepinfo.finite(reference),
  )


# ---------------------------------------------------------------------------- terms
def f_vx(v_x: jax.Array, params: RewardParams) -> jax.Array:
  """f_vx = min(v_max, a v_x, a (2 v_max - v_x)), Eq 7.6; ``v_x`` (N,) in m/step."""
  return speed_trapezoid(v_x, params.a, params.v_max)


def delta_legs(phi: jax.Array, params: RewardParams) -> jax.Array:
  """δ2 = K_δ2 · |φ| / (|φ| + c) · (φ·1 / (|φ| |1|))^β, Eq A.6; ``phi`` (N, J) -> (N,)."""
  size, cos = stepinfo.legs_size_cos(phi, params.c)
  return params.k_legs * size * cos**params.beta


def gate(x: jax.Array, alpha: ArrayLike) -> jax.Array:
  """g(x) = 1 if x >= α else 0, Eq 7.8 (NaN x gives NaN, not a closed gate)."""
  return jp.where(jp.isnan(x), jp.nan, jp.where(x >= alpha, 1.0, 0.0))


def combine(r1: jax.Array, r2: jax.Array, params: RewardParams, episode: ArrayLike) -> Tuple[jax.Array, jax.Array]:
  """Total reward of the setting encoded in ``params`` (§7.3.3) -> (r, w), r = r1 + w r2.

  w = use_r2 · [episode >= E_r_change if use_switch] · [g(r1) if use_gate]:
  A (0, ·, ·) r1; B (1, 0, 0) r1 + r2; C (1, 1, 0) r1 until E_r_change, then r1 + r2;
  D (1, 0, 1) r1 + g(r1) r2.  ``episode`` may be traced.
  """
  on = jp.where(params.use_switch > 0.5, jp.asarray(episode) >= params.e_r_change, True)
  w = jp.where(params.use_r2 > 0.5, 1.0, 0.0) * on.astype(jp.float32)
  w = w * jp.where(params.use_gate > 0.5, gate(r1, params.alpha), 1.0)
  return r1 + w * r2, w


def _step(state: RewardState, info: StepInfo, params: RewardParams, episode, config: RewardConfig):
  w = state.forward.shape[0]
  if params.window != w:
    raise ValueError(
      f'RewardParams.window={params.window} but the state was built with window {w}; allowed: the window passed to init'
    )
  t = state.t + 1
  slot = (t - 1) % w

  # v in m/step; δ1's cosine is scale free, so both sources share the m/s threshold.
  if config.velocity == 'instant':
    v = info.vel * params.control_dt
  else:
    v = info.pos - state.prev_pos
  speed = jp.linalg.norm(v, axis=-1)
  moving = speed > params.v_eps * params.control_dt
  fnorm = jp.linalg.norm(info.front, axis=-1)
  cos = jp.where(moving, (info.front * v).sum(-1) / jp.where(moving, fnorm * speed, 1.0), 0.0)
  # A NaN velocity must not read as "not moving" (comparisons with NaN are False).
  cos = jp.where(jp.isnan(speed), jp.nan, cos)

  span = info.joint_range[:, 1] - info.joint_range[:, 0]
  sign = stepinfo.sign(info.joint_vel, params.sign_eps)
  reversed_ = (sign != 0) & (state.direction != 0) & (sign != state.direction)
  state = state.replace(
    t=t,
    forward=state.forward.at[slot].set(jp.maximum(cos, 0.0)),
    joint_move=state.joint_move.at[slot].set(jp.abs(info.joint_angle - state.prev_angle) / span),
    posture=state.posture.at[slot].set(jp.abs(params.b_roll - info.roll) + jp.abs(params.b_pitch - info.pitch)),
    height=state.height.at[slot].set(jp.abs(params.b_pb - info.ir_bottom)),
    reversal=state.reversal.at[slot].set(reversed_.mean(-1)),
    prev_angle=info.joint_angle,
    direction=jp.where(sign != 0, sign, state.direction),
    prev_pos=info.pos,
    finite=state.finite & stepinfo.finite(info),
  )

  # Summing the buffer each step (not a running sum) keeps the window exact: no drift,
  # and a value that left the window is gone.
  chi3, chi4, chi5 = state.posture.sum(0), state.height.sum(0), state.reversal.sum(0)
  deltas = (
    params.k_forward * state.forward.sum(0),
    delta_legs(state.joint_move.sum(0), params),
    delta_curve(chi3, params.posture),
    delta_curve(chi4, params.height),
    delta_curve(chi5, params.reversal),
  )
  v_x = v[:, 0]
  fv = f_vx(v_x, params)
  r1 = params.k1 * fv * deltas[0] * deltas[1] * deltas[2] * deltas[3] * deltas[4]
  if config.window_start == 'wait':
    r1 = jp.where(t > w, r1, 0.0)
  r_follow = jp.asarray(info.sees_led_front).astype(jp.float32)
  r2 = params.k2 * r_follow
  reward, weight = combine(r1, r2, params, episode)

  terms = dict(
    v_x=v_x,
    f_vx=fv,
    r1=r1,
    r_follow=r_follow,
    r2=r2,
    g=gate(r1, params.alpha),
    r2_weight=weight,
    chi3=chi3,
    chi4=chi4,
    chi5=chi5,
    reward=reward,
  )
  terms.update({f'delta{k + 1}': d for k, d in enumerate(deltas)})
  n = r1.shape[0]
  terms = {
    k: jp.where(state.finite, jp.broadcast_to(jp.asarray(x, jp.float32), (n,)), jp.nan) for k, x in terms.items()
  }
  terms['valid'] = jp.broadcast_to(state.finite, (n,))
  return state, terms['reward'], terms


class Reward(NamedTuple):
  """``init(robots, reference, params) -> RewardState``,
  ``step(state, info, params, episode) -> (state, reward (N,), terms {name: (N,)})``."""

  init: Callable
  step: Callable


def ch7_reward(config: RewardConfig = RewardConfig()) -> Reward:
  """The Ch7 reward with the static ``config`` bound; see :func:`step`."""
  return Reward(init, lambda state, info, params, episode: _step(state, info, params, episode, config))


def step(
  state: RewardState, info: StepInfo, params: RewardParams, episode: ArrayLike
) -> Tuple[RewardState, jax.Array, Dict[str, jax.Array]]:
  """One control step of the Ch7 reward (default :class:`RewardConfig`).

  Args:
    state: from :func:`init` or the previous step.
    info: this step's StepInfo (N robots).
    params: :class:`RewardParams` (the setting is in its ``use_*`` flags).
    episode: () int, 0-based training episode (may be traced).
  Returns:
    ``(state, reward (N,), terms)``; terms (all (N,)): ``v_x`` (m/step), ``f_vx``,
    ``delta1``-``delta5``, ``chi3``-``chi5``, ``r1``, ``r_follow``, ``r2``, ``g`` (g(r1)),
    ``r2_weight`` (what r2 is multiplied by in this setting and episode), ``reward``,
    ``valid`` (bool).
  """
  return _step(state, info, params, episode, RewardConfig())


def rollout(
  reward: Reward, infos: StepInfo, reference: StepInfo, params: RewardParams, episode: ArrayLike
) -> Dict[str, jax.Array]:
  """Runs ``reward`` over a stacked trajectory (StepInfo leaves with a leading T axis) with
  ``lax.scan``; returns per-step terms, each (T, N).  Pure: vmap over scenes or params."""
  state = reward.init(infos.pos.shape[1], reference, params)

  def body(st, info):
    st, _, terms = reward.step(st, info, params, episode)
    return st, terms

  _, terms = jax.lax.scan(body, state, infos)
  return terms
