"""The robot's body allows climbing onto robots; a lone robot cannot climb the 0.36 m step.

C MuJoCo probes of mjxswarm.analysis.climbing (the scene model with the Env's physics options), so
each attempt costs well under a second on the CPU.  Thesis Ch3 §3.1, Ch6 §6.1: robots use
other robots as stepping stones to get up a step almost twice their height.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjxswarm.sim import arenas, robot, scene
from mjxswarm.analysis import climbing
from mjxswarm.evo.controllers.gaits import OscillatorConfig
from mjxswarm.sim.physics import Env, PhysicsConfig


def _front_foot_reach(joint_range: str) -> np.ndarray:
  """(K, 3) front-left foot centres relative to the torso centre over the joint ranges."""
  s = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1,
                                          robot=robot.RobotConfig(joint_range=joint_range)))
  m, ix = s.model, s.index
  d = mujoco.MjData(m)
  d.qpos[ix.root_qpos[0]:ix.root_qpos[0] + 7] = [0, 0, 0, 1, 0, 0, 0]
  qs, ql = m.jnt_qposadr[ix.joint[0][0]], m.jnt_qposadr[ix.joint[0][1]]
  pts = []
  for sw in np.linspace(*m.jnt_range[ix.joint[0][0]], 21):
    for li in np.linspace(*m.jnt_range[ix.joint[0][1]], 21):
      d.qpos[qs], d.qpos[ql] = sw, li
      mujoco.mj_kinematics(m, d)
      pts.append(d.geom_xpos[ix.foot_geom[0][0]].copy())
  return np.asarray(pts)


@pytest.mark.parametrize('joint_range', ['wide', 'narrow'])
def test_front_foot_reaches_a_shell_top_ahead_and_the_step_top_from_stones(joint_range):
  """A front foot can rest on a standing robot's shell top (0.21 m) ahead of the climber's
  nose, and, from a climber lying on stones (torso at 0.21 + 0.055 m), on the 0.36 m step top
  past its nose; joints at 0 keep the documented stance (torso 0.155 m up)."""
  pts = _front_foot_reach(joint_range)
  r = 0.025  # foot radius
  nose = 0.2 + 0.055
  z_stand = robot.STAND_HEIGHT
  on_shell = (pts[:, 2] + z_stand >= 0.21 + r) & (pts[:, 1] >= nose + 0.1)
  assert on_shell.any(), 'no front-foot position above a shell top ahead of the nose'
  z_on_stones = 0.21 + 0.055
  on_step = (pts[:, 2] + z_on_stones >= 0.36 + r) & (pts[:, 1] >= nose + r)
  assert on_step.any(), 'no front-foot position above the step top from a pair of stones'
  # the variants keep their relation: Ch4's ranges are wider, and reach further up
  wide, narrow = robot.JOINT_RANGES['wide'], robot.JOINT_RANGES['narrow']
  assert wide[0] < narrow[0] < 0 < narrow[1] < wide[1] and wide[2] < narrow[2] < 0 < narrow[3] < wide[3]


def test_a_lone_robot_never_climbs_the_step():
  """Without stepping stones no scripted gait gets a robot up the 0.36 m step."""
  probe = climbing.build_probe('alone')
  gaits = climbing.gait_grid('tripod')[::18] + climbing.gait_grid('bound')[::18]
  r = climbing.feasibility(probe, gaits, seeds=[0], steps=300)
  assert r['attempts'] == 8 and r['succeeded'] == 0 and r['nonfinite'] == 0, r


def test_a_robot_climbs_onto_a_standing_robot():
  """From behind, a scripted tripod with pitch feedback gets onto another robot's back."""
  probe = climbing.build_probe('onto')
  # one of the sweep's gaits (climbing.gait_grid) that climbs on most placements
  gait = climbing.ClimbGait('tripod', swing=0.7, lift_up=0.9, lift_stance=-0.5, freq=0.75)
  results = [climbing.attempt(probe, gait, seed, steps=450) for seed in range(3)]
  assert sum(r['ok'] for r in results) >= 2, results
  assert not any(r['nonfinite'] for r in results)


