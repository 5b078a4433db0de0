"""The ``ch5-path`` preset (Ch5 settings 1-3) against Table 5.1 and §5.1-5.4; target-entry
counting, the ground sensor on the rough floor and the landmarks seen by the omnidirectional
camera; the contact budget of the 20-robot rough scene; the flexibility-test tables; tiny
end-to-end runs of every setting.

tests/test_fitness.py already checks Eq 5.1-5.5 against the printed formulas (f_v at five
speeds, alternating entries, the gate) and tests/test_sensors.py the camera against brute
force geometry and the ground sensor on the flat arena; these tests do not repeat them."""

import contextlib
import dataclasses
import io
import json
import math
import re

import jax
import jax.numpy as jp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from mjxswarm.analysis import table
from mjxswarm.evo import configs, fitness, seeding
from mjxswarm.experiments import ch5, presets
from mjxswarm.measures.stepinfo import StepInfo, speed_trapezoid
from mjxswarm.sim import arenas, physics, robot, scene, sensors

SETTINGS = ('1', '2', '3')

# Table 5.1, "Parameter settings of the (μ, λ)-ES", with μ and λ as §5.2.1 has them
TABLE_5_1 = dict(
  weights=4002,  # number of weights n
  parents=64,  # μ (printed 192: a (μ, λ)-ES needs μ < λ, and §5.2.1 says λ = 192)
  population=192,  # λ (printed 64)
  sigma_range=(0.0005, 0.15),  # mutation step size σ ∈ [0.0005, 0.15]
  sigma_init=(0.004, 0.006),  # initial mutation step size ~ U(0.004, 0.006)
  generations=1000,  # terminate generation G_max
  c=(0.5, 2.5),  # proportional constants (c, c')
)
TEXT = dict(robots=20, steps=5000, trials=5, k2=1.0, inputs=55, hidden=32, outputs=14)


def info_json(setting):
  """``mjxswarm info ch5-path --setting SETTING --json``, in this process."""
  from mjxswarm import cli

  out = io.StringIO()
  with contextlib.redirect_stdout(out):
    code = cli.main(['info', 'ch5-path', '--setting', setting, '--json'])
  assert code in (0, None)
  return json.loads(out.getvalue())


def terrain_of(stage):
  t = stage.scene.arena.terrain
  return None if t is None else (t.delta_h, t.omega)


# ----------------------------------------------------------------------------- presets
@pytest.mark.parametrize('setting', SETTINGS)
def test_info_shows_table_5_1_and_the_text(setting):
  info = info_json(setting)
  assert info['preset'] == 'ch5-path' and info['strategy'] == 'es'
  assert info['genome_size'] == TABLE_5_1['weights']
  assert (info['parents'], info['population']) == (TABLE_5_1['parents'], TABLE_5_1['population'])
  sp = info['strategy_params']
  assert (sp['sigma_min'], sp['sigma_max']) == pytest.approx(TABLE_5_1['sigma_range'])
  lo, hi = TABLE_5_1['sigma_init']
  assert sp['sigma_init'] - sp['sigma_init_spread'] == pytest.approx(lo)
  assert sp['sigma_init'] + sp['sigma_init_spread'] == pytest.approx(hi)
  assert (sp['c'], sp['c_prime']) == pytest.approx(TABLE_5_1['c'])
  n = TABLE_5_1['weights']
  assert info['tau'] == pytest.approx(0.5 / math.sqrt(2 * math.sqrt(n)))
  assert info['tau_prime'] == pytest.approx(2.5 / math.sqrt(2 * n))
  assert info['trials'] == TEXT['trials'] and info['robots'] == TEXT['robots']
  ctrl = info['controller_config']
  assert info['controller'] == 'elman' and info['obs_size'] == TEXT['inputs']
  assert (ctrl['n_in'], ctrl['n_hidden'], ctrl['n_out']) == (TEXT['inputs'], TEXT['hidden'], TEXT['outputs'])
  prelim, *path = info['stages']
  # §5.2.3: the preliminary evolution, one robot in Env-1 with fitness_1 only
  assert prelim['name'] == 'preliminary' and prelim['robots'] == 1 and prelim['arena'] == 'arena'
  assert prelim['fitness_params']['k2'] == 0.0
  for stage in info['stages']:
    assert stage['steps'] == TEXT['steps'] and stage['layout'] == 'ch5' and stage['fitness'] == 'ch5'
    assert stage['evaluations'] == 1
    assert stage['heading_spread'] == pytest.approx(math.pi)  # "random initial facing directions"
    cam = stage['sensors']['camera']  # §5.1.2: omnidirectional, six sections; the range is ours
    assert (cam['fov_deg'], cam['sectors'], cam['radial_bins'], cam['range']) == (360.0, 6, 1, 4.0)
  for stage in path:
    assert stage['robots'] == TEXT['robots'] and stage['fitness_params']['k2'] == TEXT['k2']
    assert stage['fitness_params']['alternate'] == 1.0  # "visit two target areas alternately"
  assert sum(s['generations'] for s in path) == TABLE_5_1['generations']
  assert len(info['targets']) == 2 and info['contact_budget']['contacts'] == 12 * 20 + 8


