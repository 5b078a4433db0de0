"""A re-evaluation of conditions that differ only in a controller switch (Ch3 settings A and C,
``--vary controller.use_bridge=true,false``) shares one compiled program, and each condition
still runs its own switch value."""

from __future__ import annotations

import dataclasses

import numpy as np

from mjxswarm.analysis import evaluate
from mjxswarm.evo import configs, controllers
from mjxswarm.experiments import presets

TINY = ['robots=2', 'steps=8', 'physics.impl=jax']


def _config():
  """Setting A at toy size, its bridge trigger firing always (the bottom IR's floor reading):
  with the bridge state robots stand still, without it they walk."""
  config = configs.apply_overrides(presets.preset('ch3-step', 'A', seeded=False), TINY)
  always = controllers.BridgeConfig(trigger_inputs=(controllers.ir_index('ir_bottom', 'other'),), threshold=0.0)
  kwargs = dict(config.controller_kwargs, bridge=always)
  return dataclasses.replace(config, controller_kwargs=tuple(kwargs.items()))


def test_conditions_that_differ_in_a_switch_each_run_their_own_value():
  config = _config()
  genome = np.random.default_rng(0).normal(0.0, 0.5, (1, config.make_controller().genome_size))
  on = evaluate.Condition('on', ('controller.use_bridge=true',))
  off = evaluate.Condition('off', ('controller.use_bridge=false',))
  ev = evaluate.Reevaluator(evaluations=2, seed=3)
  x_on = ev(config, ['g'], genome, on)['x_final']
  x_off = ev(config, ['g'], genome, off)['x_final']
  assert [t.compiled for t in ev.timings] == [True, False]  # one program for both
  alone = evaluate.Reevaluator(evaluations=2, seed=3)  # 'off' compiled on its own
  np.testing.assert_allclose(x_off, alone(config, ['g'], genome, off)['x_final'], rtol=0, atol=1e-6)
  assert not np.allclose(x_on, x_off)  # frozen against walking
