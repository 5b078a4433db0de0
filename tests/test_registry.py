"""The registries a user extends without editing the package: fitnesses and experiments."""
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
