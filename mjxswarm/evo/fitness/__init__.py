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

Layout: :mod:`~mjxswarm.evo.fitness.core` (the protocol), :mod:`~mjxswarm.evo.fitness.gait`
(δ1-δ5 and the shared walk and gate terms), :mod:`~mjxswarm.evo.fitness.thesis` (Ch3-Ch5),
:mod:`~mjxswarm.evo.fitness.ch6` (Ch6),
:mod:`~mjxswarm.evo.fitness.distance` (the demo's), :mod:`~mjxswarm.evo.fitness.registry`
(names).  Every public name is importable from here.
"""

from mjxswarm.evo.fitness.ch6 import Ch6Acc, Ch6Params, ch6_fitness, ch6_params
from mjxswarm.evo.fitness.core import Fitness, FitnessConfig, accumulate, mark_invalid
from mjxswarm.evo.fitness.distance import DistanceAcc, DistanceParams, distance_fitness
from mjxswarm.evo.fitness.gait import (
  DeltaParams,
  GaitAcc,
  chi_reversal,
  delta_forward,
  delta_legs,
  delta_terms,
  gait_init,
  gait_update,
  gate,
  robot_cos,
  robot_speed,
  walk_base,
)
from mjxswarm.evo.fitness.registry import FITNESSES, PARAMS, register
from mjxswarm.evo.fitness.thesis import (
  CH3_ENVS,
  CH4_SETTINGS,
  CH5_STAGES,
  Ch3Params,
  Ch4Params,
  Ch5Params,
  SwarmAcc,
  TargetAcc,
  ch3_fitness,
  ch3_params,
  ch4_fitness,
  ch4_params,
  ch5_fitness,
  ch5_params,
  climbs_total,
  swarm_init,
  swarm_update,
  target_init,
  target_update,
  theoretical_x_max,
)

__all__ = [
  'Ch6Acc',
  'Ch6Params',
  'ch6_fitness',
  'ch6_params',
  'accumulate',
  'CH3_ENVS',
  'ch3_fitness',
  'ch3_params',
  'Ch3Params',
  'ch4_fitness',
  'ch4_params',
  'CH4_SETTINGS',
  'Ch4Params',
  'ch5_fitness',
  'ch5_params',
  'CH5_STAGES',
  'Ch5Params',
  'chi_reversal',
  'climbs_total',
  'delta_forward',
  'delta_legs',
  'delta_terms',
  'DeltaParams',
  'distance_fitness',
  'DistanceAcc',
  'DistanceParams',
  'Fitness',
  'FitnessConfig',
  'FITNESSES',
  'gait_init',
  'gait_update',
  'GaitAcc',
  'gate',
  'mark_invalid',
  'PARAMS',
  'register',
  'robot_cos',
  'robot_speed',
  'swarm_init',
  'swarm_update',
  'SwarmAcc',
  'target_init',
  'target_update',
  'TargetAcc',
  'theoretical_x_max',
  'walk_base',
]
