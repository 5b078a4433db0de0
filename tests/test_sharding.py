"""Sharding the population axis: on 4 forced host devices a sharded evolution
and a sharded PPO run give the unsharded runs' results with the same keys (the runs are
tests/sharded_runs.py, started in the background by tests/conftest.py: fixture `sharded`);
bad device counts are refused before anything compiles."""
from __future__ import annotations

import numpy as np
import pytest

from mjxswarm.evo import configs, program
from mjxswarm.experiments import ch4
from mjxswarm import sharding


@pytest.mark.slow
def test_sharded_evolution_equals_unsharded(sharded):
  out = sharded['evolve']
  one, four = out['one'], out['four']
  np.testing.assert_allclose(four['best'], one['best'], rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(four['x'], one['x'], rtol=1e-5, atol=1e-6)
  assert four['theta'] == pytest.approx(one['theta'], rel=1e-6)
  assert np.ptp(np.asarray(one['x'])) > 0  # the individuals differ, so a mix-up would show


def test_population_not_divisible_by_devices_is_refused():
  with pytest.raises(ValueError, match=r'EvolveConfig.population=64 is not divisible by devices=3'):
    configs.apply_overrides(ch4.ch4_exp0('0-C'), ['devices=3'])
  with pytest.raises(ValueError, match='EvolveConfig.devices=0'):
    configs.apply_overrides(ch4.ch4_exp0('0-C'), ['devices=0'])


def test_more_devices_than_jax_sees_is_refused_before_compiling():
  config = configs.apply_overrides(ch4.ch4_exp0('0-C'), ['devices=64', 'population=64', 'parents=2'])
  with pytest.raises(ValueError, match=r'EvolveConfig.devices=64 but JAX sees 1 device'):
    program.make_stage(config, 0)
  assert sharding.mesh(1) is None


@pytest.mark.slow
def test_sharded_ppo_equals_unsharded(sharded):
  """The tiny swarm task (flat field), 4 actors over 4 devices (env steps, resets and restarts sharded;
  the policy update replicated) against 1 device: same losses, rewards and weights up to
  float reassociation."""
  out = sharded['ppo']
  one, four = out['one'], out['four']
  for k in ('policy_loss', 'reward', 'r1'):
    np.testing.assert_allclose(four[k], one[k], rtol=2e-3, atol=1e-8, err_msg=k)
  assert four['net'] == pytest.approx(one['net'], rel=1e-6)
  assert np.ptp(np.asarray(one['reward'])) > 0


def test_ppo_actors_not_divisible_by_devices_is_refused():
  from mjxswarm.rl import pendulum, ppo
  with pytest.raises(ValueError, match=r'PPOConfig.actors=16 is not divisible by devices=3'):
    ppo.PPOConfig(devices=3)
  with pytest.raises(ValueError, match=r'PPOConfig.devices=8 but JAX sees 1 device'):
    ppo.make_trainer(ppo.PPOConfig(actors=8, devices=8, total_steps=8 * 128), pendulum.Pendulum())


def test_vmap_product_is_the_nested_vmaps_in_row_major_order():
  """One flat vmap over a (2, 3, 4) grid gives what three nested vmaps give, index for index,
  with the replicated args passed through (what the evolve program rolls out per (trial,
  individual, evaluation))."""
  import jax
  import jax.numpy as jp

  a = jp.arange(2 * 3 * 5, dtype=jp.float32).reshape(2, 3, 5)
  f = lambda t, j, e, a, s: {'v': a[t, j] * (e + 1) + s, 'ijk': jp.stack([t, j, e])}
  nested = jax.vmap(lambda t: jax.vmap(lambda j: jax.vmap(lambda e: f(t, j, e, a, 0.5))(jp.arange(4)))(jp.arange(3)))(jp.arange(2))
  flat = jax.jit(lambda a: sharding.vmap_product(f, (2, 3, 4), (a, 0.5)))(a)
  assert flat['v'].shape == (2, 3, 4, 5)
  np.testing.assert_array_equal(flat['v'], nested['v'])
  np.testing.assert_array_equal(flat['ijk'][1, 2, 3], [1, 2, 3])
  np.testing.assert_array_equal(flat['ijk'], nested['ijk'])
