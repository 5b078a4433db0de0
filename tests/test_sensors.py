"""Sensor kernels against independent truth: numpy geometry, C MuJoCo mj_ray and contacts."""
from __future__ import annotations

import math

import jax
import jax.numpy as jp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from mjxswarm.sim import arenas, physics, robot, scene, sensors


# ----------------------------------------------------------------------------- helpers
def yaw_quat(heading):
  """Torso quaternion whose front (+y) points along world heading (rad, 0 = +x)."""
  yaw = heading - math.pi / 2
  return np.array([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])


def axis_quat(axis, angle):
  q = np.zeros(4)
  mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float), angle)
  return q


def qmul(a, b):
  out = np.zeros(4)
  mujoco.mju_mulQuat(out, a, b)
  return out


def pose(sc, d, i, x, y, z=robot.STAND_HEIGHT, heading=0.0, quat=None):
  a = sc.index.root_qpos[i]
  d.qpos[a:a + 3] = (x, y, z)
  d.qpos[a + 3:a + 7] = yaw_quat(heading) if quat is None else quat


def c_state(sc, poses):
  """C MjData with robot i at poses[i] = (x, y, z, heading), joints 0, after mj_forward."""
  d = mujoco.MjData(sc.model)
  for i, p in enumerate(poses):
    pose(sc, d, i, *p)
  mujoco.mj_forward(sc.model, d)
  return d


def to_mjx(sc, d):
  return mjx.put_data(sc.model, d, impl='jax')


@pytest.fixture(scope='module')
def step_scene():
  return scene.build_scene(scene.SceneConfig(arena=arenas.Step(), robots=6))


# ----------------------------------------------------------------------------- layouts
def test_layout_sizes_match_the_thesis():
  assert {k: sensors.obs_size(k) for k in sensors.LAYOUTS} == dict(ch3=56, ch4=56, ch6=56, ch5=55, ch7=68)
  for name in sensors.LAYOUTS:
    sl = sensors.layout_slices(name)
    spans = sorted(sl.values())
    assert spans[0][0] == 0 and all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    cfg = sensors.SensorConfig(name)
    assert sl['camera'][1] - sl['camera'][0] == cfg.camera.size
  assert 'ground' in sensors.layout_slices('ch5') and 'compass' not in sensors.layout_slices('ch5')
  assert sensors.default_camera('ch5').fov_deg == 360 and sensors.default_camera('ch7').radial_bins == 2


def test_bad_sensor_config_names_the_field():
  with pytest.raises(ValueError, match='SensorConfig.layout'):
    sensors.SensorConfig('ch8')
  with pytest.raises(ValueError, match='layout .ch4. needs 12'):
    sensors.SensorConfig('ch4', camera=sensors.CameraConfig(radial_bins=2))
  with pytest.raises(ValueError, match='SensorMask.ir_front'):
    sensors.SensorMask(ir_front='robot')
  with pytest.raises(ValueError, match="allowed: \\['I', 'II'"):
    sensors.ablation('X')
  with pytest.raises(ValueError, match='CameraConfig.sectors'):
    sensors.CameraConfig(sectors=5)


def test_bottom_ir_calibration():
  ir = sensors.IRConfig()
  assert 1 - 0.1 / ir.bottom_range == pytest.approx(sensors.B_IRB, abs=1e-9)


