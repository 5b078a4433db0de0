"""The ``ch3-step`` preset (Ch3 §3.2.4 settings A-D) against Tables 3.1 and 3.2, the settings'
differences, and a tiny end-to-end run of setting C."""

import dataclasses
import contextlib
import io
import json
import math

import numpy as np
import pytest

from mjxswarm.evo import configs, evolve
from mjxswarm.experiments import ch3, presets
from mjxswarm.sim import arenas

SETTINGS = ('A', 'B', 'C', 'D')

# Table 3.1, "Settings of the genetic algorithm"
TABLE_3_1 = dict(
  generations=1000,  # total generations
  population=50,  # population size
  tournament=2,  # tournament size
  elite=1,  # elite size
  sigma=0.02,  # scaling parameter σ
)

# Table 3.2, "Parameter settings in Env-1 and Env-2": (Environment 1, Environment 2)
TABLE_3_2 = dict(
  steps=(1000, 800),  # timesteps per generation
  robots=(10, 10),  # N_r
  c1=(1.0, 1.0),  # c_1
  c2=(9.895e-2, 9.895e-2),  # c_2
  alpha=(0.5, 0.5),  # α
  x_limit=(45.0, 45.0),  # S
  follow_x=(20.0, 12.5),  # I
  x_step=(16.5, 16.5),  # x_step
  k1=(50.0, 50.0),  # K_1
  k2=(2.0e-3, 4.0e-4),  # K_2
  k3=(0.0, 3.0),  # K_3
  evaluations=(1, 3),  # M
)
TABLE_3_1_TRIALS = 5  # §3.2.4: five trials per setting
FITNESS_KEYS = ('c1', 'c2', 'alpha', 'x_limit', 'follow_x', 'x_step', 'k1', 'k2', 'k3')


def info_json(setting):
  """``mjxswarm info ch3-step --setting SETTING --json``, in this process."""
  from mjxswarm import cli

  out = io.StringIO()
  with contextlib.redirect_stdout(out):
    code = cli.main(['info', 'ch3-step', '--setting', setting, '--json'])
  assert code in (0, None)
  return json.loads(out.getvalue())


@pytest.fixture(scope='module')
def facts():
  return {s: presets.preset('ch3-step', s).facts() for s in SETTINGS}


def test_info_shows_table_3_1_and_table_3_2_for_setting_c():
  info = info_json('C')
  assert info['preset'] == 'ch3-step' and info['strategy'] == 'ga'
  assert info['population'] == TABLE_3_1['population']
  assert info['tournament'] == TABLE_3_1['tournament'] and info['elite'] == TABLE_3_1['elite']
  assert info['strategy_params']['sigma'] == pytest.approx(TABLE_3_1['sigma'])
  assert info['trials'] == 5  # §3.2.4: five trials per setting
  env1, env2 = info['stages']
  assert (env1['arena'], env2['arena']) == ('corridor', 'step')
  for k, stage in enumerate((env1, env2)):
    assert stage['generations'] == TABLE_3_1['generations']
    assert stage['steps'] == TABLE_3_2['steps'][k]
    assert stage['robots'] == TABLE_3_2['robots'][k]
    assert stage['evaluations'] == TABLE_3_2['evaluations'][k]
    assert stage['fitness'] == 'ch3' and stage['layout'] == 'ch3'
    for key in FITNESS_KEYS:
      assert stage['fitness_params'][key] == pytest.approx(TABLE_3_2[key][k]), (k, key)
  # the last stage's scene: the 0.36 m step (Fig 3.1), re-placement 5 m in front of it (§3.1.1)
  assert info['step_height'] == pytest.approx(0.36)
  assert info['x_step'] == pytest.approx(TABLE_3_2['x_step'][1])
  assert info['x_face'] - info['replace_x'] == pytest.approx(5.0)
  assert info['x_face'] < info['x_step']
  assert info['joint_range'] == 'narrow'  # Ch3 Fig 3.3
  assert info['carapace'] == pytest.approx(0.3)  # ours: the climbing carapace
  assert info['obs_size'] == 56 and info['controller'] == 'cpg'  # §3.2.1: 56 inputs, 14 outputs


