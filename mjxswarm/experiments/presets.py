"""Named thesis experiments as :class:`~mjxswarm.evo.evolve.EvolveConfig` factories.

``ch4-exp0`` — Ch4 Exp-0 in Env-0: one robot on the flat field learns to walk along +x
(settings 0-A, 0-B, 0-C: fitness_1 = f1; f1 δ1 δ2; f1 δ1 δ2 · g).  ``ch4-exp1`` — Ch4 Exp-1
in Env-1: ten robots in the corridor learn to walk and form a line (1-A: seeded with 0-C's
evolved population, i.e. the two stages 0-C -> 1-A; 1-B: the same from a fresh population;
1-C: seeded, without fitness_2).  Values: Table 4.1 ((μ, λ) = (20, 64), σ0 = 0.005,
σ ∈ [0.0005, 0.15], (c, c') = (0.5, 2.5), G_max = 1000) and Table B.1 (T = 5000, M = 1, the
fitness constants, in mjxswarm.evo.fitness.ch4_params).  Five trials per setting (Fig 4.4).

Ours: in Env-0 the robot starts facing +x (the thesis: it "is evolved to walk in a direction
along the x-axis"); in Env-1 robots start in a grid at random headings (Ch3/Ch4 Env-1).
"""
from __future__ import annotations

from typing import Callable, Dict

from mjxswarm.sim import arenas, scene, sensors
from mjxswarm.evo import fitness, strategies
from mjxswarm.evo.evolve import EvolveConfig, Stage

CH4_EXP0_SETTINGS = ('0-A', '0-B', '0-C')
CH4_EXP1_SETTINGS = ('1-A', '1-B', '1-C')
GENERATIONS = 1000   # Table 4.1 G_max
STEPS = 5000         # Table B.1 T (166 s)
TRIALS = 5           # Ch4 Fig 4.4: five trials


def _exp0_stage(setting: str) -> Stage:
  placement = scene.Placement(layout='grid', heading=0.0, heading_spread=0.0, jitter=0.0)
  return Stage(name=f'exp0-{setting}',
               scene=scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement),
               fitness='ch4', fitness_params=fitness.ch4_params(setting),
               generations=GENERATIONS, steps=STEPS, evaluations=1,
               sensors=sensors.SensorConfig('ch4'))


def _exp1_stage(setting: str) -> Stage:
  return Stage(name=f'exp1-{setting}',
               scene=scene.SceneConfig(arena=arenas.Corridor(), robots=10),
               fitness='ch4', fitness_params=fitness.ch4_params(setting),
               generations=GENERATIONS, steps=STEPS, evaluations=1,
               sensors=sensors.SensorConfig('ch4'))


def _ch4(name: str, stages) -> EvolveConfig:
  return EvolveConfig(name=name, stages=tuple(stages), controller='elman',
                      controller_kwargs=(('n_hidden', 64),), strategy='es', population=64,
                      parents=20, strategy_params=strategies.es_params_ch4(), trials=TRIALS)


def ch4_exp0(setting: str = '0-C') -> EvolveConfig:
  """Ch4 Exp-0 (one robot, flat field, K_2 = 0)."""
  if setting not in CH4_EXP0_SETTINGS:
    raise ValueError(f'ch4-exp0 --setting={setting!r}; allowed: {list(CH4_EXP0_SETTINGS)}')
  return _ch4('ch4-exp0', [_exp0_stage(setting)])


def ch4_exp1(setting: str = '1-A', seeded: bool = True) -> EvolveConfig:
  """Ch4 Exp-1 (ten robots, corridor).  1-A and 1-C run 0-C first and continue from its
  population unless ``seeded=False`` (then the caller supplies the population, e.g.
  ``mjxswarm evolve ch4-exp1 --init-from RUN_DIR``); 1-B always starts fresh."""
  if setting not in CH4_EXP1_SETTINGS:
    raise ValueError(f'ch4-exp1 --setting={setting!r}; allowed: {list(CH4_EXP1_SETTINGS)}')
  stages = [_exp1_stage(setting)]
  if setting != '1-B' and seeded:
    stages.insert(0, _exp0_stage('0-C'))
  return _ch4('ch4-exp1', stages)


PRESETS: Dict[str, Callable[..., EvolveConfig]] = {'ch4-exp0': ch4_exp0, 'ch4-exp1': ch4_exp1}
SETTINGS = {'ch4-exp0': CH4_EXP0_SETTINGS, 'ch4-exp1': CH4_EXP1_SETTINGS}


def preset(name: str, setting: str = None, seeded: bool = True) -> EvolveConfig:
  """The preset ``name`` (its default setting if ``setting`` is None).  ``seeded=False``:
  a staged preset (ch4-exp1 1-A/1-C) without its first stage, for a run that brings its
  own population (``--init-from``); single-stage presets are unaffected."""
  if name not in PRESETS:
    raise ValueError(f'preset={name!r}; allowed: {sorted(PRESETS)}')
  args = () if setting is None else (setting,)
  return ch4_exp1(*args, seeded=seeded) if name == 'ch4-exp1' else PRESETS[name](*args)