# ----------------------------------------------------------------------------- camera
def brute_camera(sc, d, leds, cam: sensors.CameraConfig, landmark=(1, 1)):
  """Scalar reference: world-frame angles of upright robots, sector edges listed explicitly."""
  n = sc.robots
  out = np.zeros((n, cam.radial_bins, cam.sectors, 2))
  fov = math.radians(cam.fov_deg)
  edges = np.linspace(-fov / 2, fov / 2, cam.sectors + 1)
  rings = np.linspace(0, cam.range, cam.radial_bins + 1)
  sources = []
  for j in range(n):
    for c in range(2):
      if leds[j, c]:
        sources.append((j, d.site_xpos[sc.index.led_site[j, c]], (1, 0) if c == 0 else (0, 1)))
  for s in sc.index.landmark_site:
    sources.append((-1, d.site_xpos[s], landmark))
  for i in range(n):
    cam_pos = d.site_xpos[sc.index.camera_site[i]]
    front = d.xmat[sc.index.torso_body[i]].reshape(3, 3)[:, 1]
    heading = math.atan2(front[1], front[0])
    for owner, pos, colours in sources:
      if owner == i:
        continue
      v = pos - cam_pos
      dist = float(np.linalg.norm(v))
      if dist > cam.range:
        continue
      b = (math.atan2(v[1], v[0]) - heading + math.pi) % (2 * math.pi) - math.pi
      k = [k for k in range(cam.sectors) if edges[k] <= b < edges[k + 1]]
      if not k:
        continue
      r = min(int(np.searchsorted(rings, dist, side='right')) - 1, cam.radial_bins - 1)
      for c in range(2):
        if colours[c]:
          out[i, r, k[0], c] = 1
  return out


@pytest.mark.parametrize('layout,arena', [('ch4', 'flat'), ('ch5', 'arena'), ('ch7', 'flat')])
def test_camera_matches_brute_force_geometry(layout, arena):
  n = 7
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.arena_config(arena), robots=n))
  cfg = sensors.SensorConfig(layout)
  s = sensors.Sensors(sc, cfg)
  cam = jax.jit(s.camera)
  rng = np.random.default_rng(1)
  seen = in_range_off = out_of_range = 0
  for trial in range(6):
    spread = 3.0 if layout == 'ch4' else 5.0
    poses = [(rng.uniform(-spread, spread) - (6 if arena == 'arena' else 0) * (trial % 2),
              rng.uniform(-spread, spread), robot.STAND_HEIGHT, rng.uniform(-math.pi, math.pi))
             for _ in range(n)]
    d = c_state(sc, poses)
    leds = rng.random((n, 2)) < 0.6
    got = np.asarray(cam(to_mjx(sc, d), jp.asarray(leds)))
    want = brute_camera(sc, d, leds, cfg.camera)
    np.testing.assert_array_equal(got, want)
    seen += int(want.sum())
    dists = np.linalg.norm(np.array([p[:2] for p in poses])[:, None] - np.array([p[:2] for p in poses])[None], axis=-1)
    out_of_range += int((dists > cfg.camera.range + 0.5).sum())
    in_range_off += int(((dists < cfg.camera.range - 0.5) & ~leds[None, :, 0]).sum())
  # the random placements exercise every case the kernel distinguishes
  assert seen > 10 and out_of_range > 5 and in_range_off > 5
  if arena == 'arena':
    assert len(sc.index.landmark_site) == 2


def test_camera_front_sectors_and_follow():
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=3))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  # r0 faces +x; r1 straight ahead 1.85 m, facing away: its rear LED is in range (1.65 m),
  # its front LED is not (2.05 m); r2 behind r0 (outside the 120 deg view)
  d = c_state(sc, [(0, 0, robot.STAND_HEIGHT, 0.0), (1.85, 0.02, robot.STAND_HEIGHT, 0.0),
                   (-1.5, 0, robot.STAND_HEIGHT, 0.0)])
  f = jax.jit(lambda dd, l: s.follow(s.camera(dd, l)))
  cam = np.asarray(jax.jit(s.camera)(to_mjx(sc, d), jp.ones((3, 2), bool)))
  # r0 sees r1's rear LED (r1 faces away) in a central sector, nothing of r2
  assert cam[0, 0, 2:4, 1].sum() == 1 and cam[0].sum() == 1
  assert bool(f(to_mjx(sc, d), jp.ones((3, 2), bool))[0])
  # LEDs off: nothing seen, follow false
  leds = np.ones((3, 2), bool)
  leds[1] = False
  assert not bool(f(to_mjx(sc, d), jp.asarray(leds))[0])
  # the same robot to the far left (bearing ~55 deg) is in sector 5, not a front sector
  d = c_state(sc, [(0, 0, robot.STAND_HEIGHT, 0.0),
                   (1.5 * math.cos(0.96), 1.5 * math.sin(0.96), robot.STAND_HEIGHT, 0.0),
                   (-1.5, 0, robot.STAND_HEIGHT, 0.0)])
  cam = np.asarray(jax.jit(s.camera)(to_mjx(sc, d), jp.ones((3, 2), bool)))
  assert cam[0, 0, 5].sum() >= 1 and cam[0, 0, 2:4].sum() == 0
  assert not bool(f(to_mjx(sc, d), jp.ones((3, 2), bool))[0])