def test_the_step_is_climbable_from_a_shell_top_high_platform():
  """From a flat platform as high as a robot's shell top, the 0.36 m step top is reached."""
  probe = climbing.build_probe('platform')
  gait = climbing.ClimbGait('bound', swing=0.7, lift_up=1.2, lift_stance=-0.2, freq=1.25, k_pitch=1.5)
  results = [climbing.attempt(probe, gait, seed, steps=450) for seed in range(4)]
  assert sum(r['ok'] for r in results) >= 2, results


def test_a_shell_high_box_stops_the_ch3_oscillator_that_climbs_onto_a_robot():
  """`up-platform`: the box a climber gets up the step from (`platform`) cannot itself be
  climbed from the floor -- the Ch3 oscillator walks into its side and stays on the floor, where
  the same gait gets onto a standing robot's back (docs/climbing.md, 0 of 16 against 13)."""
  rc = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
  gait = climbing.OscillatorGait()  # the Ch3 preset's oscillator, 0.35 : 0.3 : 2 Hz
  up = climbing.build_probe('up-platform', rc)
  runs = [climbing.attempt(up, gait, seed, steps=400) for seed in range(2)]
  assert all(not r['ok'] and not r['flipped'] and r['z_max'] < climbing.SHELL_TOP + 0.1 for r in runs), runs
  box_back = up.x_face - 1.0
  assert all(box_back - 0.5 < r['x_max'] < box_back for r in runs), runs  # pressed against its side


def test_two_carapace_stones_carry_a_climber_up_the_step():
  """Standing on two carapace robots at the face, a scripted tripod gets onto the 0.36 m step
  top, upright, from a good share of randomised placements; the same gait from the same
  distance without stones never does (docs/climbing.md: 8 of 20 placements)."""
  gait = climbing.ClimbGait('tripod', swing=0.7, lift_up=0.9, lift_stance=-0.2, freq=1.25)
  on = climbing.build_probe('on-stones-2', robot.RobotConfig(carapace=robot.CARAPACE_CLIMB))
  ok = [climbing.attempt(on, gait, seed, steps=300)['ok'] for seed in range(8)]
  assert sum(ok) >= 2, ok
  alone = climbing.build_probe('alone')
  assert not any(climbing.attempt(alone, gait, seed, steps=300)['ok'] for seed in range(4))


def test_gait_sample_covers_every_axis_of_the_grid():
  """A sub-sample of the gait grid keeps every value of every axis (a plain stride would not)."""
  grid, sample = climbing.gait_grid('bound'), climbing.gait_sample('bound', 3)
  assert len(sample) == len(grid) // 3 and all(g.kind == 'bound' for g in sample)
  for axis in ('swing', 'lift_up', 'lift_stance', 'freq', 'k_pitch'):
    assert {getattr(g, axis) for g in sample} == {getattr(g, axis) for g in grid}, axis
  with pytest.raises(ValueError, match='every'):
    climbing.gait_sample('tripod', 0)


def test_climb_success_is_judged_on_the_step_top_upright():
  probe = climbing.build_probe('alone')
  xf, h = probe.x_face, probe.step_height
  before = np.array([[xf - 0.5, 0.0, 0.155]] * 3)
  against_face = np.array([[xf - 0.3, 0.0, 0.5]])
  on_top = np.array([[xf - 0.5, 0.0, 0.155], [xf + 0.4, 0.0, h + 0.06]])
  assert not climbing.succeeded(probe, before, np.ones(3))
  assert not climbing.succeeded(probe, against_face, np.ones(1))
  assert climbing.succeeded(probe, on_top, np.ones(2))
  assert not climbing.succeeded(probe, on_top, np.array([1.0, -1.0]))  # landed upside down


def test_bad_gait_and_scenario_are_refused():
  with pytest.raises(ValueError, match='ClimbGait.kind'):
    climbing.ClimbGait(kind='gallop')
  with pytest.raises(ValueError, match='ClimbGait.freq'):
    climbing.ClimbGait(freq=float('nan'))
  with pytest.raises(ValueError, match='scenario'):
    climbing.build_probe('ladder')


