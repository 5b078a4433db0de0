"""Bad values are refused before anything compiles, naming the field: strategy numbers that
would run to NaN or pin σ, NaN fitness constants, a NaN time limit, arena sizes MuJoCo would
choke on, seeds JAX would fold together, a batch that cannot fit the device's memory and
more devices than there are; and the GA is selectable from the command line."""
import contextlib
import dataclasses
import io
import re
import time

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm import cli
from mjxswarm.evo import configs, controllers, fitness, program, strategies
from mjxswarm.experiments import presets
from mjxswarm.rl import ppo, rewards
from mjxswarm.sim import arenas, physics, robot, scene, sensors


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


# ----------------------------------------------------------------------------- construction
@pytest.mark.parametrize('make, needle', [
    (lambda: arenas.Flat(size=float('nan')), r'Flat\.size=nan'),
    (lambda: arenas.Flat(size=-1.0), r'Flat\.size=-1\.0'),
    (lambda: arenas.Corridor(width=-1.0), r'Corridor\.width=-1\.0'),
    (lambda: arenas.Corridor(width=0.0), r'Corridor\.width=0\.0'),
    (lambda: arenas.Corridor(x_end=float('inf')), r'Corridor\.x_end=inf'),
    (lambda: arenas.Step(height=float('inf')), r'Step\.height=inf'),
    (lambda: arenas.Step(replace_back=-100.0), r'Step\.replace_back=-100\.0'),
    (lambda: arenas.Step(face_angle=float('nan')), r'Step\.face_angle=nan'),
    (lambda: arenas.Terrain(block=float('nan')), r'Terrain\.block=nan'),
    (lambda: arenas.Terrain(region=(-10.0, float('nan'), -10.0, 10.0)), r'Terrain\.region'),
    (lambda: arenas.Terrain(block=0.01, samples_per_block=8), r'MAX_TERRAIN_SAMPLES'),
    (lambda: arenas.TargetArena(side=float('nan')), r'TargetArena\.side=nan'),
    (lambda: arenas.TargetArena(targets=5.0), r'TargetArena\.targets=5\.0'),
    (lambda: arenas.Box(center=(0.0, 0.0, 0.1), half=(0.1, 0.0, 0.1)), r'Box\.half'),
    (lambda: arenas.Flat(size=1e6), r'Flat\.size=1000000\.0.*<= 10000'),
    (lambda: robot.RobotConfig(servo_kp=float('inf')), r'RobotConfig\.servo_kp=inf'),
    (lambda: physics.PhysicsConfig(substeps=True), r'PhysicsConfig\.substeps=True'),
    (lambda: physics.PhysicsConfig(replace_past_step='yes'), r'PhysicsConfig\.replace_past_step'),
    (lambda: scene.SceneConfig(robots=10**6), r'SceneConfig\.robots=1000000'),
    (lambda: scene.ContactBudget(contacts=True), r'ContactBudget\.contacts=True'),
    (lambda: sensors.IRConfig(bottom_at=0.1), r'IRConfig\.bottom_at=0\.1'),
    (lambda: strategies.ESParams(sigma_init=0.3), r'ESParams\.sigma_init=0\.3; must lie in \[sigma_min, sigma_max\]'),
    (lambda: strategies.ESParams(sigma_min=0.01), r'ESParams\.sigma_init=0\.005'),
    (lambda: fitness.Ch4Params(k1=float('inf')), r'Ch4Params\.k1=inf'),
    (lambda: fitness.DeltaParams(beta=1.5), r'DeltaParams\.beta=1\.5; must be a whole number'),
    (lambda: rewards.RewardParams(v_max=0.0), r'RewardParams\.v_max=0\.0'),
    (lambda: ppo.PPOParams(gamma=float('nan')), r'PPOParams\.gamma=nan'),
    (lambda: controllers.ElmanConfig(n_hidden=10**6), r'ElmanConfig\.n_hidden=1000000'),
])
def test_configs_refuse_bad_values_at_construction_naming_the_field(make, needle):
  with pytest.raises(ValueError, match=needle):
    make()


def test_bad_arena_values_from_the_command_line_name_the_field_not_mujoco():
  with pytest.raises(ValueError, match=r'Flat\.size=nan'):
    configs.apply_overrides(presets.preset('ch4-exp0'), ['scene.arena.size=nan'])
  with pytest.raises(ValueError, match=r'Corridor\.width=-1\.0'):
    configs.apply_overrides(presets.preset('ch4-exp1'), ['stage1.scene.arena.width=-1'])


def test_strategy_overrides_apply_together_so_their_order_does_not_matter():
  """σ_init 0.3 lies outside the default [σ_min, σ_max] = [0.0005, 0.15] until σ_max moves."""
  for items in (['es.sigma_init=0.3', 'es.sigma_max=1.0'], ['es.sigma_max=1.0', 'es.sigma_init=0.3']):
    p = configs.apply_overrides(presets.preset('ch4-exp0'), items).strategy_params
    assert (p.sigma_init, p.sigma_max) == (0.3, 1.0)
  with pytest.raises(ValueError, match=r'sigma_init=0\.3'):
    configs.apply_overrides(presets.preset('ch4-exp0'), ['es.sigma_init=0.3'])