# ----------------------------------------------------------------------------- IR
def c_ray(sc, d, pnt, vec, own):
  """C mj_ray over the colliding geoms (group 0), stepping through the robot's own geoms."""
  group = np.array([1, 0, 0, 0, 0, 0], np.uint8)
  travelled, p = 0.0, np.array(pnt, float)
  gid = np.array([-1], np.int32)
  for _ in range(20):
    dist = mujoco.mj_ray(sc.model, d, p, np.asarray(vec, float), group, 1, -1, gid)
    if gid[0] < 0:
      return math.inf, False
    if sc.index.geom_robot[gid[0]] == own:
      travelled += dist + 1e-6
      p = p + (dist + 1e-6) * np.asarray(vec)
      continue
    return travelled + dist, bool(sc.index.geom_robot[gid[0]] >= 0)
  raise AssertionError('ray stuck in own geoms')


def check_ir_against_c(sc, d, s, tol=2e-4):
  m = sc.model
  colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
  assert np.array_equal(colliding, m.geom_group == 0), 'group 0 must be exactly the colliding geoms'
  dx = to_mjx(sc, d)
  dist, is_robot = map(np.asarray, jax.jit(s.ir_hits)(dx))
  ir = np.asarray(jax.jit(s.ir)(dx))
  ranges = sensors.IRConfig().ranges
  for i in range(sc.robots):
    for k in range(5):
      site = sc.index.ir_site[i, k]
      want, want_robot = c_ray(sc, d, d.site_xpos[site], d.site_xmat[site].reshape(3, 3)[:, 2], i)
      if want >= ranges[k]:
        # beyond the sensor's range the kernel need not find the hit (terrain is searched
        # only within range); the reading is 0 either way
        assert dist[i, k] >= ranges[k] - tol, (i, k, dist[i, k], want)
        np.testing.assert_array_equal(ir[i, k], [0, 0])
        continue
      assert dist[i, k] == pytest.approx(want, abs=tol), (i, k)
      assert bool(is_robot[i, k]) == want_robot, (i, k)
      v = max(0.0, 1 - want / ranges[k])
      np.testing.assert_allclose(ir[i, k], [v, 0] if want_robot else [0, v], atol=2e-3)
  return dist, is_robot, ir


def step_poses():
  z = robot.STAND_HEIGHT
  return [(14.3, 0.0, z, 0.0),            # r0 faces the step face at x = 15
          (5.0, 1.3, z, math.pi / 2),     # r1 faces the left wall at y = 2
          (0.0, 0.0, z, 0.0),             # r2 and r3 face each other
          (0.62, 0.0, z, math.pi),
          (3.0, -1.0, 0.21 + 0.06, 0.0),  # r4 lies on r5's shell
          (3.0, -1.0, z, 0.0)]


def test_ir_matches_mj_ray_robots_walls_step_floor(step_scene):
  sc = step_scene
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  d = c_state(sc, step_poses())
  dist, is_robot, ir = check_ir_against_c(sc, d, s)
  # the scene does what it was built for
  assert dist[0, 0] < 1.0 and not is_robot[0, 0]         # step face
  assert dist[1, 0] < 1.0 and not is_robot[1, 0]         # wall
  assert dist[2, 0] < 1.0 and is_robot[2, 0]             # the robot in front
  assert is_robot[4, 2] and dist[4, 2] < 0.05            # bottom IR on a robot
  assert is_robot[5, 3] and is_robot[5, 4]               # shell IRs see the robot on top
  # the bottom IR of a standing robot: 0.10 m to the floor, reading b_IRb
  assert dist[2, 2] == pytest.approx(robot.BODY_CLEARANCE, abs=2e-3)
  assert ir[2, 2, 1] == pytest.approx(sensors.B_IRB, abs=0.01)