def _rest_on_two_stones(carapace: float):
  """A robot dropped onto two robots standing side by side; after 2 s: (torso z, feet contacts
  on the stones, body contacts on the stones)."""
  rc = robot.RobotConfig(carapace=carapace)
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=3, robot=rc,
                                           placement=scene.Placement(spacing=1.0, jitter=0.0)))
  m = Env(sc, PhysicsConfig(impl="jax")).mj_model
  d = mujoco.MjData(m)
  half = (carapace + 0.01) if carapace else 0.25  # stones as close as their feet allow
  for i, (y, z) in enumerate([(half, 0.16), (-half, 0.16), (0.0, 0.16 + 0.21 + 0.01)]):
    a = sc.index.root_qpos[i]
    d.qpos[a:a + 7] = [0.0, y, z, 1, 0, 0, 0]
  for _ in range(120):
    mujoco.mj_step(m, d)
  ix = sc.index
  feet, body = set(ix.foot_geom[2]), set(ix.body_geom[2])
  on = lambda mine: sum(1 for c in d.contact[:d.ncon] for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1))
                        if a in mine and ix.geom_robot[b] in (0, 1))
  return float(d.xpos[ix.torso_body[2], 2]), on(feet), on(body)


def test_a_carapace_makes_two_stones_a_floor_to_stand_on():
  """With a carapace wider than the stance, a robot on two stones stands on its feet; with the
  bare 0.19 m shell it lies on its belly with its feet beside the stones."""
  z, feet, body = _rest_on_two_stones(robot.CARAPACE_CLIMB)
  assert feet >= 3 and body == 0 and z > 0.21 + 0.12, (z, feet, body)
  z, feet, body = _rest_on_two_stones(0.0)
  assert feet == 0 and body > 0 and z < 0.21 + 0.08, (z, feet, body)


def _standing(rc: robot.RobotConfig):
  """One robot of ``rc`` on flat ground, torso at its standing height: (model, index, data)."""
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1, robot=rc))
  d = mujoco.MjData(sc.model)
  d.qpos[sc.index.root_qpos[0] + 2] = robot.STAND_HEIGHT
  mujoco.mj_forward(sc.model, d)
  return sc.model, sc.index, d


@pytest.mark.parametrize('shell', ['normal', 'thick'])
def test_carapace_geometry(shell):
  """The plate's top is the shell top, it spans the shell's length, the mass stays 2.68 kg."""
  m, ix, d = _standing(robot.RobotConfig(shell=shell, carapace=0.3))
  shell_g, plate = ix.body_geom[0][0], ix.body_geom[0][3]
  assert m.geom(plate).name.endswith('carapace')
  top = d.geom_xpos[shell_g, 2] + m.geom_size[shell_g, 0]
  assert d.geom_xpos[plate, 2] + m.geom_size[plate, 2] == pytest.approx(top, abs=1e-9)
  assert m.geom_size[plate, 0] == pytest.approx(0.3) and m.geom_size[plate, 1] == pytest.approx(0.2 + m.geom_size[shell_g, 0])
  assert m.body_subtreemass[ix.torso_body[0]] == pytest.approx(2.68)
  for bad in (-0.1, 0.05, 0.5, float('nan'), True):
    with pytest.raises(ValueError, match='RobotConfig.carapace'):
      robot.RobotConfig(carapace=bad)


