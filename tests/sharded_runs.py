"""Run by tests/conftest.py (fixture ``sharded``, for tests/test_sharding.py) in a fresh
process with 4 host devices (XLA_FLAGS=--xla_force_host_platform_device_count=4 must be set
before JAX starts): an evolution and a PPO run, unsharded and sharded, with the same keys;
prints JSON."""
import json
import os
import sys

import jax
import numpy as np

if os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') != '1':  # as tests/conftest.py
  jax.config.update('jax_disable_most_optimizations', True)


def evolution(devices):
  from mjxswarm.evo import evolve
  from mjxswarm.evo import configs
  from mjxswarm.experiments import ch4
  config = configs.apply_overrides(ch4.ch4_exp0('0-C'), [
      'trials=2', 'population=8', 'parents=2', 'generations=2', 'steps=4', 'chunk=2',
      f'devices={devices}'])
  result = evolve.evolve(config, None, progress=False)
  m = result.metrics[0]
  return dict(best=np.asarray(m['strategy']['best']).tolist(),
              x=np.asarray(m['terms']['x_final']['mean']).tolist(),
              theta=float(np.asarray(jax.tree.leaves(result.states[0])[0], np.float64).sum()))


def ppo_run(devices):
  from mjxswarm.sim import arenas, scene
  from mjxswarm.rl import ppo, swarm_env, train
  # the flat field compiles faster than the corridor; the sharding does not depend on it
  flat = scene.SceneConfig(arena=arenas.Flat(), robots=2, placement=swarm_env.ch7_scene(2).placement)
  task = swarm_env.SwarmTask(scene=flat, episode_steps=6, setting='D')
  cfg = ppo.PPOConfig(horizon=4, actors=4, total_steps=32, epochs=1, minibatch_size=8,
                      auto_reset=False, devices=devices)
  config = train.TrainConfig(name='tiny', task=task, ppo=cfg, seeds=2, chunk=2, seed=1)
  state, m = train.train(config, None, progress=False)
  return dict(policy_loss=np.asarray(m['policy_loss']).tolist(), reward=np.asarray(m['reward']).tolist(),
              r1=np.asarray(m['info']['r1']).tolist(),
              net=float(sum(np.asarray(x, np.float64).sum() for x in jax.tree.leaves(state.net))))


def main():
  print(f'devices {len(jax.devices())}', file=sys.stderr)
  out = dict(evolve=dict(one=evolution(1), four=evolution(4)), ppo=dict(one=ppo_run(1), four=ppo_run(4)))
  print(json.dumps(out))


if __name__ == '__main__':
  main()