def test_the_layout_is_section_5_1_2s_sensors():
  stage = ch5.ch5_path('1').stages[-1]
  parts = sensors.layout_slices(stage.sensors.layout)
  assert list(parts) == ['camera', 'ir', 'ground', 'touch', 'joint_angle', 'joint_vel', 'roll_pitch']
  assert 'compass' not in parts  # "the electric compass is removed"
  cam = stage.sensors.camera
  assert cam.fov_deg == 360 and cam.sectors == 6 and cam.radial_bins == 1  # six sections, twelve signals
  assert parts['camera'][1] - parts['camera'][0] == 12


def test_k2_fitness_2_dominates_k1_fitness_1():
  """§5.2.3: K_2 fitness_2 ≫ K_1 fitness_1.  fitness_1 <= v_max K_δ1 K_δ2 (f_v's plateau,
  δ1, δ2 <= their K, g <= 1), while one arrival alone is worth K_2."""
  p = ch5.ch5_path('1').stages[-1].fitness_params
  most = p.k1 * p.v_max * p.delta.k_forward * p.delta.k_legs
  assert most < 0.1 * 100 * p.k2  # against the tens to hundreds of arrivals of §5.3


def test_stages_of_the_three_settings():
  want = {
    '1': [(None, 1000)],
    '2': [((0.2, 1.0), 1000)],
    '3': [(None, 250), ((0.1, 1.0), 250), ((0.2, 1.0), 500)],
  }
  made = {s: ch5.ch5_path(s) for s in SETTINGS}
  for s, config in made.items():
    prelim, *path = config.stages
    assert terrain_of(prelim) is None  # Env-1
    assert [(terrain_of(st), st.generations) for st in path] == want[s]
    assert all(isinstance(st.scene.arena, arenas.TargetArena) for st in config.stages)
    for st in path:
      t = st.scene.arena.terrain
      if t is not None:  # the blocks cover the whole square field
        half = 0.5 * st.scene.arena.side
        assert t.extent() == pytest.approx((-half, half, -half, half))
    # every setting starts from the same preliminary stage (P_G of §5.2.3)
    assert prelim == made['1'].stages[0]
    unseeded = ch5.ch5_path(s, seeded=False)
    assert unseeded.stages == config.stages[1:]
    assert presets.preset('ch5-path', s, seeded=False) == unseeded
  exp = presets.get('ch5-path')
  assert exp.staged and exp.default == '1' and exp.settings == SETTINGS + ('preliminary',)
  with pytest.raises(ValueError, match="allowed: \\['1', '2', '3', 'preliminary'\\]"):
    presets.preset('ch5-path', '4')
  # the preliminary stage alone: the one run whose final population all three settings share
  for seeded in (True, False):
    alone = presets.preset('ch5-path', 'preliminary', seeded=seeded)
    assert alone.stages == (made['1'].stages[0],)
    assert alone.stages[0].scene.robots == 1 and alone.stages[0].fitness_params.k2 == 0.0
    assert dataclasses.replace(alone, stages=made['2'].stages[1:]) == ch5.ch5_path('2', seeded=False)