def test_ramp_geometry():
  """The ramp's top surface starts on the carapace's rear top edge and slopes down behind at
  RAMP_ANGLE, ending 0.06 m above the floor (0.3 m long, normal shell); the mass stays 2.68 kg;
  a ramp without a carapace or of a bad length is refused, naming the field."""
  rc = robot.RobotConfig(carapace=0.3, ramp=0.3)
  m, ix, d = _standing(rc)
  plate, ramp = ix.body_geom[0][3], ix.body_geom[0][4]
  assert m.geom(ramp).name.endswith('ramp') and rc.body_geoms[-1] == 'ramp'
  torso = ix.torso_body[0]
  local = lambda p: d.xmat[torso].reshape(3, 3).T @ (p - d.xpos[torso]) + [0, 0, robot.STAND_HEIGHT]
  rot = d.geom_xmat[ramp].reshape(3, 3)
  top_mid = d.geom_xpos[ramp] + rot[:, 2] * m.geom_size[ramp, 2]
  upper = local(top_mid + rot[:, 1] * m.geom_size[ramp, 1])  # robot frame (front +y), z over the floor
  lower = local(top_mid - rot[:, 1] * m.geom_size[ramp, 1])
  centre = local(d.geom_xpos[plate])
  plate_top, plate_rear = centre[2] + m.geom_size[plate, 2], centre[1] - m.geom_size[plate, 1]
  assert upper[2] == pytest.approx(plate_top, abs=1e-9) and upper[1] == pytest.approx(plate_rear, abs=1e-9)
  assert lower[2] == pytest.approx(0.06, abs=0.005) and lower[1] < plate_rear - 0.25
  assert np.degrees(np.arctan2(upper[2] - lower[2], upper[1] - lower[1])) == pytest.approx(30.0)
  assert m.geom_size[ramp, 0] == pytest.approx(0.3)
  assert m.body_subtreemass[ix.torso_body[0]] == pytest.approx(2.68)
  with pytest.raises(ValueError, match='RobotConfig.ramp=0.3 needs a carapace'):
    robot.RobotConfig(ramp=0.3)
  for bad in (-0.1, 0.05, 0.5, float('nan')):
    with pytest.raises(ValueError, match='RobotConfig.ramp'):
      robot.RobotConfig(carapace=0.3, ramp=bad)


def test_a_ramp_gets_the_ch3_oscillator_from_the_floor_onto_the_stones():
  """`stones-2`, the Ch3 preset's oscillator: with a 0.3 m ramp behind each carapace the climber
  ends up standing level on the two stones' backs, without one it never does
  (docs/climbing.md: 13 against 0 of 16 placements)."""
  gait = climbing.OscillatorGait()
  on = {}
  for ramp in (0.0, 0.3):
    probe = climbing.build_probe('stones-2', robot.RobotConfig(joint_range='narrow', carapace=0.3, ramp=ramp))
    on[ramp] = [climbing.attempt(probe, gait, seed, steps=400)['on_stones'] for seed in range(3)]
  assert sum(on[0.3]) >= 2 and not any(on[0.0]), on


def test_walking_robots_with_ramps_climb_the_step_over_one_another():
  """`walking-10` (ten stones and the climber) with the Ch3 oscillator (lift 0.45): with a ramp
  behind every carapace, robots walking into the face get onto each other's backs and up the
  0.36 m step, which no robot climbs alone; without the ramps none does (docs/climbing.md: 6
  against 0 of 16 placements at lift 0.45, normal shell)."""
  gait = climbing.OscillatorGait(OscillatorConfig(lift=0.45))
  climbed = {}
  for ramp, seeds in ((0.3, range(8)), (0.0, range(3))):
    probe = climbing.build_probe('walking-10', robot.RobotConfig(joint_range='narrow', carapace=0.3, ramp=ramp))
    runs = [climbing.attempt(probe, gait, seed, steps=800) for seed in seeds]
    assert not any(r['nonfinite'] for r in runs)
    climbed[ramp] = [r['climbed'] for r in runs]
  assert sum(c > 0 for c in climbed[0.3]) >= 2 and sum(climbed[0.0]) == 0, climbed


def test_pitch_is_the_sensors_pitch():
  """climbing.pitch_of (numpy, for the C loop) equals the pitch of sensors.roll_pitch_of."""
  from mjxswarm.sim import sensors
  rng = np.random.default_rng(0)
  for _ in range(20):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    expected = float(sensors.roll_pitch_of(mat.reshape(3, 3))[1])
    assert climbing.pitch_of(mat) == pytest.approx(expected, abs=1e-6)


