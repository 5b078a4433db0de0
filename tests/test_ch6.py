"""Ch6 step climbing: the measurement factors Σ, M_kp, M_pn2, M_pn3, M_to (Eq 6.1-6.5) on
hand-placed robots, the Σ box in front of the step face, the 'ch6' fitness, the ``ch6-step``
preset against §6.1-6.3, the Fig 6.8 correlation table, and a tiny end-to-end run."""
import contextlib
import io
import json
import math

import jax
import jax.numpy as jp
import mujoco
import numpy as np
import pytest

from mjxswarm import runio
from mjxswarm.evo import configs, evolve, fitness
from mjxswarm.analysis import stats
from mjxswarm.experiments import ch4, ch6, presets
from mjxswarm.measures import step_factors as sf
from mjxswarm.measures.stepinfo import StepInfo
from mjxswarm.sim import arenas, robot, scene, sensors

ARENA = arenas.Step(face='acute')
P = sf.factor_params(ARENA)  # x_Σ = 14.0 m: 1 m before the acute face's top edge at 15 m
FLOOR_Z = robot.STAND_HEIGHT  # a robot standing on the floor
DEG = math.pi / 180


def info(pos, roll=0.0, pitch_fwd=0.0, heading=0.0, climbs=0) -> StepInfo:
  """One control step of N hand-placed robots: ``pos`` (N, 3); ``roll``, ``pitch_fwd`` (Ch6's
  θ_pitch, tilting forward > 0) and ``heading`` (rad from +x) per robot or shared."""
  pos = np.asarray(pos, np.float32)
  n = len(pos)
  full = lambda v: np.broadcast_to(np.asarray(v, np.float32), (n,)).copy()
  h = full(heading)
  return StepInfo(
    pos=jp.asarray(pos),
    vel=jp.zeros((n, 3)),
    front=jp.asarray(np.stack([np.cos(h), np.sin(h), np.zeros(n)], -1)),
    roll=jp.asarray(full(roll)),
    pitch=jp.asarray(-full(pitch_fwd)),  # StepInfo's pitch is nose up > 0
    ir_bottom=jp.full(n, 0.5224),
    joint_angle=jp.zeros((n, 12)),
    joint_range=jp.asarray(robot.RobotConfig().ranges, jp.float32),
    joint_vel=jp.zeros((n, 12)),
    sees_led_front=jp.zeros(n, bool),
    climbs=jp.full(n, climbs, jp.int32),
    target=jp.full(n, -1, jp.int32),
    step=jp.zeros((), jp.int32),
  )


def stack(steps) -> StepInfo:
  return jax.tree.map(lambda *x: jp.stack(x), *steps)


def factors(steps, p=P) -> dict:
  return {k: float(v) for k, v in sf.accumulate(stack(steps), p).items()}


def front_of_face(k, y=0.0, dx=0.5):
  """Torso position of a robot standing on the floor ``dx`` before the face, ``k``-th in a row."""
  return [ARENA.face_front - dx, y + 0.7 * k, FLOOR_Z]


# ---------------------------------------------------------------------------- Σ (Eq 6.1)
def test_sigma_is_one_only_on_the_floor_in_front_of_the_face_facing_it():
  cases = [  # (position, roll, forward pitch, heading) -> Σ
    ((front_of_face(0), 0.0, 0.0, 0.0), True),
    (([13.9, 0.0, FLOOR_Z], 0.0, 0.0, 0.0), False),  # before the box (x_Σ = 14.0)
    (([14.5, 0.0, FLOOR_Z + 0.2], 0.0, 0.0, 0.0), False),  # on another robot's back
    (([16.8, 0.0, 0.36 + FLOOR_Z], 0.0, 0.0, 0.0), False),  # on the step top, past x_step
    ((front_of_face(0), 0.0, 0.0, math.pi), False),  # facing away from the step
    ((front_of_face(0), 0.0, 0.0, 55 * DEG), True),  # |θ_yaw| < 60°
    ((front_of_face(0), 0.0, 0.0, -65 * DEG), False),
    ((front_of_face(0), 38 * DEG, 0.0, 0.0), True),  # |θ_roll| < 40°
    ((front_of_face(0), -42 * DEG, 0.0, 0.0), False),
    ((front_of_face(0), 0.0, 28 * DEG, 0.0), True),  # |θ_pitch| < 30°
    ((front_of_face(0), 0.0, -32 * DEG, 0.0), False),
  ]
  pos = [c[0][0] for c in cases]
  got = sf.in_sigma(info(pos, *[[c[0][k] for c in cases] for k in (1, 2, 3)]), P)
  assert np.asarray(got).tolist() == [want for _, want in cases]


