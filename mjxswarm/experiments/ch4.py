"""Ch4: one robot learns to walk, then ten robots walk and form a line, by evolution of an
Elman network (§4.2-4.3, Table 4.1, Table B.1, Fig 4.4-4.9).

:func:`ch4_exp0` builds the ``ch4-exp0`` preset and :func:`ch4_exp1` the ``ch4-exp1`` preset:

* Exp-0 in Env-0: one robot on the flat field learns to walk along +x (settings 0-A, 0-B,
  0-C: fitness_1 = f1; f1 δ1 δ2; f1 δ1 δ2 · g).  A comma list (``0-A,0-B,0-C``) runs those
  settings as one program (``configs.settings_together``).
* Exp-1 in Env-1: ten robots in the corridor learn to walk and form a line (1-A: seeded with
  0-C's evolved population, i.e. the two stages 0-C -> 1-A; 1-B: the same from a fresh
  population, for 1100 generations, "to equalize the computational cost" with 1-A/1-C's 1000
  one-robot generations of 0-C, worth 100 of ten robots, before their 1000 (§4.3.2); 1-C:
  seeded, without fitness_2).  ``seeded=False`` (``--init-from``): the Exp-1 stage alone.

Values: Table 4.1 ((μ, λ) = (20, 64), σ0 = 0.005, σ ∈ [0.0005, 0.15], (c, c') = (0.5, 2.5),
G_max = 1000, ``strategies.es_params_ch4``), the Elman 56-64-14 controller (§4.2) and Table
B.1 (T = 5000, M = 1, the fitness constants, in ``mjxswarm.evo.fitness.ch4_params``).  Five
trials per setting (Fig 4.4).  Ours: in Env-0 the robot starts facing +x (the thesis: it "is
evolved to walk in a direction along the x-axis"); in Env-1 robots start in a grid at random
headings (Ch3/Ch4 Env-1).  Ch6 (``mjxswarm.experiments.ch6``) starts from ``ch4_exp1('1-A')``'s
stages.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

from mjxswarm.evo import configs, fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.sim import arenas, scene, sensors

EXP0_SETTINGS = ('0-A', '0-B', '0-C')
"""Settings of ch4-exp0 (§4.3.1)."""
EXP1_SETTINGS = ('1-A', '1-B', '1-C')
"""Settings of ch4-exp1 (§4.3.2)."""
GENERATIONS = 1000  # Table 4.1 G_max
GENERATIONS_1B = 1100  # §4.3.2: 1-B "is conducted until 1100 generation to equalize the computational cost"
STEPS = 5000  # Table B.1 T (166 s)
TRIALS = 5  # Ch4 Fig 4.4: five trials


def _stage(name: str, scene_config: scene.SceneConfig, setting: str) -> Stage:
  """A Ch4 stage: the Ch4 fitness of ``setting``, Table 4.1's G_max, Table B.1's T, M = 1."""
  return Stage(
    name=name,
    scene=scene_config,
    fitness='ch4',
    fitness_params=fitness.ch4_params(setting),
    generations=GENERATIONS,
    steps=STEPS,
    evaluations=1,
    sensors=sensors.SensorConfig('ch4'),
  )


def _exp0_stage(setting: str) -> Stage:
  placement = scene.Placement(layout='grid', heading=0.0, heading_spread=0.0, jitter=0.0)
  return _stage(f'exp0-{setting}', scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement), setting)


def _exp1_stage(setting: str) -> Stage:
  return _stage(f'exp1-{setting}', scene.SceneConfig(arena=arenas.Corridor(), robots=10), setting)


def _ch4(name: str, stages: Sequence[Stage]) -> EvolveConfig:
  return EvolveConfig(
    name=name,
    stages=tuple(stages),
    controller='elman',
    controller_kwargs=(('n_hidden', 64),),
    strategy='es',
    population=64,
    parents=20,
    strategy_params=strategies.es_params_ch4(),
    trials=TRIALS,
  )


def ch4_exp0(setting: str = '0-C') -> EvolveConfig:
  """Ch4 Exp-0 (one robot, flat field, K_2 = 0).  A comma list (``'0-A,0-B,0-C'``): those
  settings as one program (``configs.settings_together``: a paired sweep of ``use_deltas``
  and ``use_gate``), 5 trials each in the order listed."""
  if isinstance(setting, str) and ',' in setting:
    return configs.settings_together('ch4-exp0', setting, EXP0_SETTINGS, ch4_exp0, TRIALS)
  if setting not in EXP0_SETTINGS:
    raise ValueError(f'ch4-exp0 --setting={setting!r}; allowed: {list(EXP0_SETTINGS)}')
  return _ch4('ch4-exp0', [_exp0_stage(setting)])


def ch4_exp1(setting: str = '1-A', seeded: bool = True) -> EvolveConfig:
  """Ch4 Exp-1 (ten robots, corridor).  1-A and 1-C run 0-C first and continue from its
  population unless ``seeded=False`` (then the caller supplies the population, e.g.
  ``mjxswarm evolve ch4-exp1 --init-from RUN_DIR``); 1-B always starts fresh and runs 1100
  generations (§4.3.2)."""
  if setting not in EXP1_SETTINGS:
    raise ValueError(f'ch4-exp1 --setting={setting!r}; allowed: {list(EXP1_SETTINGS)}')
  stages = [_exp1_stage(setting)]
  if setting == '1-B':
    stages = [dataclasses.replace(stages[0], generations=GENERATIONS_1B)]
  elif seeded:
    stages.insert(0, _exp0_stage('0-C'))
  return _ch4('ch4-exp1', stages)
