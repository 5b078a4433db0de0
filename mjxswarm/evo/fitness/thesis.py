"""The thesis's fitnesses: Ch3 Eq 3.2-3.5 (:func:`ch3_fitness`), Ch4 Eq 4.1-4.7
(:func:`ch4_fitness`) and Ch5 Eq 5.1-5.5 (:func:`ch5_fitness`), with their constants
(:class:`Ch3Params`, :class:`Ch4Params`, :class:`Ch5Params`; Tables 3.2, B.1) and the
per-chapter settings (:func:`ch3_params`, :func:`ch4_params`, :func:`ch5_params`)."""

from __future__ import annotations

from typing import Any, Optional, Tuple

import jax
import jax.numpy as jp
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import check_instance, check_leaf, check_leaves, check_vector
from mjxswarm.evo.fitness.core import Fitness, FitnessConfig, mark_invalid
from mjxswarm.evo.fitness.gait import (
  DeltaParams,
  GaitAcc,
  delta_terms,
  gait_init,
  gait_update,
  gate,
  robot_speed,
  walk_base,
)
from mjxswarm.measures.stepinfo import StepInfo, overturned, speed_trapezoid
from mjxswarm.sim.physics import CONTROL_DT


def _check_walk(owner: str, p: Any) -> None:
  """Eq 3.2 / 4.1's constants: 1 / (c1 + |x_t - x̃|^α) stays finite for c1 > 0, α >= 0."""
  check_leaf(owner, 'c1', p.c1, 0.0, low_open=True)
  check_leaves(owner, p, ('c2', 'alpha'), 0.0)
  check_leaf(owner, 'x_limit', p.x_limit, note=' (m)')
  check_vector(owner, 'x_target', p.x_target, 3, note=' (m)')
  check_instance(owner, 'delta', p.delta, DeltaParams)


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


def theoretical_x_max(params: Ch4Params, robots: int) -> jax.Array:
  """Largest f1 δ1 δ2 (ours; Eq 4.5 says only "theoretical maximum of x").

  Every robot at the clamp point nearest x_t (distance max(x_t,x - S, 0)), δ1 = K_δ1 and
  δ2 -> K_δ2 (its supremum).
  """
  d = jp.maximum(jp.asarray(params.x_target[0]) - params.x_limit, 0.0)
  f1 = jp.maximum(robots / (params.c1 + d**params.alpha) - params.c2, 0.0)
  return f1 * params.delta.k_forward * params.delta.k_legs


@struct.dataclass
class SwarmAcc:
  """Ch3 / Ch4 accumulator of one scene."""

  gait: GaitAcc
  follow: jax.Array  # (N,) int32 Σ_t f_2,t,i
  pos: jax.Array  # (N, 3) latest position
  climbs: jax.Array  # (N,) int32 latest cumulative climbs


def swarm_init(robots: int, reference: Optional[StepInfo] = None) -> SwarmAcc:
  """The Ch3 / Ch4 accumulator's empty state (``reference``: as :func:`gait_init`)."""
  return SwarmAcc(
    gait=gait_init(robots, reference),
    follow=jp.zeros(robots, jp.int32),
    pos=jp.zeros((robots, 3)),
    climbs=jp.zeros(robots, jp.int32),
  )


def swarm_update(acc: SwarmAcc, info: StepInfo, p: Any) -> SwarmAcc:
  """One control step: the δ sums, Eq 3.3 / 4.6's following count past ``p.follow_x``, the
  latest positions and climbs.  ``p``: any params with ``follow_x`` and ``delta``
  (:class:`Ch3Params`, :class:`Ch4Params`, Ch6's)."""
  follow = info.sees_led_front & (info.pos[:, 0] > p.follow_x)
  return acc.replace(
    gait=gait_update(acc.gait, info, p.delta),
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

  return Fitness(swarm_init, swarm_update, finalize)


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

  return Fitness(swarm_init, swarm_update, finalize)


@struct.dataclass
class TargetAcc:
  """Ch5 accumulator of one scene."""

  gait: GaitAcc
  entries: jax.Array  # (N,) int32 f_target,i(t), Eq 5.4
  area: jax.Array  # (N,) int32 target area at the previous step, -1 outside
  last: jax.Array  # (N,) int32 last target area visited, -1 none yet
  entered: jax.Array  # (N,) int32 bit k set once the robot has entered target area k from outside
  flipped: jax.Array  # (N,) bool the robot has been overturned at some step (stepinfo.overturned)
  on_back: jax.Array  # (N,) bool the robot is overturned at the latest step


def target_init(robots: int, reference: Optional[StepInfo] = None) -> TargetAcc:
  """The Ch5 accumulator's empty state; ``reference`` also says which area each robot starts in."""
  area = jp.full(robots, -1, jp.int32) if reference is None else jp.asarray(reference.target, jp.int32)
  zeros = jp.zeros(robots, jp.int32)
  no = jp.zeros(robots, bool)
  return TargetAcc(
    gait=gait_init(robots, reference), entries=zeros, area=area, last=area, entered=zeros, flipped=no, on_back=no
  )


def target_update(acc: TargetAcc, info: StepInfo, p: Ch5Params) -> TargetAcc:
  """One control step: the δ sums and the target-area entries of Eq 5.4."""
  target = jp.asarray(info.target, jp.int32)
  # Without a reference the first update only says where each robot starts.
  area = jp.where(acc.gait.started, acc.area, target)
  last = jp.where(acc.gait.started, acc.last, target)
  entered = (target >= 0) & (target != area)
  counted = entered & ((target != last) | (p.alternate <= 0.5))
  over = overturned(info.roll, info.pitch)
  return acc.replace(
    gait=gait_update(acc.gait, info, p.delta),
    entries=acc.entries + counted.astype(jp.int32),
    area=target,
    last=jp.where(entered, target, last),
    entered=acc.entered | jp.where(entered, jp.left_shift(1, jp.maximum(target, 0)), 0),
    flipped=acc.flipped | over,
    on_back=over,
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
  ``gate_open``, ``fitness_1``, ``fitness_2``, ``total``, ``valid``; and, to tell a path from
  scattered arrivals (not in F): ``robots_arrived``, the robots with at least one counted
  entry; ``robots_shuttled``, the robots that entered two different target areas from
  outside (one leg of a path at least); ``entries_max``, the most counted entries of one robot;
  and ``robots_flipped`` / ``robots_on_back``, the robots overturned (|roll| or |pitch| past
  90°, :func:`mjxswarm.measures.stepinfo.overturned`) at some step / at the last step, which
  can take no part in a path.
  """

  def finalize(acc: TargetAcc, p: Ch5Params) -> dict:
    terms = delta_terms(acc.gait, p.delta, config)
    v_bar = robot_speed(acc.gait, config).mean() * p.control_dt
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
      robots_arrived=(acc.entries > 0).sum().astype(jp.float32),
      robots_shuttled=(jax.lax.population_count(acc.entered) >= 2).sum().astype(jp.float32),
      entries_max=acc.entries.max().astype(jp.float32),
      robots_flipped=acc.flipped.sum().astype(jp.float32),
      robots_on_back=acc.on_back.sum().astype(jp.float32),
    )
    return mark_invalid(terms, acc.gait.finite)

  return Fitness(target_init, target_update, finalize)