def test_every_setting_keeps_the_tables(facts):
  for s, f in facts.items():
    assert f['population'] == TABLE_3_1['population'] and f['tournament'] == TABLE_3_1['tournament']
    assert f['elite'] == TABLE_3_1['elite'] and f['strategy_params']['sigma'] == pytest.approx(TABLE_3_1['sigma'])
    assert [st['generations'] for st in f['stages']] == [TABLE_3_1['generations']] * 2
    for k, stage in enumerate(f['stages']):
      assert stage['steps'] == TABLE_3_2['steps'][k] and stage['evaluations'] == TABLE_3_2['evaluations'][k]
      for key in FITNESS_KEYS:
        assert stage['fitness_params'][key] == pytest.approx(TABLE_3_2[key][k]), (s, k, key)


def test_settings_differ_as_section_3_2_4_says(facts):
  cfg = {s: f['controller_config'] for s, f in facts.items()}
  assert cfg['A']['use_oscillator'] and cfg['A']['use_bridge']  # A: all parts
  assert not cfg['B']['use_oscillator'] and cfg['B']['use_bridge']  # B: no oscillator
  assert cfg['C']['use_oscillator'] and not cfg['C']['use_bridge']  # C: walking state only
  assert cfg['D'] == cfg['A']  # D: setting A's controller ...
  robots = {s: [st['robots'] for st in f['stages']] for s, f in facts.items()}
  assert robots == {'A': [10, 10], 'B': [10, 10], 'C': [10, 10], 'D': [10, 1]}  # ... with one robot
  # every setting evolves the same perceptron genome, so populations move between settings
  assert len({f['genome_size'] for f in facts.values()}) == 1
  # D's one robot keeps the printed c2: its Eq 3.2 term (one robot at the step face,
  # x_t = (10⁴, 0, 0)) is below c2, so its fitness_1 is 0, as the tables make it
  assert facts['D']['stages'][1]['fitness_params']['c2'] == pytest.approx(TABLE_3_2['c2'][1])
  one = 1.0 / (1.0 + math.sqrt(10000.0 - 15.0))
  assert one < facts['D']['stages'][1]['fitness_params']['c2']


def test_a_c_d_start_env2_from_the_same_oscillator_env1_stage():
  configs_ = {s: presets.preset('ch3-step', s) for s in SETTINGS}
  env1 = {s: c.stages[0] for s, c in configs_.items()}
  # one Env-1 stage (scene, fitness, T, M) for the oscillator population; C's controller
  # lacks only the bridge state, which nothing in the genome encodes
  assert env1['A'] == env1['C'] == env1['D']
  assert env1['B'].name != env1['A'].name  # B's Env-1 is evolved without the oscillator
  for c in configs_.values():
    e1, e2 = c.stages
    assert isinstance(e1.scene.arena, arenas.Corridor) and not isinstance(e1.scene.arena, arenas.Step)
    assert isinstance(e2.scene.arena, arenas.Step)
    # §3.1.1: Env-2 headings have "a smaller variance compared with Env-1" (random there)
    assert e1.scene.placement.heading_spread == pytest.approx(math.pi)
    assert 0 < e2.scene.placement.heading_spread < e1.scene.placement.heading_spread
    assert e1.scene.robot == e2.scene.robot
  # without the seeding stage (a run started --init-from an Env-1 run): Env-2 alone
  unseeded = presets.preset('ch3-step', 'C', seeded=False)
  assert unseeded.stages == configs_['C'].stages[1:]
  with pytest.raises(ValueError, match="allowed: \\['A', 'B', 'C', 'D', 'env1-osc', 'env1-no-osc'\\]"):
    ch3.ch3_step('E')
  assert presets.get('ch3-step').default == 'C'