def test_flexibility_terrains_are_the_ten_of_section_5_4():
  assert len(ch5.FLEX_TERRAINS) == 10
  assert [t for t in ch5.FLEX_TERRAINS if t[0] == 0.0] == [(0.0, None)]  # ω irrelevant at Δh = 0
  rough = {t for t in ch5.FLEX_TERRAINS if t[0] > 0}
  assert rough == {(dh, w) for dh in (0.1, 0.2, 0.3) for w in (0.5, 1.0, 1.5)}
  assert ch5.FLEX_EVALUATIONS == 30 and ch5.TRAJECTORY_STEPS == 500


# ----------------------------------------------------------------------------- target entries
def trajectory(targets, roll=None, pitch=None):
  """StepInfo of robots standing still whose target area per step is ``targets`` (T, N), level
  unless ``roll`` / ``pitch`` (T, N, rad) say otherwise."""
  targets = np.asarray(targets, np.int32)
  t, n = targets.shape
  front = np.zeros((t, n, 3))
  front[..., 1] = 1.0
  rng = np.array([[-0.5, 0.5]] * 12)
  return StepInfo(
    pos=jp.zeros((t, n, 3)),
    vel=jp.zeros((t, n, 3)),
    front=jp.asarray(front),
    roll=jp.zeros((t, n)) if roll is None else jp.asarray(roll, jp.float32),
    pitch=jp.zeros((t, n)) if pitch is None else jp.asarray(pitch, jp.float32),
    ir_bottom=jp.full((t, n), 0.5224),
    joint_angle=jp.zeros((t, n, 12)),
    joint_range=jp.broadcast_to(jp.asarray(rng), (t, 12, 2)),
    joint_vel=jp.zeros((t, n, 12)),
    sees_led_front=jp.zeros((t, n), bool),
    climbs=jp.zeros((t, n), jp.int32),
    target=jp.asarray(targets),
    step=jp.arange(t, dtype=jp.int32),
  )


FIT5 = fitness.ch5_fitness()
accumulate = jax.jit(fitness.accumulate, static_argnums=0)
PAD = 12  # every path padded with "outside" to one length: one compiled program


def entries(targets, alternate, reference_outside=True, term='fitness_2'):
  """fitness_2 (or another term) of robots whose target area per step is ``targets[i]``
  (lists, <= PAD long)."""
  padded = np.full((len(targets), PAD), -1)
  for i, path in enumerate(targets):
    padded[i, : len(path)] = path
  n = max(3, len(targets))  # one robot count too: the rest stay outside
  full = np.full((n, PAD), -1)
  full[: len(targets)] = padded
  info = trajectory(full.T)
  ref = jax.tree.map(lambda x: x[0], trajectory(np.full_like(full.T, -1)))
  p = fitness.Ch5Params(alternate=alternate)
  terms = accumulate(FIT5, info, p, ref) if reference_outside else accumulate(FIT5, info, p)
  return float(terms[term])


@pytest.mark.parametrize(
  'path, alternating, every',
  [
    ([-1, 0, 0, 0, 0, 0], 1, 1),  # one entry, then standing inside: no second count
    ([-1, 0, -1, 0, -1, 0], 1, 3),  # in and out of one area: counts once if alternating
    ([-1, 0, -1, 1, -1, 0, -1, 1], 4, 4),  # 0, 1, 0, 1: every entry alternates
    ([-1, 0, 0, -1, -1, 1, 1, 1, -1, 1, -1, 0], 3, 4),  # 0, 1, (1), 0
    ([-1, -1, -1, -1], 0, 0),  # never inside
  ],
)
def test_target_entries_on_hand_made_paths(path, alternating, every):
  assert entries([path], 1.0) == alternating
  assert entries([path], 0.0) == every
  # fitness_2 sums over robots (Eq 5.4)
  assert entries([path, path, [-1] * len(path)], 1.0) == 2 * alternating