def test_bottom_ir_sees_the_floor_beyond_its_drawn_rectangle():
  """The floor plane collides everywhere but is drawn (and ray-tested by MuJoCo) only to
  Flat.size: a robot standing past it (Ch7 swarms walk 120 m) still reads the floor below."""
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(size=20.0), robots=2))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch7'))
  d = c_state(sc, [(5.0, 0.0, robot.STAND_HEIGHT, 0.0), (35.0, 3.0, robot.STAND_HEIGHT, 0.0)])
  dist, is_robot = map(np.asarray, jax.jit(s.ir_hits)(to_mjx(sc, d)))
  np.testing.assert_allclose(dist[:, 2], robot.BODY_CLEARANCE, atol=2e-3)  # both: 0.10 m to the floor
  assert not is_robot[:, 2].any()


@pytest.mark.parametrize('face', ['acute', 'obtuse'])
def test_ir_matches_mj_ray_on_slanted_step(face):
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Step(face=face), robots=2))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  x0 = 14.3 if face == 'acute' else 14.0
  d = c_state(sc, [(x0, 0.3, robot.STAND_HEIGHT, 0.1), (x0, -1.0, robot.STAND_HEIGHT, -0.2)])
  dist, is_robot, _ = check_ir_against_c(sc, d, s)
  assert (dist[:, :2] < 1.0).all() and not is_robot[:, :2].any()


def test_bottom_ir_on_rough_terrain_equals_the_height_function():
  terrain = arenas.Terrain(delta_h=0.3, omega=1.0, region=(-4.0, 4.0, -4.0, 4.0))
  n = 6
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Rough(terrain=terrain), robots=n))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  rng = np.random.default_rng(3)
  heights = terrain.block_heights()
  x0, _, y0, _ = terrain.extent()
  # robots over block centres (flat tops: the analytic block height) at random heights
  bi, bj = rng.integers(1, heights.shape[0] - 1, n), rng.integers(1, heights.shape[1] - 1, n)
  xs = x0 + (bj + 0.5) * terrain.block + rng.uniform(-0.1, 0.1, n)
  ys = y0 + (bi + 0.5) * terrain.block + rng.uniform(-0.1, 0.1, n)
  gap = rng.uniform(0.03, 0.19, n)
  zs = heights[bi, bj] + gap + 0.055  # torso centre; the bottom IR site is 0.055 below it
  d = c_state(sc, [(xs[k], ys[k], zs[k], rng.uniform(-3, 3)) for k in range(n)])
  dist, is_robot = map(np.asarray, jax.jit(s.ir_hits)(to_mjx(sc, d)))
  np.testing.assert_allclose(dist[:, 2], gap, atol=1e-3)
  assert not is_robot[:, 2].any()
  ir = np.asarray(jax.jit(s.ir)(to_mjx(sc, d)))
  np.testing.assert_allclose(ir[:, 2, 1], np.clip(1 - gap / sensors.IRConfig().bottom_range, 0, 1), atol=5e-3)
  # anywhere (ramps included), tilted rays too: the terrain hit equals C mj_ray on the hfield
  xs, ys = rng.uniform(x0 + 0.5, -x0 - 0.5, n), rng.uniform(y0 + 0.5, -y0 - 0.5, n)
  tilt = [qmul(yaw_quat(rng.uniform(-3, 3)), axis_quat([1, 0, 0], rng.uniform(-0.3, 0.3))) for _ in range(n)]
  d = mujoco.MjData(sc.model)
  for k in range(n):
    h = float(sensors.surface_height(sensors.hfield_surface(terrain), xs[k], ys[k]))
    pose(sc, d, k, xs[k], ys[k], h + 0.2, quat=tilt[k])
  mujoco.mj_forward(sc.model, d)
  check_ir_against_c(sc, d, s, tol=1e-3)


