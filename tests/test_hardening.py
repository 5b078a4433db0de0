"""Bad values are refused before anything compiles, naming the field: strategy numbers that
would run to NaN or pin σ, NaN fitness constants, a NaN time limit; and the GA is selectable
from the command line."""
import contextlib
import io

import pytest

from mjxswarm import cli
from mjxswarm.evo import configs, strategies
from mjxswarm.experiments import presets


@pytest.mark.parametrize('item, needle', [
    ('es.sigma_init=nan', 'sigma_init'),
    ('es.sigma_init=-0.1', 'sigma_init'),
    ('es.c=nan', "strategy_params.c="),
    ('es.sigma_min=1', 'sigma_min=1.0 > sigma_max'),
    ('es.sigma_init_spread=0.01', 'sigma_init_spread'),
    ('fitness.k2=nan', 'fitness_params.k2'),
    ('fitness.delta.c3=nan', 'fitness_params.delta.c3'),
])
def test_nonsense_values_are_refused_naming_the_field(item, needle):
  with pytest.raises(ValueError, match=needle.replace('.', r'\.').replace('>', '>')):
    configs.apply_overrides(presets.preset('ch4-exp0'), [item])


def test_strategy_ga_switches_to_the_ga_and_its_table_3_1_values():
  config = configs.apply_overrides(presets.preset('ch4-exp0'), ['ga.sigma=0.05', 'strategy=ga', 'elite=2'])
  assert config.strategy == 'ga' and isinstance(config.strategy_params, strategies.GAParams)
  assert config.strategy_params.sigma == 0.05 and config.elite == 2
  with pytest.raises(ValueError, match=r'strategy_params\.sigma=-1'):
    configs.apply_overrides(presets.preset('ch4-exp0'), ['strategy=ga', 'ga.sigma=-1'])
  with pytest.raises(ValueError, match=r"allowed: \['es', 'ga'\]"):
    configs.apply_overrides(presets.preset('ch4-exp0'), ['strategy=cma'])


@pytest.mark.parametrize('value', ['nan', '0', '-5', 'inf', 'soon'])
def test_max_minutes_must_be_a_finite_positive_number(value, tmp_path):
  err = io.StringIO()
  with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as e:
    cli.main(['evolve', 'ch4-exp0', '--max-minutes', value, '--out', str(tmp_path / 'x')])
  assert e.value.code == 2 and '--max-minutes' in err.getvalue()
  assert not (tmp_path / 'x').exists()


def test_sweep_values_are_checked_too():
  config = presets.preset('ch4-exp0')
  with pytest.raises(ValueError, match='sigma_init'):
    configs.EvolveConfig(**{**config.__dict__, 'trials': 2, 'sweep': (('es.sigma_init', ('nan', '0.01')),)})


@pytest.mark.parametrize('make, needle', [
    (lambda: __import__('mjxswarm.sim.scene', fromlist=['x']).Placement(columns=0), 'Placement.columns'),
    (lambda: __import__('mjxswarm.sim.scene', fromlist=['x']).Placement(heading=float('nan')), 'Placement.heading'),
    (lambda: __import__('mjxswarm.sim.scene', fromlist=['x']).Placement(spacing=float('nan')), 'Placement.spacing'),
    (lambda: __import__('mjxswarm.sim.sensors', fromlist=['x']).CameraConfig(range=float('inf')), 'CameraConfig.range'),
])
def test_scene_and_sensor_configs_refuse_non_finite_values(make, needle):
  with pytest.raises(ValueError, match=needle):
    make()


@pytest.mark.parametrize('item, needle', [
    ('population=abc', 'population=abc: expected an int'),
    ('robots=two', 'robots=two: expected an int'),
    ('es.sigma_max=high', 'sigma_max=high: expected a number'),
])
def test_unreadable_values_name_the_key(item, needle):
  with pytest.raises(ValueError, match=needle):
    configs.apply_overrides(presets.preset('ch4-exp0'), [item])


def test_unreadable_train_values_name_the_key():
  from mjxswarm.rl import train
  with pytest.raises(ValueError, match='episode_steps=abc: expected an int'):
    train.apply_overrides(presets.preset('ch7-line'), ['episode_steps=abc'])