@pytest.mark.parametrize('face', ch6.FACES)
def test_sigma_box_is_the_floor_just_before_the_step_face(face):
  """x_Σ is derived from the arena: between it and the face, rays straight down hit the floor
  (C MuJoCo mj_ray on the built scene); just past the face's front they hit the step top.
  The thesis's own x_Σ = 15.2 m would lie past this arena's face."""
  arena = arenas.Step(face=face)
  p = fitness.ch6_params(arena).factors
  assert p.x_sigma == pytest.approx(arena.face_front - sf.SIGMA_DEPTH)
  assert sf.FactorParams().x_sigma > arena.face_front - 0.3  # why it is derived
  sc = scene.build_scene(scene.SceneConfig(arena=arena, robots=1, placement=scene.default_placement(arena, 1)))
  m, d = sc.model, mujoco.MjData(sc.model)
  mujoco.mj_forward(m, d)
  gid = np.array([-1], np.int32)
  top = lambda x: 3.0 - mujoco.mj_ray(m, d, np.array([x, 1.5, 3.0]), np.array([0, 0, -1.0]), None, 1, -1, gid)
  for x in np.linspace(p.x_sigma + 0.01, arena.face_front - 0.01, 5):
    assert top(x) == pytest.approx(0.0, abs=1e-6), x
  assert top(max(arena.x_face, arena.face_foot) + 0.05) == pytest.approx(arena.height, abs=1e-6)


def test_a_ch6_robot_standing_before_the_face_satisfies_sigma():
  """z_Σ = 0.19 m fits the thick-shell robot: settled on its feet (C MuJoCo, 1 s) half a
  metre before the acute face, facing it, it is in the Σ box; lifted onto a stone's height
  it is not."""
  sc = scene.build_scene(scene.SceneConfig(arena=ARENA, robots=1, robot=ch6.ROBOT))
  m, d = sc.model, mujoco.MjData(sc.model)
  a = sc.index.root_qpos[0]
  d.qpos[a:a + 7] = [ARENA.face_front - 0.5, 0.0, FLOOR_Z + 0.02, *np.asarray(robot.yaw_quat(0.0))]
  for _ in range(60):
    mujoco.mj_step(m, d)
  body = sc.index.torso_body
  xmat = jp.asarray(d.xmat[body].reshape(-1, 3, 3))
  rp = sensors.roll_pitch_of(xmat)
  step = info(d.xpos[body], np.asarray(rp[:, 0]), -np.asarray(rp[:, 1]))
  step = step.replace(front=xmat[:, :, 1])
  assert bool(sf.in_sigma(step, P)[0]) and d.xpos[body][0, 2] < P.z_sigma
  assert not bool(sf.in_sigma(step.replace(pos=step.pos + jp.array([0.0, 0.0, 0.21])), P)[0])


# ---------------------------------------------------------------------------- M factors
def test_m_kp_sums_forward_pitch_of_robots_in_the_box_over_n_robots():
  """Eq 6.2: (1/N_r) Σ_t Σ_i θ_pitch,i [Σ_i = 1]; a robot outside the box adds nothing."""
  pos = [front_of_face(0), front_of_face(1), [5.0, 0.0, FLOOR_Z]]
  pitch = [10 * DEG, -20 * DEG, 25 * DEG]
  f = factors([info(pos, pitch_fwd=pitch)] * 3)
  assert f['m_kp'] == pytest.approx(3 * (10 - 20) * DEG / 3, rel=1e-5)
  assert f['sigma_box'] == pytest.approx(3 * 2 / 3)
  nose_up = factors([info(pos[:1], pitch_fwd=-15 * DEG)])  # leaning back like a slope: negative
  assert nose_up['m_kp'] == pytest.approx(-15 * DEG, rel=1e-5)


