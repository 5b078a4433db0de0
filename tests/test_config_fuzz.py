"""Config fuzz (hypothesis): every field of every public config dataclass of the sim, evo and
rl layers is replaced, one at a time on a valid instance (``dataclasses.replace``), by NaN,
±inf, a negative, zero, a huge number or a wrong type (text, a bool for a number, None, an
empty tuple, a tuple with one bad element).  Each draw is either refused with a ValueError
that names the class and the field, or accepted; an accepted scene-level config builds with
``build_scene`` (C MuJoCo, nothing compiled), an accepted physics config steps the C model,
an accepted sensor config builds its ``Sensors`` tables, an accepted controller config gives
a genome size, and no accepted config holds a NaN.  Wrong types are ValueErrors too, never
TypeError or AttributeError: the CLI turns a ValueError into one line and exit 2.

The class list is discovered from the modules; every dataclass there is either fuzzed or
named in ``NOT_CONFIGS`` with the reason, so a new config class cannot slip past."""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import pkgutil
import re

import mujoco
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from mjxswarm.evo import controllers, strategies
from mjxswarm.experiments import presets
from mjxswarm.sim import arenas, physics, scene, sensors

MODULES = ('mjxswarm.sim.arenas', 'mjxswarm.sim.scene', 'mjxswarm.sim.robot', 'mjxswarm.sim.physics',
           'mjxswarm.sim.sensors', 'mjxswarm.sim.masks', 'mjxswarm.evo.configs', 'mjxswarm.evo.strategies', 'mjxswarm.evo.fitness',
           'mjxswarm.evo.controllers', 'mjxswarm.rl.train', 'mjxswarm.rl.ppo', 'mjxswarm.rl.networks', 'mjxswarm.rl.rewards',
           'mjxswarm.rl.swarm_env', 'mjxswarm.measures.step_factors')

NOT_CONFIGS = {
  'IndexTable': 'ids resolved by build_scene, not user input',
  'Scene': 'the built scene',
  'EnvState': 'physics state',
  'Params': 'the runtime pytree of swept params; its parts are fuzzed as ESParams, Ch4Params...',
  'ESState': 'strategy state', 'GAState': 'strategy state',
  'GaitAcc': 'fitness accumulator', 'SwarmAcc': 'fitness accumulator', 'TargetAcc': 'fitness accumulator',
  'DistanceAcc': 'fitness accumulator', 'Ch6Acc': 'fitness accumulator', 'FactorAcc': 'factor accumulator',
  'ElmanCarry': 'controller carry', 'NoCarry': 'controller carry', 'SineCarry': 'controller carry',
  'CpgCarry': 'controller carry', 'SineGait': 'a genome decoded by sine_gait',
  'ElmanNet': 'flax module', 'MlpNet': 'flax module', 'Perceptron': 'flax module', 'ActorCritic': 'flax module',
  'ObsStats': 'PPO state', 'TrainState': 'PPO state', 'Transition': 'PPO rollout record',
  'RewardState': 'reward state', 'EpisodeStart': 'env state', 'SwarmState': 'env state',
}


def _discover():
  """Every dataclass defined in MODULES, a package's submodules included (a class its
  ``__init__`` does not re-export is still found)."""
  found = {}
  for name in MODULES:
    mods = [importlib.import_module(name)]
    if hasattr(mods[0], '__path__'):
      mods += [importlib.import_module(m.name) for m in pkgutil.walk_packages(mods[0].__path__, name + '.')]
    for cls_name, cls in (member for mod in mods for member in inspect.getmembers(mod, inspect.isclass)):
      if dataclasses.is_dataclass(cls) and (cls.__module__ == name or cls.__module__.startswith(name + '.')):
        found[cls_name] = cls
  return found


CLASSES = _discover()
CONFIGS = {n: c for n, c in CLASSES.items() if n not in NOT_CONFIGS}

_EVOLVE = presets.preset('ch4-exp0')
_TRAIN = presets.preset('ch7-line')
DEFAULTS = {  # classes with required fields: a valid instance to replace fields of
  'Box': lambda: arenas.Box(center=(2.0, 0.0, 0.1), half=(0.5, 0.5, 0.1)),
  'GAConfig': lambda: strategies.GAConfig(dim=8),
  'ESConfig': lambda: strategies.ESConfig(dim=8),
  'Stage': lambda: _EVOLVE.stages[0],
  'EvolveConfig': lambda: _EVOLVE,
  'TrainConfig': lambda: _TRAIN,
  'SwarmTask': lambda: _TRAIN.task,
}


def default(name):
  return DEFAULTS.get(name, CONFIGS[name])()


FIELDS = [(n, f.name) for n, c in CONFIGS.items() for f in dataclasses.fields(c) if f.init]

BAD = (math.nan, math.inf, -math.inf, -1, -1.0, 0, 0.0, 1e12, -1e12, 10**12, 1e300, 'x', '', True, False,
       None, ())
"""The values every field meets (as hypothesis examples), before random draws."""


def values(old):
  """Random draws for a field whose valid value is ``old``: scalars of every kind and, for a
  tuple, the tuple with one element replaced."""
  scalar = st.one_of(st.sampled_from(BAD), st.floats(), st.integers(-10**15, 10**15), st.text(max_size=3))
  if isinstance(old, tuple) and old and not dataclasses.is_dataclass(old[0]):
    swapped = st.tuples(st.integers(0, len(old) - 1), scalar).map(lambda iv: old[:iv[0]] + (iv[1],) + old[iv[0] + 1:])
    return st.one_of(scalar, swapped)
  return scalar


# ----------------------------------------------------------------------------- acceptance
_SCENE = scene.build_scene(scene.SceneConfig())


