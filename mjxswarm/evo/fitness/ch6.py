"""The Ch6 step-climbing fitness (thesis Ch6 §6.1-6.2), registered as ``'ch6'``
(``Stage(fitness='ch6', fitness_params=ch6_params(arena))``).

§6.1: "the fitness function consists of three parts; fitness_1 for walking, fitness_2 for
following the other robots, and fitness_3 for climbing the step.  Fitness settings are
designed based on Chapter 3 and Chapter 4 ... (K_3 fitness_3 ≫ K_1 fitness_1, K_2
fitness_2)".  So, per evaluation::

    total = K_1 fitness_1 + K_2 fitness_2 + K_3 fitness_3

with fitness_1 and fitness_2 of Ch4 (Eq 4.1-4.6, the setting 1-A form f1 δ1 δ2 · g: App. A.1
gives δ1-δ5 for the fitness of "Chapter 4 to Chapter 6" and Table B.1's constants are
"shared in Chapter 5 and Chapter 6 except for K_1 and K_2") and fitness_3 of Ch3 (Eq 3.4,
robots past x_step, counted as :func:`mjxswarm.evo.fitness.ch3_fitness` counts them in the
re-placing step arena).  Ch3's own fitness_1 form (Eq 3.2, no gate) is the same kernel with
``use_gate=0``, ``delta.c3=0``, ``delta.beta=1`` and Table 3.2's c2 and S.

The measurement factors Σ, M_kp, M_pn2, M_pn3, M_to (Eq 6.1-6.5,
:mod:`mjxswarm.measures.step_factors`) are accumulated in the same scan and returned as
terms (``sigma_box``, ``m_kp``, ``m_pn2``, ``m_pn3``, ``m_to``) with weight 0: logged per
generation (Fig 6.7), columns of re-evaluation tables (Fig 6.8), never selected on.

Ours, where Ch6 is silent (:class:`Ch6Params`): the weights K_1, K_2, K_3, I, and the Σ box.
"""

from __future__ import annotations

from typing import Optional, Tuple

from flax import struct

from mjxswarm.config import check_instance, check_leaf, check_leaves, check_vector
from mjxswarm.evo.fitness.core import Fitness, FitnessConfig, mark_invalid
from mjxswarm.evo.fitness.gait import DeltaParams
from mjxswarm.evo.fitness.thesis import SwarmAcc, ch4_fitness, climbs_total
from mjxswarm.measures import step_factors
from mjxswarm.measures.step_factors import FactorAcc, FactorParams
from mjxswarm.measures.stepinfo import StepInfo
from mjxswarm.sim import arenas

K1 = 1.0
K2 = 1.25e-7
K3 = 10.0
FOLLOW_X = 12.5