def test_m_pn2_counts_steps_with_just_two_close_robots_in_the_box():
  """Eq 6.3: just two robots with Σ = 1, pitches in (-45°, 15°), closer than 0.8 m."""
  far = [5.0, 0.0, FLOOR_Z]
  two = [front_of_face(0, dx=0.5), front_of_face(0, y=0.6, dx=0.5), far]
  assert factors([info(two)] * 4)['m_pn2'] == 4
  apart = [front_of_face(0, y=-0.5), front_of_face(0, y=0.5), far]  # 1.0 m apart
  assert factors([info(apart)])['m_pn2'] == 0
  tilted = info(two, pitch_fwd=[20 * DEG, 0.0, 0.0])  # in Σ (< 30°) but not in (-45°, 15°)
  assert factors([tilted])['m_pn2'] == 0 and factors([tilted])['sigma_box'] == pytest.approx(2 / 3)
  three = [front_of_face(0), front_of_face(0, y=0.6), front_of_face(0, y=-0.6)]
  f = factors([info(three)])
  assert f['m_pn2'] == 0 and f['m_pn3'] == 1  # three in the box: M_pn3's situation
  one_step_each = factors([info(two), info(apart), info(two)])
  assert one_step_each['m_pn2'] == 2


def test_m_pn3_counts_steps_with_just_three_robots_in_the_box_all_in_the_pitch_range():
  """Eq 6.4: just three robots with Σ = 1, all three pitches in (-45°, 15°)."""
  row = [front_of_face(0, y=y) for y in (-1.2, -0.4, 0.4, 1.2)]
  far = [5.0, 0.0, FLOOR_Z]
  assert factors([info(row[:3] + [far])] * 5)['m_pn3'] == 5
  assert factors([info(row[:3] + [far], pitch_fwd=[0.0, 0.0, 20 * DEG, 0.0])])['m_pn3'] == 0
  assert factors([info(row)])['m_pn3'] == 0  # four in the box
  assert factors([info(row[:2] + [far, far])])['m_pn3'] == 0


def test_m_to_counts_turned_over_robots_anywhere():
  """Eq 6.5: (1/N_r) Σ_t Σ_i [|θ_roll,i| > 135°], regardless of Σ."""
  pos = [[5.0, 0.0, 0.1], front_of_face(0), [16.8, 0.0, 0.45], [8.0, 1.0, 0.1]]
  roll = [150 * DEG, -170 * DEG, 120 * DEG, 0.0]
  f = factors([info(pos, roll=roll)] * 3)
  assert f['m_to'] == pytest.approx(3 * 2 / 4)
  assert f['sigma_box'] == 0  # the turned-over robot in front of the face is not in Σ


def test_factors_vmap_over_scenes_equals_a_loop():
  a = [info([front_of_face(0), front_of_face(0, y=0.6)], pitch_fwd=[5 * DEG, -3 * DEG])] * 2
  b = [info([front_of_face(0), [5.0, 0, FLOOR_Z]], roll=[0.0, 2.5])] * 2
  both = jax.tree.map(lambda *x: jp.stack(x), stack(a), stack(b))
  got = jax.jit(jax.vmap(lambda t: sf.accumulate(t, P)))(both)
  for k, want in enumerate((factors(a), factors(b))):
    assert {n: float(v[k]) for n, v in got.items()} == pytest.approx(want)


def test_factor_params_refuse_bad_values_naming_the_field():
  with pytest.raises(ValueError, match='FactorParams.roll_to'):
    sf.FactorParams(roll_to=200.0)
  with pytest.raises(ValueError, match='pitch_pn_low.*pitch_pn_high'):
    sf.FactorParams(pitch_pn_low=20.0, pitch_pn_high=15.0)
  with pytest.raises(ValueError, match='Step arena'):
    sf.sigma_x(arenas.Corridor())