def test_surface_height_equals_mj_ray_on_the_hfield():
  terrain = arenas.Terrain(delta_h=0.45, omega=1.5, region=(-3.0, 3.0, -2.0, 2.0))
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Rough(terrain=terrain), robots=1))
  d = mujoco.MjData(sc.model)
  pose(sc, d, 0, 50.0, 50.0)  # the robot out of the way
  mujoco.mj_forward(sc.model, d)
  surface = sensors.hfield_surface(terrain)
  rng = np.random.default_rng(0)
  gid = np.array([-1], np.int32)
  for _ in range(100):
    x, y = rng.uniform(-2.99, 2.99), rng.uniform(-1.99, 1.99)
    dist = mujoco.mj_ray(sc.model, d, np.array([x, y, 3.0]), np.array([0, 0, -1.0]), None, 1, -1, gid)
    assert float(sensors.surface_height(surface, x, y)) == pytest.approx(3.0 - dist, abs=1e-5)


# ----------------------------------------------------------------------------- touch
def test_touch_equals_c_mujoco_contacts():
  from mjxswarm.evo import controllers
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=2))
  env = physics.Env(sc, physics.PhysicsConfig(impl='jax'))
  m = env.mj_model
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  d = c_state(sc, [(0, 0, robot.STAND_HEIGHT + 0.003, 0.0), (2, 0, robot.STAND_HEIGHT + 0.003, 1.0)])
  gait = controllers.OscillatorConfig(freq=2.0, swing=0.55, lift=0.3, ramp_steps=0)
  fwd = jax.jit(lambda dx: s.touch(mjx.forward(env.model, dx)))
  agree = checked = 0
  patterns = set()
  for t in range(90):
    target = np.asarray(controllers.oscillator_angles(gait, t + 1))
    cur = d.qpos[sc.index.joint_qpos[0]]
    cmd = np.clip((target - cur) / physics.CONTROL_DT / 10.0, -1, 1)
    d.ctrl[:] = np.tile(cmd, 2) * 10.0
    for _ in range(env.config.substeps):
      mujoco.mj_step(m, d)
    if t % 6:
      continue
    mujoco.mj_forward(m, d)
    touch = np.asarray(fwd(mjx.put_data(m, d, impl='jax')))
    for i in range(2):
      for f, g in enumerate(sc.index.foot_geom[i]):
        depth = [d.contact.dist[c] for c in range(d.ncon) if g in (d.contact.geom1[c], d.contact.geom2[c])]
        if depth and min(depth) < -1e-4:
          want = 1
        elif not depth or min(depth) > 1e-4:
          want = 0
        else:
          continue  # grazing contact: the two collision codes may differ by round-off
        checked += 1
        agree += int(touch[i, f] == want)
      patterns.add(tuple(touch[0]))
  assert checked > 100 and agree == checked
  assert len(patterns) >= 3  # feet lift and land: the sensor really changes


# ----------------------------------------------------------------------------- proprioception
def test_roll_pitch_compass_for_known_rotations():
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=4))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  psi, theta, phi = 0.7, 0.25, -0.4
  quats = [yaw_quat(psi),
           qmul(yaw_quat(psi), axis_quat([1, 0, 0], theta)),  # nose up by theta
           qmul(yaw_quat(psi), axis_quat([0, 1, 0], phi)),    # about the front axis by phi
           yaw_quat(-2.5)]
  d = mujoco.MjData(sc.model)
  for i, q in enumerate(quats):
    pose(sc, d, i, 2.0 * i, 0, 1.0, quat=q)
  mujoco.mj_forward(sc.model, d)
  dx = to_mjx(sc, d)
  rp = np.asarray(jax.jit(s.roll_pitch)(dx))
  comp = np.asarray(jax.jit(s.compass)(dx))
  np.testing.assert_allclose(rp, [[0, 0], [0, theta], [phi, 0], [0, 0]], atol=1e-5)
  np.testing.assert_allclose(comp[[0, 1, 3]], [[math.sin(psi), math.cos(psi)]] * 2
                             + [[math.sin(-2.5), math.cos(-2.5)]], atol=1e-5)
  # right side down for phi > 0: with phi < 0 the right side is up
  right = d.xmat[sc.index.torso_body[2]].reshape(3, 3)[:, 0]
  assert right[2] > 0