def test_arrivals_per_robot_tell_a_path_from_scattered_arrivals():
  """robots_arrived counts robots with an entry, robots_shuttled those that entered both
  areas from outside, entries_max the most entries of one robot; under either rule."""
  shuttle = [-1, 0, -1, 1, -1, 0]  # 0 -> 1 -> 0: three alternating entries, both areas
  bounce = [-1, 0, -1, 0, -1, 0]  # in and out of area 0 only
  still = [-1] * 6
  paths = [shuttle, bounce, bounce, still]
  for alternate in (1.0, 0.0):
    assert entries(paths, alternate, term='robots_arrived') == 3
    assert entries(paths, alternate, term='robots_shuttled') == 1
  assert entries(paths, 1.0, term='entries_max') == 3  # the shuttle; each bounce counts once
  assert entries(paths, 0.0, term='entries_max') == 3
  assert entries(paths, 1.0) == 3 + 1 + 1
  # a robot that starts inside area 0 and walks into area 1 has entered one area only
  assert entries([[0, 0, -1, 1, 1, 1]], 1.0, reference_outside=False, term='robots_shuttled') == 0


def test_robots_turned_over_are_counted_ever_and_at_the_end():
  """robots_flipped counts robots whose |roll| or |pitch| passed 90° at some step,
  robots_on_back those still past it at the last step; tilts up to 90° never count.  The
  recordings' per-robot ``flipped`` uses the same rule (stepinfo.overturned)."""
  from mjxswarm.measures import stepinfo
  roll, pitch = np.zeros((PAD, 3)), np.zeros((PAD, 3))
  roll[4:7, 0] = 1.7  # rolled past vertical for three steps, then back on its legs
  pitch[5:, 1] = -3.1  # nose down onto its back from step 5 to the end
  roll[:, 2] = 0.5 * np.pi - 1e-3  # leaning hard, never past 90°
  info = trajectory(np.full((PAD, 3), -1), roll, pitch)
  terms = accumulate(FIT5, info, fitness.Ch5Params(), jax.tree.map(lambda x: x[0], trajectory(np.full((PAD, 3), -1))))
  assert float(terms['robots_flipped']) == 2 and float(terms['robots_on_back']) == 1
  assert float(terms['fitness_2']) == 0 and np.isfinite(float(terms['total']))  # not in F
  assert list(np.asarray(stepinfo.overturned(roll, pitch)).any(0)) == [True, True, False]


def test_a_robot_starting_inside_a_target_has_visited_it():
  # from the reset state (t = 0 in area 0) the area is not an entry; the next one into 1 is
  assert entries([[0, 0, -1, 0, -1, 1]], 1.0, reference_outside=False) == 1
  assert entries([[0, 0, -1, 0, -1, 1]], 0.0, reference_outside=False) == 2


def test_alternate_must_be_a_switch_value():
  with pytest.raises(ValueError, match='Ch5Params.alternate'):
    fitness.Ch5Params(alternate=2.0)


def test_f_v_is_a_trapezoid_centred_on_v_max():
  """Eq 5.2 with the preset's a and v_max: zero at rest and at 2 v_max, rising and falling
  with slope a, flat at v_max between v_max / a and 2 v_max - v_max / a, symmetric."""
  p = ch5.ch5_path('2').stages[-1].fitness_params
  v = np.linspace(0.0, 2 * p.v_max, 401)
  f = np.asarray(speed_trapezoid(jp.asarray(v), p.a, p.v_max))
  np.testing.assert_allclose(f, np.minimum(np.minimum(p.a * v, p.a * (2 * p.v_max - v)), p.v_max), atol=1e-7)
  np.testing.assert_allclose(f, f[::-1], atol=1e-6)  # symmetric about v_max
  assert f[0] == pytest.approx(0.0) and f[-1] == pytest.approx(0.0, abs=1e-7)
  plateau = v[np.isclose(f, p.v_max, atol=1e-7)]
  assert plateau.min() == pytest.approx(p.v_max / p.a, abs=2e-4)
  assert plateau.max() == pytest.approx(2 * p.v_max - p.v_max / p.a, abs=2e-4)
  assert f.max() == pytest.approx(p.v_max)


