"""Ch3: collective step climbing with CPG controllers evolved by a GA (§3.1-3.2.4, Table 3.1,
Table 3.2, Fig 3.1-3.7).

:func:`ch3_step` builds the ``ch3-step`` preset: the CPG controller (``'cpg'``, a 56->14
perceptron times a tripod oscillator, inside the walking/bridge state machine) evolved by
the GA of Table 3.1 in two phases: Env-1 (the corridor, no step: walk along +x and form a
line), then Env-2 (the 0.36 m step, re-placement 5 m in front of the face after a climb,
smaller heading spread) from Env-1's final population, with Table 3.2's two columns
(``fitness.ch3_params``) and M = 1 / 3.  Settings A (all parts), B (no oscillator, in both
phases: its Env-1 population is evolved without it), C (walking state only), D (one robot in
Env-2); five trials.  ``env1-osc`` and ``env1-no-osc``: the Env-1 phase alone
(:data:`ENV1_SETTINGS`); ``seeded=False`` (``--init-from``): the Env-2 phase alone; a comma
list of :data:`COMBINABLE` (``A,C``) runs those settings as one program
(``configs.settings_together``).  :func:`ch3_step`'s docstring gives the values and what is
ours where Ch3 is silent.
"""

from __future__ import annotations

import dataclasses
import math

from mjxswarm.evo import configs, controllers, fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.sim import arenas, robot, scene, sensors

SETTINGS = ('A', 'B', 'C', 'D', 'env1-osc', 'env1-no-osc')
"""What ``mjxswarm evolve ch3-step --setting`` accepts."""
ENV1_SETTINGS = {'env1-osc': 'A', 'env1-no-osc': 'B'}
"""The Env-1 phase alone, with the oscillator (the population §3.2.4 gives A, C and D) or
without it (B's), each the controller of the setting it stands for."""
COMBINABLE = ('A', 'C')
"""The Ch3 settings that run side by side in one program (``--setting A,C``): the same scene,
the same Env-1 population, and controllers that differ only in a switch (``use_bridge``); B
has its own Env-1 population and controller, D one robot."""
GENERATIONS = 1000  # Table 3.1 total generations (each phase, ours: see ch3_step)
POPULATION = 50  # Table 3.1 population size
TOURNAMENT = 2  # Table 3.1 tournament size
ELITE = 1  # Table 3.1 elite size
SIGMA = 0.02  # Table 3.1 scaling parameter σ (Eq 3.1)
STEPS = {'env1': 1000, 'env2': 800}  # Table 3.2 timesteps per generation T
EVALUATIONS = {'env1': 1, 'env2': 3}  # Table 3.2 M
ROBOTS = 10  # Table 3.2 N_r
TRIALS = 5  # §3.2.4: "Five trials are performed for each setting"
HEADING_SPREAD = {'env1': math.pi, 'env2': math.pi / 4}
"""Start headings uniform in ± spread (rad).  Env-1: "a random direction" (§3.1.1); Env-2: "a
smaller variance compared with Env-1" with no number, π/4 is ours (the step arena's default)."""
ROBOT = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
"""Ch3's robot: the ``narrow`` joint ranges of Fig 3.3, with the carapace (ours) that makes two
robots side by side a floor a climber stands on (docs/climbing.md: on bare shells a climber
lies on its belly between the stones and never gets up the step)."""


def _ch3_stage(env: str, setting: str) -> Stage:
  """One phase of a Ch3 setting: ``env`` ``'env1'`` (corridor) or ``'env2'`` (step)."""
  robots = controllers.ch3_setting(setting).robots if env == 'env2' else ROBOTS
  arena = arenas.Corridor() if env == 'env1' else arenas.Step()
  placement = dataclasses.replace(scene.default_placement(arena, robots), heading_spread=HEADING_SPREAD[env])
  if env == 'env2':  # start on the re-placement line, 5 m before the face (ch3_step's docstring)
    placement = dataclasses.replace(placement, origin=(arena.x_face - arena.replace_back, placement.origin[1]))
  params = fitness.ch3_params(env)  # Table 3.2 as printed, for D's one robot too (docstring)
  return Stage(
    name=f'{env}-{"no-osc" if setting == "B" else "osc"}' if env == 'env1' else f'env2-{setting}',
    scene=scene.SceneConfig(arena=arena, robots=robots, robot=ROBOT, placement=placement),
    fitness='ch3',
    fitness_params=params,
    generations=GENERATIONS,
    steps=STEPS[env],
    evaluations=EVALUATIONS[env],
    sensors=sensors.SensorConfig('ch3'),
  )