def test_joint_normalisation():
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  d = mujoco.MjData(sc.model)
  rng_ = sc.config.robot.ranges
  d.qpos[sc.index.joint_qpos[0]] = [rng_[k, k % 2] for k in range(12)]  # lo, hi, lo, ...
  d.qvel[sc.index.joint_dof[0]] = np.linspace(-20, 20, 12)
  mujoco.mj_forward(sc.model, d)
  angle, vel = map(np.asarray, jax.jit(s.joints)(to_mjx(sc, d)))
  np.testing.assert_allclose(angle[0], [-1, 1] * 6, atol=1e-5)
  np.testing.assert_allclose(vel[0], np.clip(np.linspace(-2, 2, 12), -1, 1), atol=1e-5)


def test_ground_sensor_in_target_areas():
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.TargetArena(), robots=4))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch5'))
  d = c_state(sc, [(-6.0, 1.0, robot.STAND_HEIGHT, 0.0), (6.0, -1.4, robot.STAND_HEIGHT, 0.0),
                   (0.0, 0.0, robot.STAND_HEIGHT, 0.0), (-6.0, 1.6, robot.STAND_HEIGHT, 0.0)])
  dx = to_mjx(sc, d)
  np.testing.assert_array_equal(np.asarray(jax.jit(s.target)(dx)), [0, 1, -1, -1])
  np.testing.assert_array_equal(np.asarray(jax.jit(s.ground)(dx)), [1, 1, 0, 0])


# ----------------------------------------------------------------------------- masks
def test_every_ablation_zeroes_exactly_its_inputs(step_scene):
  sc = step_scene
  d = c_state(sc, step_poses())
  dx = to_mjx(sc, d)
  leds = jp.ones((sc.robots, 2), bool)
  obs = {}
  for setting in sensors.ABLATIONS:
    s = sensors.Sensors(sc, sensors.SensorConfig('ch4', mask=sensors.ablation(setting, split_x=2.0)))
    obs[setting] = np.asarray(jax.jit(lambda dd: s.assemble(s.readings(dd, leds)))(dx))
  base = obs['I']
  sl = sensors.layout_slices('ch4')
  cam = np.arange(*sl['camera'])
  ir0 = sl['ir'][0]
  col = lambda rays, ch: [ir0 + 2 * r + c for r in rays for c in ch]
  zeroed = {
      'II': cam, 'III': col((0, 1), (1,)), 'IV': col((0, 1), (0,)),
      'V': col((2,), (1,)), 'VI': col((2,), (0,)), 'VII': col((3, 4), (1,)), 'VIII': col((3, 4), (0,)),
      'IX': np.concatenate([cam, np.arange(*sl['ir'])]),
  }
  for setting, cols in zeroed.items():
    other = np.setdiff1d(np.arange(base.shape[1]), cols)
    assert (obs[setting][:, cols] == 0).all(), setting
    np.testing.assert_array_equal(obs[setting][:, other], base[:, other], err_msg=setting)
  # the unmasked scene reads something in the masked inputs, so the check above can fail
  for setting in ('II', 'III', 'IV', 'V', 'VI', 'VIII'):
    assert base[:, zeroed[setting]].any(), setting
  # alpha / beta: camera off for robots with x < 2 / x >= 2 (robots at x 0, 0.62 vs 3+)
  x = np.array([p[0] for p in step_poses()])
  for setting, off in (('alpha', x < 2.0), ('beta', x >= 2.0)):
    assert (obs[setting][off][:, cam] == 0).all()
    np.testing.assert_array_equal(obs[setting][~off], base[~off])
    np.testing.assert_array_equal(obs[setting][off][:, sl['ir'][0]:], base[off][:, sl['ir'][0]:])
  assert base[x < 2.0][:, cam].any() and base[x >= 2.0][:, cam].any()