# ----------------------------------------------------------------------------- sensors
def place(sc, poses):
  """C MjData with robot i at poses[i] = (x, y, z, heading), after mj_forward."""
  d = mujoco.MjData(sc.model)
  for i, (x, y, z, h) in enumerate(poses):
    a = sc.index.root_qpos[i]
    d.qpos[a : a + 3] = (x, y, z)
    d.qpos[a + 3 : a + 7] = np.asarray(robot.yaw_quat(h))
  mujoco.mj_forward(sc.model, d)
  return d


@pytest.fixture(scope='module')
def rough_scene():
  sc = scene.build_scene(ch5.ch5_path('2').stages[-1].scene)
  return sc, sensors.Sensors(sc, sensors.SensorConfig('ch5'))


def test_ground_sensor_on_both_targets_of_the_rough_floor(rough_scene):
  """The bottom IR reports a target area on the block field too (the areas lie on the
  blocks), and nothing beside them or between them."""
  sc, s = rough_scene
  terrain = sc.config.arena.terrain
  (x0, y0), (x1, y1) = sc.config.arena.targets
  r = sc.config.arena.target_radius
  spots = [(x0, y0), (x1 + 0.6 * r, y1), (x0 - 0.6 * r, y0 + 0.6 * r), (0.0, 0.0), (x1, y1 + r + 0.5), (x0 + r + 0.5, y0)]
  z = [robot.STAND_HEIGHT + terrain.block_heights().max() for _ in spots]
  poses = [(x, y, zz, 0.3 * k) for k, ((x, y), zz) in enumerate(zip(spots, z))]
  poses += [(-8.0 + k, 8.0, robot.STAND_HEIGHT + 0.2, 0.0) for k in range(sc.robots - len(poses))]
  dx = mjx.put_data(sc.model, place(sc, poses), impl='jax')
  got = np.asarray(jax.jit(s.ground)(dx))[: len(spots)]
  np.testing.assert_array_equal(got, [1, 1, 1, 0, 0, 0])
  area = np.asarray(jax.jit(s.target)(dx))[: len(spots)]
  np.testing.assert_array_equal(area, [0, 1, 0, -1, -1, -1])
  obs = jax.jit(lambda d: s.assemble(s.readings(d, jp.zeros((sc.robots, 2), bool))))(dx)
  np.testing.assert_array_equal(np.asarray(obs)[: len(spots), sensors.layout_slices('ch5')['ground'][0]], got)


@pytest.fixture(scope='module')
def lone_robot():
  sc = scene.build_scene(scene.SceneConfig(arena=ch5.env1(), robots=1))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch5'))
  return sc, jax.jit(s.camera)


def test_landmark_seen_from_every_side_in_the_right_sector(lone_robot):
  """A robot 2.5 m from target 0's landmark, at headings all round and on every side of it:
  exactly the sector holding the landmark's bearing lights, in both colour channels (a
  landmark is told from a robot's LED), and nothing at 5 m, beyond the 4 m range."""
  sc, cam = lone_robot
  lx, ly = sc.config.arena.targets[0]
  width = 2 * math.pi / 6
  seen = set()
  for heading in np.linspace(-math.pi, math.pi, 5, endpoint=False):
    for k in range(6):  # sector k, 0 the rightmost, centred at bearing -π + (k + 0.5) width
      bearing = -math.pi + (k + 0.5) * width
      world = heading + bearing  # direction from the robot to the landmark
      for dist, lit in ((2.5, True), (5.0, False)):
        x, y = lx - dist * math.cos(world), ly - dist * math.sin(world)
        d = place(sc, [(x, y, robot.STAND_HEIGHT, heading)])
        got = np.asarray(cam(mjx.put_data(sc.model, d, impl='jax'), jp.zeros((1, 2), bool)))[0, 0]
        want = np.zeros((6, 2))
        if lit:
          want[k] = 1
          seen.add((k, round(math.degrees(world) % 360)))
        np.testing.assert_array_equal(got, want, err_msg=f'heading {heading:.2f}, sector {k}, {dist} m')
  assert len({k for k, _ in seen}) == 6 and len({w for _, w in seen}) >= 12  # all sectors, many sides


