"""Sharding the population axis (issue 6): on 4 forced host devices a sharded evolution
gives the unsharded run's results with the same keys; bad device counts are refused before
anything compiles."""
from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from mjxswarm import evolve, presets, sharding

HERE = pathlib.Path(__file__).parent


def _sharded(which: str) -> dict:
  env = dict(os.environ, XLA_FLAGS='--xla_force_host_platform_device_count=4', JAX_PLATFORMS='cpu')
  r = subprocess.run([sys.executable, str(HERE / 'sharded_runs.py'), which], env=env,
                     capture_output=True, text=True, timeout=1200)
  assert r.returncode == 0, r.stderr[-3000:]
  assert 'devices 4' in r.stderr
  return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope='module')
def sharded():
  """One 4-device process runs both comparisons (one interpreter start, one import)."""
  return _sharded('all')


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
    evolve.apply_overrides(presets.ch4_exp0('0-C'), ['devices=3'])
  with pytest.raises(ValueError, match='EvolveConfig.devices=0'):
    evolve.apply_overrides(presets.ch4_exp0('0-C'), ['devices=0'])


def test_more_devices_than_jax_sees_is_refused_before_compiling():
  config = evolve.apply_overrides(presets.ch4_exp0('0-C'), ['devices=64', 'population=64', 'parents=2'])
  with pytest.raises(ValueError, match=r'EvolveConfig.devices=64 but JAX sees 1 device'):
    evolve.make_stage(config, 0)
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
  from mjxswarm import ppo
  with pytest.raises(ValueError, match=r'PPOConfig.actors=16 is not divisible by devices=3'):
    ppo.PPOConfig(devices=3)
  with pytest.raises(ValueError, match=r'PPOConfig.devices=8 but JAX sees 1 device'):
    ppo.make_trainer(ppo.PPOConfig(actors=8, devices=8, total_steps=8 * 128), ppo.Pendulum())