# ---------------------------------------------------------------------------- the fitness
def test_ch6_fitness_adds_climbs_and_factors_to_ch4_terms():
  p = fitness.ch6_params(ARENA)
  fit = fitness.FITNESSES['ch6']()
  pos = [front_of_face(0), [16.8, 0.0, 0.52], [5.0, 0.0, FLOOR_Z]]  # one robot past x_step
  steps = [info(pos, climbs=0)] * 2 + [info(pos, climbs=2)]
  terms = {k: float(v) for k, v in fitness.accumulate(fit, stack(steps), p).items()}
  ch4 = fitness.accumulate(fitness.ch4_fitness(), stack(steps), p)
  assert terms['fitness_3'] == 3 * 2 + 1  # Eq 3.4 as ch3 counts it: climbs + still beyond
  assert terms['fitness_1'] == pytest.approx(float(ch4['fitness_1']))
  assert terms['total'] == pytest.approx(p.k1 * terms['fitness_1'] + p.k2 * terms['fitness_2'] + p.k3 * 7)
  assert terms['sigma_box'] == pytest.approx(3 / 3) and terms['valid'] == 1.0
  assert set(sf.FACTORS) <= set(terms)
  bad = stack(steps[:2] + [steps[2].replace(pos=steps[2].pos.at[0, 0].set(jp.nan))])
  worst = fitness.accumulate(fit, bad, p)
  assert not bool(worst['valid']) and all(np.isnan(float(worst[k])) for k in ('total',) + sf.FACTORS)


def test_k3_fitness_3_dominates_the_other_terms():
  """§6.1: K_3 fitness_3 ≫ K_1 fitness_1, K_2 fitness_2: one climb outweighs the most the
  others can give ten robots over T = 5000 steps."""
  p = fitness.Ch6Params()
  x_max = float(fitness.theoretical_x_max(p, 10))
  assert p.k3 > 30 * (p.k1 * x_max + p.k2 * 10 * 5000)


# ---------------------------------------------------------------------------- the preset
def info_json(*args):
  from mjxswarm import cli

  out = io.StringIO()
  with contextlib.redirect_stdout(out):
    code = cli.main(['info', 'ch6-step', *args, '--json'])
  assert code in (0, None)
  return json.loads(out.getvalue())


def test_preset_has_chapter_6_values():
  got = info_json()
  assert got['preset'] == 'ch6-step' and got['strategy'] == 'es'
  assert (got['parents'], got['population']) == (64, 192)  # §6.1, "as in Chapter 5"
  assert got['trials'] == 10  # §6.3: ten evolutionary processes
  assert got['controller'] == 'elman' and got['genome_size'] == 9360 and got['obs_size'] == 56
  assert got['strategy_params']['sigma_init'] == pytest.approx(0.005)  # Table 4.1
  assert (got['strategy_params']['sigma_min'], got['strategy_params']['sigma_max']) == pytest.approx((0.0005, 0.15))
  assert got['shell'] == 'thick' and got['joint_range'] == 'wide'  # §6.1, Fig 6.2
  assert got['carapace'] == pytest.approx(0.3)  # ours, for climbing (xml/README.md)
  assert got['step_height'] == pytest.approx(0.36) and got['x_face'] - got['replace_x'] == pytest.approx(5.0)
  names = [s['name'] for s in got['stages']]
  assert names == ['exp0-0-C', 'exp1-1-A', 'ch6-acute']  # from the Ch4 line (§6.1)
  last = got['stages'][-1]
  assert (last['robots'], last['steps'], last['evaluations'], last['generations']) == (10, 5000, 1, 1000)
  assert last['fitness'] == 'ch6' and last['layout'] == 'ch6'
  fp = last['fitness_params']
  assert fp['x_step'] == pytest.approx(got['x_step'])
  assert fp['factors']['x_sigma'] == pytest.approx(got['x_face'] - sf.SIGMA_DEPTH)
  assert (fp['factors']['z_sigma'], fp['factors']['r_pn2']) == pytest.approx((0.19, 0.8))  # §6.2
  assert [fp['factors'][k] for k in ('roll_sigma', 'pitch_sigma', 'yaw_sigma', 'roll_to')] == [40, 30, 60, 135]
  assert (fp['factors']['pitch_pn_low'], fp['factors']['pitch_pn_high']) == (-45, 15)
  assert (fp['c2'], fp['rho']) == pytest.approx((0.01, 0.6))  # Table B.1 Exp-1, shared by Ch6


