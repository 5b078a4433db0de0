"""mjxswarm: controllers for swarms of six-legged robots, evolved and trained on MuJoCo MJX.

Public API (imported lazily, so ``import mjxswarm`` is cheap and has no side effects)::

    from mjxswarm import SceneConfig, build_scene, Env, PhysicsConfig
    from mjxswarm.sim import arenas
    scene = build_scene(SceneConfig(arena=arenas.Step(), robots=10))
    env = Env(scene, PhysicsConfig(batch=320))
    state = jax.vmap(env.reset)(jax.random.split(jax.random.key(0), 320))
    state = jax.vmap(env.step)(state, actions)          # actions: (320, 10, 14)
    sense = Sensors(scene, SensorConfig('ch4'))
    obs, readings = jax.vmap(sense.observe)(state)      # obs: (320, 10, 56)

    # a run's best genomes on 100 fresh placements under three step heights
    config = Recipe.load('runs/exp1').config()
    table = reevaluate(config, labels, genomes, conditions(['scene.arena.height=0.36,0.45,0.54']))
"""

import importlib

__version__ = '0.1.0'

_EXPORTS = {
  'RobotConfig': 'mjxswarm.sim.robot',
  'robot_spec': 'mjxswarm.sim.robot',
  'SceneConfig': 'mjxswarm.sim.scene',
  'Placement': 'mjxswarm.sim.scene',
  'ContactBudget': 'mjxswarm.sim.scene',
  'Scene': 'mjxswarm.sim.scene',
  'IndexTable': 'mjxswarm.sim.scene',
  'build_scene': 'mjxswarm.sim.scene',
  'Env': 'mjxswarm.sim.physics',
  'EnvState': 'mjxswarm.sim.physics',
  'PhysicsConfig': 'mjxswarm.sim.physics',
  'ok': 'mjxswarm.sim.physics',
  'Sensors': 'mjxswarm.sim.sensors',
  'SensorConfig': 'mjxswarm.sim.sensors',
  'SensorMask': 'mjxswarm.sim.masks',
  'CameraConfig': 'mjxswarm.sim.sensors',
  'IRConfig': 'mjxswarm.sim.sensors',
  'ablation': 'mjxswarm.sim.masks',
  'make_controller': 'mjxswarm.evo.controllers',
  'make_es': 'mjxswarm.evo.strategies',
  'make_ga': 'mjxswarm.evo.strategies',
  'EvolveConfig': 'mjxswarm.evo.configs',
  'Stage': 'mjxswarm.evo.configs',
  'make_stage': 'mjxswarm.evo.program',
  'Evolver': 'mjxswarm.evo.evolve',
  'evolve': 'mjxswarm.evo.evolve',
  'PPOConfig': 'mjxswarm.rl.ppo',
  'make_train': 'mjxswarm.rl.ppo',
  'SwarmEnv': 'mjxswarm.rl.swarm_env',
  'SwarmTask': 'mjxswarm.rl.swarm_env',
  'TrainConfig': 'mjxswarm.rl.train',
  'reevaluate': 'mjxswarm.analysis.evaluate',
  'Reevaluator': 'mjxswarm.analysis.evaluate',
  'conditions': 'mjxswarm.analysis.evaluate',
  'record_video': 'mjxswarm.analysis.video',
  'Recipe': 'mjxswarm.experiments.recipes',
}
_SUBPACKAGES = ('sim', 'measures', 'evo', 'rl', 'analysis', 'experiments')
"""The layers, bottom up: ``sim`` <- ``measures`` <- ``evo``, ``rl`` (neither imports the
other) <- ``analysis`` <- ``experiments`` <- ``cli``; ``config``, ``runio``, ``sharding`` and
``benchmarks`` are utilities any layer may use (tests/test_layers.py holds the package to it)."""

__all__ = sorted(_EXPORTS) + list(_SUBPACKAGES)


def __getattr__(name):
  if name in _EXPORTS:
    return getattr(importlib.import_module(_EXPORTS[name]), name)
  if name in _SUBPACKAGES:
    return importlib.import_module(f'mjxswarm.{name}')
  raise AttributeError(f'module mjxswarm has no attribute {name!r}')