# ----------------------------------------------------------------------------- contacts
def test_contact_budget_holds_in_the_rough_20_robot_scene():
  """The rough Env-2 scene, 20 robots flailing at random for 300 control steps (C MuJoCo,
  the Env's options): the most contacts and constraint rows stay well inside the scene's
  budget (measured maxima: 132 contacts, 564 rows; docs/results/ch5.md)."""
  config = ch5.ch5_path('2').stages[-1].scene
  sc = scene.build_scene(config)
  m = physics.with_options(sc.model, physics.PhysicsConfig(impl='jax'))
  d = mujoco.MjData(m)
  rng = np.random.default_rng(0)
  terrain = config.arena.terrain
  for i, (x, y) in enumerate(scene.start_slots(config)):
    a = sc.index.root_qpos[i]
    d.qpos[a : a + 3] = (x, y, robot.STAND_HEIGHT + 0.005 + terrain.delta_h)
    d.qpos[a + 3 : a + 7] = np.asarray(robot.yaw_quat(rng.uniform(-math.pi, math.pi)))
  act = sc.index.actuator.reshape(-1)
  speed = m.actuator_ctrlrange[act, 1]
  most_contacts = most_rows = 0
  for _ in range(300):
    d.ctrl[act] = rng.uniform(-1, 1, len(act)) * speed
    for _ in range(physics.PhysicsConfig().substeps):
      mujoco.mj_step(m, d)
      most_contacts, most_rows = max(most_contacts, d.ncon), max(most_rows, d.nefc)
  budget = config.budget.resolve(config.robots)
  assert most_contacts > 20  # the robots stand on the blocks
  assert most_contacts < 0.75 * budget['contacts'] and most_rows < 0.75 * budget['constraints']
  assert np.isfinite(d.qpos).all()


# ----------------------------------------------------------------------------- analysis helpers
def evaluation_csv(path, labels, varied=None):
  cols = {
    'controller': np.repeat(labels, 2),
    'condition': np.full(2 * len(labels), 'base' if varied is None else varied[0]),
    'evaluation': np.tile([0, 1], len(labels)),
  }
  if varied is not None:
    cols['stage1.scene.arena.terrain.delta_h'] = np.full(2 * len(labels), varied[1])
    cols['stage1.scene.arena.terrain.omega'] = np.full(2 * len(labels), varied[2])
  cols['total'] = np.arange(2 * len(labels), dtype=float)
  return table.write_csv(path, table.make_table(cols))


def test_flexibility_table_joins_the_flat_and_rough_calls(tmp_path):
  labels = ['runs/flex/setting1.npy:0', 'runs/flex/setting3.npy:4']
  flat = evaluation_csv(tmp_path / 'flat.csv', labels)
  rough = evaluation_csv(tmp_path / 'rough.csv', labels, ('dh=0.3 w=1.5', 0.3, 1.5))
  t = ch5.flexibility_table([flat, rough], tmp_path / 'flex.csv')
  assert list(t['setting']) == [1, 1, 3, 3] * 2
  assert list(t['terrain']) == ['dh=0'] * 4 + ['dh=0.3 w=1.5'] * 4
  np.testing.assert_array_equal(t['delta_h'], [0.0] * 4 + [0.3] * 4)
  assert np.isnan(t['omega'][:4]).all() and (t['omega'][4:] == 1.5).all()
  back = table.read_csv(tmp_path / 'flex.csv')
  assert list(back['terrain']) == list(t['terrain']) and 'stage1.scene.arena.terrain.omega' not in back
  bad = evaluation_csv(tmp_path / 'bad.csv', ['runs/s1/best_genomes.npy:0'])
  with pytest.raises(ValueError, match='names no setting'):
    ch5.flexibility_table([bad])