def test_preset_stages_seeding_and_faces():
  cfg = presets.preset('ch6-step')
  assert cfg.stages[:2] == ch4.ch4_exp1('1-A').stages  # 0-C then 1-A as ch4-exp1 has them
  assert cfg.stages[2].scene.arena.face == 'acute' and cfg.stages[2].scene.robot == ch6.ROBOT
  alone = presets.preset('ch6-step', seeded=False)  # what --init-from runs
  assert alone.stages == cfg.stages[2:] and alone.population == 192
  assert presets.preset('ch6-step', 'vertical').stages[-1].scene.arena.face == 'vertical'
  with pytest.raises(ValueError, match="allowed: \\['acute', 'vertical', 'obtuse'\\]"):
    ch6.ch6_step('round')


# ---------------------------------------------------------------------------- Fig 6.8
def test_correlations_stack_one_row_per_controller_and_factor():
  rng = np.random.default_rng(0)
  n = 12
  fit3 = np.tile(np.arange(n, dtype=float), 2)
  t = {
    'controller': np.repeat(['a', 'b'], n),
    'fitness_3': fit3,
    'm_kp': -fit3,  # perfectly anti-correlated
    'm_pn3': fit3 + rng.normal(0, 0.1, 2 * n),
    'm_pn2': np.zeros(2 * n),  # constant: no correlation defined
  }
  c = stats.correlations(t, ('m_kp', 'm_pn3', 'm_pn2'), 'fitness_3', by='controller')
  assert list(c['controller']) == ['a', 'b'] * 3 and list(c['x']) == ['m_kp'] * 2 + ['m_pn3'] * 2 + ['m_pn2'] * 2
  assert np.allclose(c['r'][:2], -1.0) and (c['r'][2:4] > 0.9).all() and np.isnan(c['r'][4:]).all()
  with pytest.raises(ValueError, match='xs'):
    stats.correlations(t, 'm_kp', 'fitness_3')


def test_compare_writes_the_stacked_correlation_table_of_fig_6_8(tmp_path, capsys):
  """`analyze compare --correlate A --correlate B`: one CSV with a row per controller and
  factor, the table `analyze figures --value r --group x` box-plots."""
  from mjxswarm import analyze
  from mjxswarm.analysis import table

  fit3 = np.tile(np.arange(8, dtype=float), 2)
  t = {
    'controller': np.repeat(['a', 'b'], 8),
    'condition': np.repeat(['base'], 16),
    'fitness_3': fit3,
    'm_kp': -fit3,
    'm_to': fit3**2,
  }
  csv = table.write_csv(tmp_path / 'evaluation.csv', t)
  rc = analyze.main(
    ['compare', str(csv), '--value', 'fitness_3', '--group', 'condition', '--by', 'controller']
    + ['--correlate', 'm_kp', '--correlate', 'm_to', '--out', str(tmp_path / 'stats')]
  )
  assert rc == 0
  capsys.readouterr()
  c = table.read_csv(tmp_path / 'stats' / 'fitness_3_correlations.csv')
  assert list(c['x']) == ['m_kp', 'm_kp', 'm_to', 'm_to'] and list(c['controller']) == ['a', 'b', 'a', 'b']
  np.testing.assert_allclose(c['r'], [-1.0, -1.0, 1.0, 1.0])  # Spearman: monotone either way


# ---------------------------------------------------------------------------- end to end
@pytest.mark.slow
def test_tiny_run_logs_the_factors_per_generation(tmp_path):
  """The step stage alone, tiny: metrics.csv has every factor column, finite."""
  config = configs.apply_overrides(
    presets.preset('ch6-step', seeded=False),
    ['trials=1', 'population=4', 'parents=2', 'robots=3', 'steps=8', 'generations=2', 'chunk=2', 'physics.impl=jax'],
  )
  evolve.evolve(config, tmp_path, progress=False)
  rows = runio.read_csv(tmp_path / 'metrics.csv')
  assert len(rows) == 2
  assert float(rows[0]['sigma_mean']) == pytest.approx(0.005, rel=0.5)  # the ES's σ, not Σ's column
  for name in sf.FACTORS + ('fitness_3',):
    for stat in ('mean', 'max', 'best'):
      assert all(math.isfinite(float(r[f'{name}_{stat}'])) for r in rows), (name, stat)
