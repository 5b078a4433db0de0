"""mjxswarm: controllers for swarms of six-legged robots, evolved and trained on MuJoCo MJX.

Public API (imported lazily, so ``import mjxswarm`` is cheap and has no side effects)::

    from mjxswarm import SceneConfig, build_scene, Env, PhysicsConfig, arenas
    scene = build_scene(SceneConfig(arena=arenas.Step(), robots=10))
    env = Env(scene, PhysicsConfig(batch=320))
    state = jax.vmap(env.reset)(jax.random.split(jax.random.key(0), 320))
    state = jax.vmap(env.step)(state, actions)          # actions: (320, 10, 14)
    sense = Sensors(scene, SensorConfig('ch4'))
    obs, readings = jax.vmap(sense.observe)(state)      # obs: (320, 10, 56)
"""
import importlib

__version__ = '0.1.0'

_EXPORTS = {
    'RobotConfig': 'mjxswarm.robot',
    'robot_spec': 'mjxswarm.robot',
    'SceneConfig': 'mjxswarm.scene',
    'Placement': 'mjxswarm.scene',
    'ContactBudget': 'mjxswarm.scene',
    'Scene': 'mjxswarm.scene',
    'IndexTable': 'mjxswarm.scene',
    'build_scene': 'mjxswarm.scene',
    'Env': 'mjxswarm.physics',
    'EnvState': 'mjxswarm.physics',
    'PhysicsConfig': 'mjxswarm.physics',
    'ok': 'mjxswarm.physics',
    'Sensors': 'mjxswarm.sensors',
    'SensorConfig': 'mjxswarm.sensors',
    'SensorMask': 'mjxswarm.sensors',
    'CameraConfig': 'mjxswarm.sensors',
    'IRConfig': 'mjxswarm.sensors',
    'ablation': 'mjxswarm.sensors',
    'make_controller': 'mjxswarm.controllers',
    'make_es': 'mjxswarm.strategies',
    'make_ga': 'mjxswarm.strategies',
    'EvolveConfig': 'mjxswarm.evolve',
    'Stage': 'mjxswarm.evolve',
    'make_stage': 'mjxswarm.evolve',
    'PPOConfig': 'mjxswarm.ppo',
    'make_train': 'mjxswarm.ppo',
    'SwarmEnv': 'mjxswarm.rl',
    'SwarmTask': 'mjxswarm.rl',
    'TrainConfig': 'mjxswarm.train',
}
_MODULES = ('arenas', 'robot', 'scene', 'physics', 'sensors', 'controllers', 'strategies',
            'fitness', 'evolve', 'presets', 'rewards', 'ppo', 'rl', 'train', 'swarm_metrics',
            'render', 'assets')

__all__ = sorted(_EXPORTS) + list(_MODULES)


def __getattr__(name):
  if name in _EXPORTS:
    return getattr(importlib.import_module(_EXPORTS[name]), name)
  if name in _MODULES:
    return importlib.import_module(f'mjxswarm.{name}')
  raise AttributeError(f'module mjxswarm has no attribute {name!r}')