def test_a_diverged_attempt_is_reported_although_mujoco_reset_the_state():
  """C MuJoCo resets a diverged state to a finite one; the warning counter still tells."""
  probe = climbing.build_probe('onto')
  d = mujoco.MjData(probe.model)
  mujoco.mj_forward(probe.model, d)
  assert not climbing.diverged(d)
  d.qvel[:] = 1e30
  mujoco.mj_step(probe.model, d)
  assert np.isfinite(d.qpos).all() and climbing.diverged(d)


def test_oscillator_gait_is_the_ch3_controllers_angle_trajectory():
  """At full perceptron output the Ch3 controller's set-points follow the tripod oscillator's
  angle trajectory; a scale outside tanh's range is refused by name."""
  from mjxswarm.evo.controllers import gaits

  g = climbing.OscillatorGait()
  for k in (0, 5, 15, 16, 40, 333):
    want = np.asarray(gaits.oscillator_angles(g.oscillator, k))
    np.testing.assert_allclose(g.setpoints(k / 30.0, 0.0), want, atol=1e-6)
  np.testing.assert_allclose(climbing.OscillatorGait(scale=-0.5).setpoints(0.4, 0.0), -0.5 * g.setpoints(0.4, 0.0))
  with pytest.raises(ValueError, match='OscillatorGait.scale'):
    climbing.OscillatorGait(scale=1.5)


def test_ch3_oscillator_gets_the_ch3_robot_onto_a_robot_but_not_up_the_step_alone():
  """The Ch3 robot (narrow ranges, climbing carapace) walking the Ch3 preset's oscillator at
  full output gets onto a standing robot from most placements (docs/climbing.md: 13 of 16),
  and never up the 0.36 m step on its own."""
  rc = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
  gait = climbing.OscillatorGait()
  onto = climbing.build_probe('onto', rc)
  runs = [climbing.attempt(onto, gait, s, steps=450, record=s == 0) for s in range(4)]
  assert sum(r['ok'] for r in runs) >= 3
  qpos = runs[0]['qpos']  # the recording a strip is drawn from: the climber's torso track
  assert qpos.shape == (450, onto.model.nq)
  z = qpos[:, onto.scene.index.root_qpos[onto.climber] + 2]
  assert z.max() == pytest.approx(runs[0]['z_max'], abs=0.005)  # xpos lags qpos by one substep
  alone = climbing.build_probe('alone', rc)
  assert not any(climbing.attempt(alone, gait, s, steps=450)['ok'] for s in range(2))


def test_six_stones_stand_in_three_rows_of_two_at_the_face_with_the_climber_behind():
  rc = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
  probe = climbing.build_probe('stones-6', rc)
  assert probe.stones == tuple(range(6)) and probe.climber == 6
  d = climbing.start(probe, np.random.default_rng(0))
  xy = np.array([d.qpos[probe.scene.index.root_qpos[i] : probe.scene.index.root_qpos[i] + 2] for i in range(7)])
  rows = xy[:6, 0].reshape(3, 2)
  assert np.all(probe.x_face - rows[0] < 0.35)  # the front row at the face
  assert np.all(np.diff(rows.mean(axis=1)) < -0.55) and np.all(np.diff(rows.mean(axis=1)) > -0.75)
  assert np.all(np.sign(xy[:6, 1].reshape(3, 2)) == [1, -1])  # two side by side in each row
  assert xy[6, 0] < rows[2].min() - 0.8  # the climber walks in from behind the rear row
  assert climbing.build_probe('on-stones-6', rc).climber == 6