@pytest.mark.parametrize('seed', [-1, 2**32, True])
def test_seeds_outside_32_bits_are_refused(seed):
  """Without x64, jax.random.key(2**32) is seed 0's key: two runs would silently share keys."""
  with pytest.raises(ValueError, match=r'EvolveConfig\.seed='):
    dataclasses.replace(presets.preset('ch4-exp0'), seed=seed)
  with pytest.raises(ValueError, match=r'TrainConfig\.seed='):
    dataclasses.replace(presets.preset('ch7-line'), seed=seed)


def test_params_checks_leave_jax_transforms_alone():
  """Params pytrees check their numbers at construction, and JAX rebuilds them with tracers
  inside jit/vmap/eval_shape: those must pass untouched; a numpy array is checked per value."""
  p = fitness.Ch4Params()
  stacked = jax.tree.map(lambda x: jp.stack([jp.asarray(x, jp.float32)] * 3), p)
  assert float(jax.jit(lambda q: q.k1 * 2)(p)) == pytest.approx(2 * p.k1, rel=1e-6)
  assert jax.vmap(lambda q: q.k1)(stacked).shape == (3,)
  assert jax.eval_shape(lambda q: q, p).k1.shape == ()
  with pytest.raises(ValueError, match=r'ESParams\.c: an element nan'):
    strategies.ESParams(c=np.array([0.5, np.nan]))


# ----------------------------------------------------------------------------- before compiling
class _Compiles:
  """Counts XLA backend compilations (jax.monitoring's compile-duration events)."""

  def __init__(self):
    self.n = 0
    jax.monitoring.register_event_duration_secs_listener(self._event)

  def _event(self, name, _secs, **_kw):
    if 'backend_compile' in name:
      self.n += 1


COMPILES = _Compiles()


def test_a_batch_that_cannot_fit_is_refused_in_well_under_a_second_without_compiling():
  config = configs.apply_overrides(presets.preset('ch4-exp0'), ['population=1000000000', 'trials=1'])
  before, t0 = COMPILES.n, time.perf_counter()
  with pytest.raises(ValueError) as e:
    program.make_stage(config, 0)
  assert time.perf_counter() - t0 < 1.0 and COMPILES.n == before
  msg = str(e.value)
  assert 'population 1000000000' in msg and '1000000000 scenes' in msg
  assert re.search(r'need about [\d.e+]+ GiB', msg) and re.search(r'has [\d.e+]+ GiB', msg)
  for knob in ('EvolveConfig.population', 'Stage.evaluations', 'EvolveConfig.trials', 'EvolveConfig.devices'):
    assert knob in msg


def test_the_memory_estimate_grows_with_the_batch_and_the_scene():
  """Bytes per scene come from mjx.Data's shapes (no allocation): ten robots in the corridor
  need more than one on the flat field, and the estimate is linear in the number of scenes."""
  one = scene.build_scene(scene.SceneConfig())
  ten = scene.build_scene(scene.SceneConfig(arena=arenas.Corridor(), robots=10))
  cfg = physics.PhysicsConfig()
  small, large = physics.scene_bytes(one, cfg), physics.scene_bytes(ten, cfg)
  assert 1_000 < small < large
  est = [physics.check_batch_memory(one, cfg, n, 'test', 'reduce n') for n in (10, 20)]
  assert est[1] == pytest.approx(2 * est[0], rel=1e-6)
  assert est[0] == pytest.approx(10 * small * physics.CARRY_FACTOR, rel=1e-6)
  have, _, _ = physics.device_memory()
  with pytest.raises(ValueError, match='reduce n'):
    physics.check_batch_memory(one, cfg, int(have // small) + 1, 'test', 'reduce n')


def test_more_devices_than_there_are_is_refused_first_naming_the_count():
  config = configs.apply_overrides(presets.preset('ch4-exp0'), ['devices=2', 'population=64', 'trials=1'])
  before, t0 = COMPILES.n, time.perf_counter()
  with pytest.raises(ValueError, match=rf'EvolveConfig\.devices=2 but JAX sees {len(jax.devices())} device'):
    program.make_stage(config, 0)
  assert time.perf_counter() - t0 < 1.0 and COMPILES.n == before


def test_a_huge_population_not_divisible_by_devices_is_refused_at_once():
  t0 = time.perf_counter()
  with pytest.raises(ValueError, match=r'population=1000000001 is not divisible by devices=3'):
    configs.apply_overrides(presets.preset('ch4-exp0'), ['population=1000000001', 'devices=3'])
  assert time.perf_counter() - t0 < 1.0
