"""The registries a user extends without editing the package: fitnesses and experiments."""

import dataclasses

import numpy as np
import pytest

from mjxswarm.evo import fitness
from mjxswarm.experiments import presets


def test_fitness_register_refuses_taken_names_unless_replaced():
  a, b = (lambda config=fitness.FitnessConfig(): fitness.distance_fitness(config)), fitness.distance_fitness
  try:
    fitness.register('test-walk', a)
    fitness.register('test-walk', a)  # the same factory again: a no-op
    with pytest.raises(ValueError, match='replace=True'):
      fitness.register('test-walk', b)
    fitness.register('test-walk', b, replace=True)
    assert fitness.FITNESSES['test-walk'] is b
    with pytest.raises(ValueError, match='built-in'):
      fitness.register('ch4', b, replace=True)
  finally:
    fitness.FITNESSES.pop('test-walk', None)


def test_every_preset_builds_and_names_its_settings():
  for name, exp in presets.EXPERIMENTS.items():
    config = presets.preset(name)
    assert config.name == name and config.facts()['name'] == name
    if exp.settings:
      assert exp.default in exp.settings
      with pytest.raises(ValueError, match='allowed'):
        presets.preset(name, 'no-such-setting')
    else:
      with pytest.raises(ValueError, match='no settings'):
        presets.preset(name, 'x')
  with pytest.raises(ValueError, match="is for `mjxswarm evolve`"):
    presets.get('ch4-exp0', 'train')
  with pytest.raises(ValueError, match='arena name'):
    presets.register(presets.Experiment('flat', 'evolve', presets.demo))


def test_a_staged_preset_without_settings_drops_its_seeding_stages_when_unseeded():
  """``seeded=False`` reaches the factory of a staged preset that has no settings too."""
  from mjxswarm.experiments import presets as p

  def factory(seeded=True):
    return p.preset('ch4-exp1', '1-A', seeded=seeded)

  e = p.Experiment('staged-plain', 'evolve', factory, staged=True)
  assert len(e.make().stages) == 2 and len(e.make(seeded=False).stages) == 1


def test_exp0_settings_together_are_a_paired_sweep_of_what_tells_them_apart():
  """``ch4-exp0 --setting 0-A,0-B,0-C``: one program of 15 trials, trial t running setting
  t // 5 with exactly that setting's fitness params (Ch4 §4.3.1, Table B.1)."""
  from mjxswarm.evo import configs
  from mjxswarm.experiments import presets, recipes

  config = presets.preset('ch4-exp0', '0-A,0-B,0-C')
  assert config.trials == 15
  assert config.sweep == (('fitness.use_deltas:fitness.use_gate', ('0.0:0.0', '1.0:0.0', '1.0:1.0')),)
  for t in range(15):
    alone = presets.preset('ch4-exp0', ('0-A', '0-B', '0-C')[t // 5])
    assert configs.trial_config(config, t).stages[0].fitness_params == alone.stages[0].fitness_params
  gate = np.asarray(configs.trial_params(config).fitness[0].use_gate)
  np.testing.assert_array_equal(gate, [0] * 10 + [1] * 5)
  # --trials counts per setting, and a --sweep multiplies the settings' points
  made = recipes.Recipe('evolve', 'ch4-exp0', '0-B,0-C', trials=2, sweep=('es.sigma_init=0.005,0.02',)).config()
  assert made.trials == 8 and len(configs.sweep_points(made)) == 4
  assert configs.trial_config(made, 7).stages[0].fitness_params.use_gate == 1.0
  assert configs.trial_config(made, 7).strategy_params.sigma_init == 0.02


def test_a_paired_sweep_needs_one_part_per_key():
  """Refused when the config is made, naming the entry, before anything compiles."""
  from mjxswarm.experiments import presets

  base = presets.preset('ch4-exp0', '0-C')
  with pytest.raises(ValueError, match=r"2 keys paired, so each value needs 2 parts joined by ':'"):
    dataclasses.replace(base, trials=2, sweep=(('fitness.use_deltas:fitness.use_gate', ('1:1', '0')),))
  with pytest.raises(ValueError, match='key given twice'):
    dataclasses.replace(base, trials=2, sweep=(('fitness.k2:fitness.k2', ('0:0', '1:1')),))
  with pytest.raises(ValueError, match='comma list'):
    presets.preset('ch4-exp0', '0-A,1-A')