def test_walking_stones_walk_the_gait_each_from_its_own_phase_and_standing_stones_hold():
  """In `walking-K` every stone follows the climber's gait from its own phase (the thesis's
  stones keep walking at the face, Ch3 §3.3); in `stones-K` they hold their joints at 0."""
  rc = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
  gait = climbing.OscillatorGait()
  lifts = {}
  for name in ('walking-2', 'stones-2'):
    probe = climbing.build_probe(name, rc)
    r = climbing.attempt(probe, gait, 0, steps=60, record=True)
    m, ix = probe.model, probe.scene.index
    # the front-left lift joint of each robot over the last 45 steps (past the oscillator's ramp)
    lifts[name] = np.stack([r['qpos'][15:, m.jnt_qposadr[ix.joint[i][1]]] for i in range(3)])
    assert not r['nonfinite']
  walking, standing = lifts['walking-2'], lifts['stones-2']
  assert np.abs(standing[:2]).max() < 0.1  # standing stones: servos hold 0
  assert (walking.max(axis=1) - walking.min(axis=1) > 0.3).all()  # every robot swings its legs
  # three robots, three phases: no two lift trajectories move in step
  for i, j in ((0, 1), (0, 2), (1, 2)):
    assert np.abs(walking[i] - walking[j]).max() > 0.1


def test_with_walking_stones_any_robot_on_the_step_top_counts():
  probe = climbing.build_probe('walking-2')
  assert probe.walking and not climbing.build_probe('stones-2').walking
  xf, h = probe.x_face, probe.step_height
  below = [xf - 0.5, 0.0, 0.155]
  track = np.array([[below, below, below], [below, [xf + 0.4, 0.0, h + 0.06], below]])
  assert climbing.succeeded(probe, track, np.ones((2, 3)))
  assert not climbing.succeeded(probe, track, np.array([[1, 1, 1], [1, -1, 1]]))  # upside down
  assert not climbing.succeeded(probe, track[:1], np.ones((1, 3)))


def test_the_bridge_rule_sees_a_robot_on_ones_back_and_not_a_neighbour_beside_one():
  """`bridge-K`'s trigger (`climbing.carried`): a robot lying on another's back marks the one
  below, not itself; the stones side by side at the face, plates nearly touching, mark none."""
  rc = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
  probe = climbing.build_probe('bridge-4', rc)
  assert probe.bridge and probe.walking and not climbing.build_probe('walking-4').bridge
  m, ix = probe.model, probe.scene.index
  d = climbing.start(probe, np.random.default_rng(0))
  for _ in range(30):
    mujoco.mj_step(m, d)
  assert not climbing.carried(probe, d).any()  # standing side by side, the climber behind
  a, b = ix.root_qpos[probe.climber], ix.root_qpos[0]
  d.qpos[a:a + 3] = d.qpos[b:b + 3] + [0.0, 0.0, climbing.SHELL_TOP + 0.02]
  d.qpos[a + 3:a + 7] = d.qpos[b + 3:b + 7]
  d.qvel[:] = 0.0
  for _ in range(60):
    mujoco.mj_step(m, d)
  on = climbing.carried(probe, d)
  assert on[0] and not on[probe.climber], on


def test_tally_counts_per_gait_and_leaves_non_finite_attempts_out_of_the_robot_counts():
  """`climbing.tally` (the sweep's and `feasibility`'s counts) on hand-made attempt results."""
  ok = dict(ok=True, flipped=False, nonfinite=False, on_stones=True, climbed=2, stones_flipped=1, bridge_steps=5)
  no = dict(ok=False, flipped=True, nonfinite=False, on_stones=False, climbed=0, stones_flipped=3, bridge_steps=7)
  nan = dict(ok=False, flipped=True, nonfinite=True, z_max=float('nan'))  # as attempt() returns it
  t = climbing.tally('bridge-4', [[ok, nan], [ok, ok, no]])
  assert (t['attempts'], t['succeeded'], t['flipped'], t['nonfinite'], t['best_gait_successes']) == (5, 3, 2, 1, 2)
  assert t['fraction'] == pytest.approx(0.6)
  assert (t['climber_on_stones'], t['robots_climbed'], t['stones_flipped'], t['bridge_steps']) == (3, 6, 6, 22)
  assert set(climbing.tally('onto', [[ok]])) == {'scenario', 'attempts', 'succeeded', 'flipped', 'nonfinite',
                                                 'best_gait_successes', 'fraction'}
  assert 'bridge_steps' not in climbing.tally('walking-4', [[ok]]) and 'robots_climbed' not in climbing.tally('stones-2', [[ok]])