@pytest.mark.slow
def test_setting_c_runs_end_to_end_with_finite_fitness(tmp_path):
  """Both phases of setting C, tiny: the Env-2 stage continues Env-1's population (about
  60 s on a 2-core CPU, nearly all of it compiling the two stages' programs)."""
  config = configs.apply_overrides(
    presets.preset('ch3-step', 'C'),
    [
      'trials=1',
      'population=4',
      'robots=2',
      'steps=6',
      'generations=1',
      'evaluations=1',
      'chunk=1',
      'physics.impl=jax',
    ],
  )
  result = evolve.evolve(config, tmp_path, progress=False)
  assert len(result.metrics) == 2
  for m in result.metrics:
    best = np.asarray(m['strategy']['best'])
    assert best.shape == (1, 1) and np.isfinite(best).all()
  assert [int(x) for x in np.asarray(result.states[1].generation)] == [2]  # the count carries on
  assert (tmp_path / 'metrics.csv').exists()


def test_env1_settings_are_the_shared_env1_phase_alone():
  """§3.2.4: one Env-1 population with the oscillator seeds A, C and D (B has its own
  without it); ``env1-osc`` / ``env1-no-osc`` run that phase alone, and its genomes fit the
  Env-2 settings that continue it with ``--init-from``."""
  osc, no_osc = presets.preset('ch3-step', 'env1-osc'), presets.preset('ch3-step', 'env1-no-osc')
  assert len(osc.stages) == len(no_osc.stages) == 1
  for env1, users in ((osc, ('A', 'C', 'D')), (no_osc, ('B',))):
    for s in users:
      c = presets.preset('ch3-step', s)
      assert env1.stages[0] == c.stages[0]
      assert env1.make_controller().genome_size == c.make_controller().genome_size
      assert (env1.population, env1.strategy, env1.trials) == (c.population, c.strategy, c.trials)
  assert dict(osc.controller_kwargs)['use_oscillator'] and not dict(no_osc.controller_kwargs)['use_oscillator']
  assert info_json('env1-osc')['stages'][0]['steps'] == TABLE_3_2['steps'][0]


def test_env2_robots_start_within_reach_of_the_step():
  """Env-2 starts on the re-placement line (5 m before the face): at the Ch3 oscillator's full
  speed on this robot (about 0.5 m/s, docs/results/ch3.md) the farthest robot reaches the face
  in under half of T = 800 steps; Env-1 still starts at the corridor's start."""
  from mjxswarm.sim import physics, scene

  for setting in SETTINGS:
    config = presets.preset('ch3-step', setting)
    env1, env2 = config.stages
    arena = env2.scene.arena
    x = scene.start_slots(env2.scene)[:, 0]
    assert np.all(x < arena.x_face - 3.0), (setting, x)
    assert np.mean(x) == pytest.approx(arena.x_face - arena.replace_back, abs=0.5), setting
    farthest = arena.x_face - x.min() + env2.scene.placement.jitter
    assert farthest < 0.5 * (0.5 * env2.steps * physics.CONTROL_DT), (setting, farthest)
    assert np.all(np.abs(scene.start_slots(env1.scene)[:, 0]) < 2.0), setting