def test_last_steps_keeps_the_last_control_steps_of_a_recording():
  """`analyze figures --last K` (Fig 5.10's last 500 steps): the state before the last K steps
  and those K, LEDs aligned per step, the label saying so; K beyond the recording keeps it all."""
  from mjxswarm.analyze import recordings

  qpos = np.arange(11 * 3, dtype=float).reshape(11, 3)  # reset state + 10 steps
  leds = np.arange(10 * 2).reshape(10, 1, 2)  # one row per step
  data = dict(qpos=qpos, leds=leds, steps=np.asarray(10), label=np.asarray('s1:0'), terms={})
  z = recordings.last_steps(data, 4)
  np.testing.assert_array_equal(z['qpos'], qpos[-5:])
  np.testing.assert_array_equal(z['leds'], leds[-4:])
  assert int(z['steps']) == 4 and 'last 4' in str(z['label']) and z['terms'] == {}
  np.testing.assert_array_equal(recordings.last_steps(data, 50)['qpos'], qpos)
  assert data['qpos'] is qpos and len(data['leds']) == 10  # the input is left as it was
  with pytest.raises(ValueError, match='--last'):
    recordings.last_steps(data, 0)


# ----------------------------------------------------------------------------- end to end
TINY = ['trials=1', 'population=4', 'parents=2', 'robots=2', 'steps=6', 'generations=1', 'chunk=1', 'physics.impl=jax']


def test_every_setting_starts_from_the_same_preliminary_stage_and_seeded_false_drops_it():
  """The preliminary walking stage (K2 = 0) is one and the same stage config in every setting,
  so the same seed gives every setting the same starting population (determinism is tested in
  test_evolve); ``seeded=False`` drops exactly that stage."""
  full = {s: presets.preset('ch5-path', s) for s in SETTINGS}
  assert full['1'].stages[0] == full['2'].stages[0] == full['3'].stages[0]
  for s in SETTINGS:
    assert presets.preset('ch5-path', s, seeded=False).stages == full[s].stages[1:]


@pytest.mark.slow
def test_setting_3_runs_every_stage_end_to_end_from_the_preliminary_run(tmp_path):
  """The recipe's order, tiny, through the CLI: the preliminary evolution as its own run
  (``--setting preliminary``), then setting 3 from its final population P_G (``--init-from``):
  Env-1, Env-2 (0.1, 1.0) and Env-2 (0.2, 1.0), each continuing the population of the one
  before (about 4 minutes on a 2-core CPU, nearly all compiling one program per stage;
  settings 1 and 2 run a subset of these stages)."""
  from mjxswarm import cli

  sets = [x for item in TINY for x in ('--set', item)]
  pre, run = tmp_path / 'preliminary', tmp_path / 'setting3'
  with contextlib.redirect_stdout(io.StringIO()) as printed:
    assert cli.main(['evolve', 'ch5-path', '--setting', 'preliminary', '--out', str(pre), '--no-progress', *sets]) == 0
    assert cli.main(['evolve', 'ch5-path', '--setting', '3', '--init-from', str(pre), '--out', str(run), '--no-progress', *sets]) == 0
  # one program compiled per stage, its seconds in summary.json and in the closing line
  compile_s = json.loads((run / 'summary.json').read_text())['compile_s']
  assert len(compile_s) == 3 and min(compile_s) > 0, compile_s
  said = re.search(r'compiling ([0-9.]+) s', printed.getvalue().splitlines()[-1])
  assert said and abs(float(said.group(1)) - sum(compile_s)) < 0.1, printed.getvalue()
  config = configs.apply_overrides(presets.preset('ch5-path', '3', seeded=False), TINY)
  saved = json.loads((run / 'config.json').read_text())
  assert [st['name'] for st in saved['stages']] == [st.name for st in config.stages] == ['env1', 'env2-dh0.1-w1', 'env2-dh0.2-w1']
  rows = (run / 'metrics.csv').read_text().strip().splitlines()
  assert len(rows) == 1 + 3  # a header and one generation per path stage, no preliminary stage
  # setting 3 started from P_G, the preliminary run's final population: its generation counter
  # carries on from there (a random start would count from 0)
  p_g = seeding.load_population(pre, config)
  first = seeding.load_population(run, config)
  assert p_g.theta.shape == first.theta.shape
  assert int(np.asarray(first.generation)[0]) == int(np.asarray(p_g.generation)[0]) + 3  # the counter carries on
  assert (run / 'best_genomes.npy').is_file() and (pre / 'best_genomes.npy').is_file()