@struct.dataclass
class Ch6Params:
  """Ch6 fitness constants: every field of :class:`~mjxswarm.evo.fitness.Ch4Params` under the
  same name (so one ``--set fitness.delta.…`` reaches the Ch4 seeding stages and this one),
  plus K_3, x_step and the factor thresholds.

  Attributes:
    c1, c2, alpha, x_limit (S), x_target (x_t), rho (ρ), x_max, use_deltas, use_gate, delta:
      Ch4 Eq 4.1-4.5 and Table B.1, Exp-1 (setting 1-A), shared by Ch6 (App. B.1).
    follow_x: I of Eq 4.6.  Ours: 12.5 m, Table 3.2's I for Ch3's step environment (the
      same step geometry here); Table B.1's 40 m lies past x_step, where robots are re-placed,
      so fitness_2 would be 0.
    k1, k2, k3: K_1, K_2, K_3 (Ch6 prints none; App. B.1: K_1 and K_2 differ from Table
      B.1).  Ours: (μ,λ) selection ranks, so only ratios matter.  K_2 / K_1 = 1.25e-7 is
      Table B.1's 4e-4 / 3190.7, so walking and following trade as in the 1-A population Ch6
      starts from; K_3 = 10 makes one climb worth more than 30 times the most that K_1
      fitness_1 + K_2 fitness_2 can give ten robots in T = 5000 steps (fitness_1 <= x_max ≈
      0.31, fitness_2 <= N_r T = 5e4): K_3 fitness_3 ≫ K_1 fitness_1, K_2 fitness_2.
    x_step: a robot past x (m) has climbed (Ch3 Table 3.2: 16.5; the arena's ``x_step``).
    factors: Eq 6.1-6.5 thresholds; :func:`ch6_params` puts the Σ box in front of the face.
      Params do not follow the scene: moving the face (``--set stage2.scene.arena.x_face=…``)
      needs ``fitness.factors.x_sigma`` and ``fitness.x_step`` of that stage set with it.
  """

  c1: float = 1.0
  c2: float = 0.01
  alpha: float = 0.5
  x_limit: float = 80.0
  x_target: Tuple[float, float, float] = (1000.0, 0.0, 0.0)
  follow_x: float = FOLLOW_X
  k1: float = K1
  k2: float = K2
  k3: float = K3
  rho: float = 0.6
  x_max: float = 0.0
  use_deltas: float = 1.0
  use_gate: float = 1.0
  x_step: float = 16.5
  delta: DeltaParams = DeltaParams()
  factors: FactorParams = FactorParams(x_sigma=step_factors.sigma_x(arenas.Step(face='acute')))

  def __post_init__(self):
    check_leaf('Ch6Params', 'c1', self.c1, 0.0, low_open=True)
    check_leaves('Ch6Params', self, ('c2', 'alpha'), 0.0)
    check_leaves('Ch6Params', self, ('x_limit', 'follow_x', 'x_step'), note=' (m)')
    check_vector('Ch6Params', 'x_target', self.x_target, 3, note=' (m)')
    check_leaf('Ch6Params', 'x_max', self.x_max)
    check_leaves('Ch6Params', self, ('k1', 'k2', 'k3'), note=' (a weight K_j; negative penalises the term)')
    check_leaves('Ch6Params', self, ('rho', 'use_deltas', 'use_gate'), 0.0, high=1.0)
    check_instance('Ch6Params', 'delta', self.delta, DeltaParams)
    check_instance('Ch6Params', 'factors', self.factors, FactorParams)


def ch6_params(arena: arenas.Step, depth: float = step_factors.SIGMA_DEPTH) -> Ch6Params:
  """:class:`Ch6Params` for ``arena``: its x_step, and the Σ box ``depth`` metres before its
  face (:func:`mjxswarm.measures.step_factors.sigma_x`)."""
  return Ch6Params(x_step=float(arena.x_step), factors=step_factors.factor_params(arena, depth))


@struct.dataclass
class Ch6Acc:
  """Ch6 accumulator of one scene: Ch4's walking/following sums and the factor sums."""

  swarm: SwarmAcc
  factors: FactorAcc


def ch6_fitness(config: FitnessConfig = FitnessConfig()) -> Fitness:
  """Ch6 §6.1 with :class:`Ch6Params`: Ch4's fitness_1, fitness_2 (as
  :func:`mjxswarm.evo.fitness.ch4_fitness`), fitness_3 = Σ_i (climbs_i + [x_i > x_step])
  (Eq 3.4 as :func:`mjxswarm.evo.fitness.ch3_fitness` counts it), total = K_1 fitness_1 +
  K_2 fitness_2 + K_3 fitness_3, and the factors of Eq 6.1-6.5.

  Terms: those of ``ch4_fitness`` (``f1``, ``delta1``-``delta5``, ``chi3``-``chi5``,
  ``x_max``, ``gate``, ``gate_open``, ``fitness_1``, ``fitness_2``), ``fitness_3``,
  ``total``, ``sigma_box``, ``m_kp``, ``m_pn2``, ``m_pn3``, ``m_to`` and ``valid`` (every term
  NaN for a non-finite scene).
  """
  ch4 = ch4_fitness(config)

  def init(robots: int, reference: Optional[StepInfo] = None) -> Ch6Acc:
    return Ch6Acc(swarm=ch4.init(robots, reference), factors=step_factors.init(robots))

  def update(acc: Ch6Acc, info: StepInfo, p: Ch6Params) -> Ch6Acc:
    return Ch6Acc(swarm=ch4.update(acc.swarm, info, p), factors=step_factors.update(acc.factors, info, p.factors))

  def finalize(acc: Ch6Acc, p: Ch6Params) -> dict:
    terms = ch4.finalize(acc.swarm, p)
    fit3 = climbs_total(acc.swarm, p.x_step)
    terms.update(fitness_3=fit3, total=terms['total'] + p.k3 * fit3, **step_factors.finalize(acc.factors))
    terms.pop('valid')
    return mark_invalid(terms, acc.swarm.gait.finite)

  return Fitness(init, update, finalize)