# ----------------------------------------------------------------------------- batching
def test_observe_vmaps_over_scenes_and_matches_layout():
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Corridor(), robots=3))
  env = physics.Env(sc, physics.PhysicsConfig(impl='jax'))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch7'))
  keys = jax.random.split(jax.random.key(0), 2)
  states = jax.jit(jax.vmap(env.reset))(keys)
  obs, parts = jax.jit(jax.vmap(s.observe))(states)
  assert obs.shape == (2, 3, 68)
  for b in range(2):
    one = jax.tree.map(lambda x: x[b], states)
    o1, _ = jax.jit(s.observe)(one)
    np.testing.assert_allclose(np.asarray(obs[b]), np.asarray(o1), atol=1e-6)
  sl = sensors.layout_slices('ch7')
  np.testing.assert_array_equal(np.asarray(obs[..., slice(*sl['compass'])]), np.asarray(parts['compass']))
  assert np.isfinite(np.asarray(obs)).all()


# ----------------------------------------------------------------------------- warp backend
@pytest.mark.warp
@pytest.mark.skipif(not physics.warp_available(), reason='warp-lang not installed')
def test_sensors_read_warp_data_like_jax_data():
  """The kernels read Warp Data: after Warp physics, every input except touch equals the
  same kernels on JAX-backend Data of the same qpos; touch agrees with C MuJoCo contacts."""
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Corridor(), robots=2))
  env = physics.Env(sc, physics.PhysicsConfig(impl='warp'))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  state = jax.jit(env.reset)(jax.random.key(2))
  step = jax.jit(env.step)
  for _ in range(20):  # settle onto the feet
    state = step(state, jp.zeros((2, 14)).at[:, 12:].set(1.0))
  obs, parts = jax.jit(s.observe)(state)
  obs = np.asarray(obs)
  d = mujoco.MjData(env.mj_model)
  d.qpos[:] = np.asarray(state.data.qpos)
  d.qvel[:] = np.asarray(state.data.qvel)
  mujoco.mj_forward(env.mj_model, d)
  ref, _ = jax.jit(s.observe)(state.replace(data=mjx.put_data(env.mj_model, d, impl='jax')))
  ref = np.asarray(ref)
  sl = sensors.layout_slices('ch4')
  other = np.setdiff1d(np.arange(obs.shape[1]), np.arange(*sl['touch']))
  # Warp's kinematic fields lag qpos by the last substep; compare loosely, then exactly touch
  np.testing.assert_allclose(obs[:, other], ref[:, other], atol=0.03)
  assert np.asarray(parts['ir_bottom']) == pytest.approx(sensors.B_IRB, abs=0.05)
  # sensors.ir_input names that reading's place in the observation: the floor is 'other'
  np.testing.assert_array_equal(obs[:, sensors.ir_input('ch4')], np.asarray(parts['ir_bottom']))
  assert np.all(obs[:, sensors.ir_input('ch4', channel='robot')] == 0)
  with pytest.raises(ValueError, match='site'):
    sensors.ir_input('ch4', site='ir_top')
  touch = obs[:, slice(*sl['touch'])]
  for i in range(2):
    for f, g in enumerate(sc.index.foot_geom[i]):
      depth = [d.contact.dist[c] for c in range(d.ncon) if g in (d.contact.geom1[c], d.contact.geom2[c])]
      if depth and min(depth) < -1e-4:
        assert touch[i, f] == 1
  assert touch.sum() >= 10  # a standing robot rests on (nearly) all its feet