def ch3_step(setting: str = 'C', seeded: bool = True) -> EvolveConfig:
  """Ch3 §3.2.4 setting A/B/C/D: Env-1, then Env-2 from Env-1's final population.

  ``seeded=False`` drops the Env-1 stage, for a run that brings its own population
  (``mjxswarm evolve ch3-step --setting C --init-from RUN_DIR``): A, C and D then share
  one Env-1 run, as §3.2.4 has them ("Controllers with the oscillator evolved in Env-1 are
  used as the initial population at setting A, C, and D").  Settings ``env1-osc`` and
  ``env1-no-osc`` are that Env-1 phase alone (with A's and B's controller), so that::

      mjxswarm evolve ch3-step --setting env1-osc --out runs/ch3-env1
      mjxswarm evolve ch3-step --setting C --init-from runs/ch3-env1 --out runs/ch3-C

  Values: Table 3.1 (G 1000, population 50, tournament 2, elite 1, σ 0.02) and Table 3.2
  (Env-1 / Env-2: T 1000 / 800, N_r 10, c1 1, c2 9.895e-2, α 0.5, S 45, I 20 / 12.5,
  x_step 16.5, K1 50, K2 2e-3 / 4e-4, K3 0 / 3, M 1 / 3).  Ours, where Ch3 is silent:

  * G = 1000 in each phase: Table 3.1's one "total generations" for a GA run in each
    environment (Figs 3.5 and 3.7 each plot one phase's best fitness).
  * Env-1 is the closed corridor (``arenas.Corridor``, x_end = 45 m = S), Env-2 the same
    corridor with the step (``arenas.Step``: face at 15 m, x_step 16.5, re-placement at
    10 m); Fig 3.1 shows both without sizes.
  * Env-2's start grid is centred on the re-placement line, ``x_face - replace_back`` = 10 m
    ("5 m in front of the step", §3.1.1), so its rows are 4-6 m from the face; Env-1's is at
    the corridor's start.  From there (15 m from the face) no robot could reach the face in
    T = 800 steps (26.7 s): the Ch3 oscillator at full amplitude (every perceptron output 1)
    walks about 0.5 m/s on this robot, at most 13 m in T (docs/results/ch3.md).
  * The controller is the setting's in both phases (``controllers.ch3_setting``): the
    genome is the perceptron alone, so B's Env-1 population is evolved without the
    oscillator and A, C, D's with it (§3.2.4); C's Env-1 phase also runs without the bridge
    state, which on the flat field only freezes a robot that another one stands on.
  * D: the Env-1 phase has Table 3.2's 10 robots (the population A and C start from),
    Env-2 one robot with Table 3.2's values as printed.  c2 cancels the start value of Eq
    3.2's sum over N_r = 10 robots; one robot's sum is a tenth of it, so with the printed c2
    D's fitness_1 stays 0 and only fitness_2 and fitness_3 drive it.  Scaling c2 by N_r / 10
    (``--set stage1.fitness.c2=9.895e-3``) is a labelled extra, not the thesis's setting.
  * Start headings :data:`HEADING_SPREAD`; the robot :data:`ROBOT`; x_t and the δ1,
    δ2 constants as ``fitness.Ch3Params`` documents.
  """
  if isinstance(setting, str) and ',' in setting:
    return configs.settings_together('ch3-step', setting, SETTINGS, lambda n: ch3_step(n, seeded), TRIALS)
  if setting not in SETTINGS:
    raise ValueError(f'ch3-step --setting={setting!r}; allowed: {list(SETTINGS)}')
  if setting in ENV1_SETTINGS:
    setting = ENV1_SETTINGS[setting]
    stages = [_ch3_stage('env1', setting)]
  else:
    stages = [_ch3_stage('env2', setting)]
    if seeded:
      stages.insert(0, _ch3_stage('env1', setting))
  cpg = controllers.ch3_setting(setting).controller
  return EvolveConfig(
    name='ch3-step',
    stages=tuple(stages),
    controller='cpg',
    controller_kwargs=(('use_oscillator', cpg.use_oscillator), ('use_bridge', cpg.use_bridge)),
    strategy='ga',
    population=POPULATION,
    tournament=TOURNAMENT,
    elite=ELITE,
    strategy_params=strategies.GAParams(sigma=SIGMA),
    trials=TRIALS,
  )