def _build(cfg: scene.SceneConfig):
  built = scene.build_scene(cfg)
  assert built.model.ngeom > 0


def _wrap_scene(name, cfg):
  """The SceneConfig an accepted scene-level config lives in (None: not scene-level)."""
  if isinstance(cfg, tuple(arenas.ARENAS.values())):
    return scene.SceneConfig(arena=cfg)
  return {
    'Terrain': lambda: scene.SceneConfig(arena=arenas.Rough(terrain=cfg)),
    'Box': lambda: scene.SceneConfig(arena=arenas.Flat(obstacles=(cfg,))),
    'Placement': lambda: scene.SceneConfig(robots=3, placement=cfg),
    'ContactBudget': lambda: scene.SceneConfig(budget=cfg),
    'RobotConfig': lambda: scene.SceneConfig(robot=cfg),
    'SceneConfig': lambda: cfg,
  }.get(name, lambda: None)()


BUILT_ROBOTS = 64
"""Accepted scenes up to this many robots are built; larger ones (a draw of 300 robots takes
10 s to compile as MJCF, and the time grows with the square of the count) are only
constructed: the model compiler's scaling is MuJoCo's, not a config check."""


def use(name, cfg):
  """What an accepted config must then do without error (beyond construction)."""
  try:
    wrapped = _wrap_scene(name, cfg)
  except ValueError:
    return  # a combination refused by the wrapping config (e.g. robots that cannot fit)
  if wrapped is not None and wrapped.robots <= BUILT_ROBOTS:
    _build(wrapped)
  elif name == 'PhysicsConfig':
    m = physics.with_options(_SCENE.model, cfg)
    d = mujoco.MjData(m)
    for _ in range(cfg.substeps if cfg.substeps < 10 else 10):
      mujoco.mj_step(m, d)
  elif name in ('CameraConfig', 'IRConfig', 'SensorMask', 'SensorConfig'):
    try:
      sc = cfg if name == 'SensorConfig' else sensors.SensorConfig(**{
          {'CameraConfig': 'camera', 'IRConfig': 'ir', 'SensorMask': 'mask'}[name]: cfg})
    except ValueError:
      return  # e.g. a camera whose size the layout does not take
    sensors.Sensors(_SCENE, sc)
  elif name in ('ElmanConfig', 'MlpConfig', 'CpgConfig', 'SineConfig'):
    assert controllers.make_controller(cfg).genome_size >= 1
  elif name in ('OscillatorConfig', 'BridgeConfig'):
    try:
      cpg = controllers.CpgConfig(**{name[:-6].lower(): cfg})
    except ValueError:
      return
    assert controllers.make_controller(cpg).genome_size >= 1
  elif name in ('ESConfig', 'GAConfig'):
    (strategies.make_es if name == 'ESConfig' else strategies.make_ga)(cfg)
  elif name in ('ESParams', 'GAParams'):
    strategies.check_params(cfg)
  elif name == 'PPOConfig':
    assert cfg.params is not None and cfg.updates >= 1


def nans(obj, path=''):
  """Dotted paths of the NaN numbers inside a config (dataclasses and tuples, recursively)."""
  if isinstance(obj, float):
    return [path] if math.isnan(obj) else []
  if isinstance(obj, tuple):
    return [p for i, v in enumerate(obj) for p in nans(v, f'{path}[{i}]')]
  if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
    return [p for f in dataclasses.fields(obj) for p in nans(getattr(obj, f.name), f'{path}.{f.name}')]
  return []


def check_field(name, field, value):
  base = default(name)
  try:
    cfg = dataclasses.replace(base, **{field: value})
  except ValueError as e:
    msg = str(e)
    assert name in msg and re.search(rf'\b{re.escape(field)}\b', msg), (
      f'{name}.{field}={value!r} refused without naming {name}.{field}: {msg}')
    return
  assert not nans(cfg), f'{name}.{field}={value!r} accepted with NaN at {nans(cfg)}'
  use(name, cfg)


def test_every_dataclass_is_fuzzed_or_excluded_with_a_reason():
  assert set(NOT_CONFIGS) <= set(CLASSES), sorted(set(NOT_CONFIGS) - set(CLASSES))
  assert len(CONFIGS) >= 40 and {'Step', 'Terrain', 'EvolveConfig', 'PPOConfig', 'RewardParams'} <= set(CONFIGS)
  for name in CONFIGS:
    assert dataclasses.replace(default(name)) == default(name)  # the defaults are valid


@pytest.mark.parametrize('name, field', FIELDS, ids=[f'{n}.{f}' for n, f in FIELDS])
def test_each_bad_value_is_refused_by_name_or_works(name, field):
  for value in BAD:
    check_field(name, field, value)


# derandomize: every run (CI included) draws the same values, so a pass is reproducible; to
# explore other draws, drop it locally (failures found that way become fixes and fixed cases)
@pytest.mark.parametrize('name, field', FIELDS, ids=[f'{n}.{f}' for n, f in FIELDS])
@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None, derandomize=True)
@given(data=st.data())
def test_random_values_are_refused_by_name_or_work(name, field, data):
  check_field(name, field, data.draw(values(getattr(default(name), field)), label=f'{name}.{field}'))


@pytest.mark.slow
@pytest.mark.parametrize('name, field', FIELDS, ids=[f'{n}.{f}' for n, f in FIELDS])
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None, derandomize=True)
@given(data=st.data())
def test_field_is_refused_by_name_or_works_many_draws(name, field, data):
  check_field(name, field, data.draw(values(getattr(default(name), field)), label=f'{name}.{field}'))
