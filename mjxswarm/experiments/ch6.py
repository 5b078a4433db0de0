"""Ch6 collective step climbing (thesis Ch6 §6.1-6.3): the ``ch6-step`` preset
(:func:`ch6_step`); the correlation table behind Fig 6.8 is ``mjxswarm analyze compare TABLE
--value fitness_3 --by controller --correlate FACTOR ...`` (``analysis.stats.correlations``).

    mjxswarm evolve ch6-step --out runs/ch6                        # 0-C, 1-A, then Ch6
    mjxswarm evolve ch6-step --init-from runs/exp1 --out runs/ch6  # from a 1-A run (λ = 192)

Values from the thesis: ten robots (Table B.1 N_r), the Elman 56-64-14 controller and the
(μ,λ)-ES of Ch4 (Table 4.1: σ0 0.005, σ ∈ [0.0005, 0.15], (c, c') = (0.5, 2.5)) with
(μ, λ) = (64, 192) "as in Chapter 5" (§6.1), a thicker shell (§6.1, Fig 6.2:
``RobotConfig.shell='thick'``), the acute step (§6.1: "the target step has an acute angle on
the surface"), re-placement 5 m in front of the step after a climb (§6.1), T = 5000 and M = 1
(Table B.1, "shared in ... Chapter 6"), ten evolutionary processes (§6.3), a start from a
population that walks and forms a line (§6.1: the Ch4 Exp-1 1-A line), and the fitness of
:mod:`mjxswarm.evo.fitness.ch6`.  Ours, where Ch6 is silent:

* G = 1000 generations per stage: Table 4.1's G_max ("the evolutionary algorithm setting
  [is] similar to Chapter 4"); Fig 6.7's turnovers fall "after around 500 generations".
* One population size for every stage (an EvolveConfig has one λ): the seeding stages 0-C
  and 1-A also run with (μ, λ) = (64, 192), not Table 4.1's (20, 64).  A run started with
  ``--init-from`` must have λ = 192 too (``ch4-exp1 --set population=192 --set
  parents=64``); a Table 4.1-sized 1-A run can seed each trial around its best genome
  instead (``--init-genome RUN/best_genomes.npy``).
* The step: ``arenas.Step`` with the thesis's 0.36 m height (Ch3), face at 15 m, x_step
  16.5 m (Table 3.2), the acute face at 60° (Fig 3.10 gives the variants no angle).
* The robot: Ch4's ``wide`` joints, the thick shell and the climbing carapace
  (``robot.CARAPACE_CLIMB``, as ch3-step: docs/climbing.md measures that without it no
  climber gets off bare-shell stones onto the step).  ``--set
  stage2.scene.robot.carapace=0`` gives the literal Ch4 robot with the thick shell.
* Start placement: the step arena's default grid, headings ± π/4 (Ch3 Env-2's "smaller
  variance"; Ch6 gives none).
* Settings ``'vertical'`` and ``'obtuse'`` (Ch3 Fig 3.10's other faces) are extras; only
  ``'acute'`` is Ch6's.

Fig 6.8 correlates each factor with the task's performance (fitness_3, the climbs) over the
100 re-evaluations of each of 100 controllers (the best 10 of each of the ten processes):
``analyze compare evaluation.csv --value fitness_3 --by controller --correlate m_kp ...`` writes
them stacked into ``fitness_3_correlations.csv`` (a row per controller and factor), whose ``r``
column ``mjxswarm analyze figures TABLE --value r --group x`` draws as Fig 6.8's box plots.
"""

from __future__ import annotations


from mjxswarm.evo import fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.experiments import ch4
from mjxswarm.sim import arenas, robot, scene, sensors

FACES = ('acute', 'vertical', 'obtuse')
"""Settings of ch6-step: the step face (Ch6: ``'acute'``; the others are extras)."""
GENERATIONS = 1000  # Table 4.1 G_max (ours for Ch6, module docstring)
STEPS = 5000  # Table B.1 T, shared by Ch6
EVALUATIONS = 1  # Table B.1 M
ROBOTS = 10  # Table B.1 N_r
PARENTS = 64  # §6.1: μ "as in Chapter 5"
POPULATION = 192  # §6.1: λ
TRIALS = 10  # §6.3: "a total of ten evolutionary processes"
REEVALUATIONS = 100  # §6.3: "100 controllers are tested for 100 trials"
BEST_PER_TRIAL = 10  # §6.3: "the best 10 fitnesses in each evolutionary process"
ROBOT = robot.RobotConfig(joint_range='wide', shell='thick', carapace=robot.CARAPACE_CLIMB)
"""Ch6's robot (§6.1, Fig 6.2): Ch4's joints, the thick shell, the climbing carapace (ours)."""


def ch6_stage(face: str = 'acute') -> Stage:
  """The Ch6 stage: ten robots, the 0.36 m step with ``face``, the Ch6 fitness."""
  if face not in FACES:
    raise ValueError(f'ch6-step --setting={face!r}; allowed: {list(FACES)}')
  arena = arenas.Step(face=face)
  return Stage(
    name=f'ch6-{face}',
    scene=scene.SceneConfig(arena=arena, robots=ROBOTS, robot=ROBOT),
    fitness='ch6',
    fitness_params=fitness.ch6_params(arena),
    generations=GENERATIONS,
    steps=STEPS,
    evaluations=EVALUATIONS,
    sensors=sensors.SensorConfig('ch6'),
  )


def ch6_step(setting: str = 'acute', seeded: bool = True) -> EvolveConfig:
  """Ch6 §6.1: Ch4 Exp-0 0-C and Exp-1 1-A (``ch4-exp1 1-A``'s stages), then the step, each
  stage from the previous one's final population; ``seeded=False`` keeps only the step stage,
  for a run that brings its population (``--init-from``, ``--init-genome``).  ``setting``:
  the step face (:data:`FACES`)."""
  stages = (ch6_stage(setting),)
  if seeded:
    stages = ch4.ch4_exp1('1-A', seeded=True).stages + stages
  return EvolveConfig(
    name='ch6-step',
    stages=stages,
    controller='elman',
    controller_kwargs=(('n_hidden', 64),),
    strategy='es',
    population=POPULATION,
    parents=PARENTS,
    strategy_params=strategies.es_params_ch4(),
    trials=TRIALS,
  )