def test_full_oscillator_genome_drives_every_joint_at_full_amplitude(tmp_path):
  """scripts/ch3_full_oscillator.py: facing within ±π/4 of +x, every output is tanh(3 cos h) >=
  0.97, so the joints follow the oscillator; facing -x they run it backwards."""
  import importlib.util
  import pathlib

  import jax.numpy as jp

  from mjxswarm.evo.controllers import gaits
  from mjxswarm.sim import sensors

  path = pathlib.Path(__file__).resolve().parents[1] / 'scripts' / 'ch3_full_oscillator.py'
  spec = importlib.util.spec_from_file_location('ch3_full_oscillator', path)
  script = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(script)
  out = tmp_path / 'g.npy'
  script.main(['--out', str(out)])
  genome = np.load(out)
  config = presets.preset('ch3-step', 'C')
  controller = config.make_controller()
  assert genome.shape == (1, controller.genome_size)
  params = controller.unflatten(jp.asarray(genome[0]))
  cos_input = sensors.layout_slices('ch3')['compass'][0] + 1
  t = 20
  osc = np.asarray(gaits.oscillator(controller.config.oscillator, t))
  assert np.abs(osc).min() > 0.01  # every joint moving at this step
  for heading, low in ((0.0, 0.99), (math.pi / 4, 0.97), (math.pi, None)):
    obs = jp.zeros((1, controller.n_in)).at[0, cos_input].set(math.cos(heading))
    action, _ = controller.apply(params, controller.init_carry(1), obs, t)
    joints = np.asarray(action)[0, :12]
    np.testing.assert_allclose(joints, np.clip(np.tanh(3.0 * math.cos(heading)) * osc, -1, 1), atol=1e-5)
    if low is not None:  # facing forward: at least `low` of the oscillator, in its direction
      assert np.all(joints / osc >= low - 1e-6), (heading, joints / osc)
    else:  # facing backward: the oscillator reversed
      assert np.all(joints / osc < -0.9), joints / osc
  assert np.count_nonzero(genome) == 14


def test_settings_a_and_c_in_one_program_are_each_setting_run_alone(tmp_path):
  """``--setting A,C`` sweeps the controller's use_bridge switch: its trial 0 is setting A's
  trial 0 and its trial 1 setting C's trial 1, number for number.  The bridge trigger is set
  to fire always (the bottom IR's floor reading), so A's robots stand still and C's walk:
  the two halves of the program must differ, and each must match its setting."""
  from mjxswarm.evo import controllers

  bottom = controllers.ir_index('ir_bottom', 'other')
  always = controllers.BridgeConfig(trigger_inputs=(bottom,), threshold=0.0)
  tiny = ['trials=2', 'population=3', 'robots=2', 'steps=8', 'generations=1', 'chunk=1', 'physics.impl=jax']

  def run(setting, name):
    config = configs.apply_overrides(presets.preset('ch3-step', setting, seeded=False), tiny)
    kwargs = dict(config.controller_kwargs, bridge=always)
    config = dataclasses.replace(config, controller_kwargs=tuple(kwargs.items()))
    m = evolve.evolve(config, tmp_path / name, progress=False).metrics[0]
    return np.asarray(m['terms']['total']['mean'])[0], np.asarray(m['terms']['x_final']['max'])[0]

  both, a, c = run('A,C', 'ac'), run('A', 'a'), run('C', 'c')
  for i in range(2):
    np.testing.assert_array_equal(both[i][0], a[i][0])
    np.testing.assert_array_equal(both[i][1], c[i][1])
  assert not np.array_equal(a[1][1], c[1][1])  # trial 1: frozen (A) against walking (C)


def test_info_of_a_and_c_together_shows_the_sweep_and_each_settings_trials():
  info = info_json('A,C')
  assert info['trials'] == 2 * TABLE_3_1_TRIALS and info['sweep'] == {'controller.use_bridge': ['True', 'False']}
  config = presets.preset('ch3-step', 'A,C')
  for t, setting in ((0, 'A'), (4, 'A'), (5, 'C'), (9, 'C')):
    alone = presets.preset('ch3-step', setting)
    assert configs.trial_config(config, t).controller_kwargs == alone.controller_kwargs
    assert configs.trial_config(config, t).stages[1].fitness_params == alone.stages[1].fitness_params
  for bad in ('A,D', 'B,C', 'A,A', 'C,'):
    with pytest.raises(ValueError, match='comma list'):
      presets.preset('ch3-step', bad)
