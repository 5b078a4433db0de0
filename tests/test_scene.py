"""Scene building: arenas, the index table, step geometry, robot variants, validation.

Only C MuJoCo here (no MJX compile), so the whole module runs in a few seconds.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjxswarm import arenas, physics, robot, scene

ARENA_NAMES = ('flat', 'corridor', 'step', 'rough', 'arena')
PER_ROBOT_SHAPES = {  # IndexTable field -> per-robot shape
    'torso_body': (), 'root_qpos': (), 'root_dof': (), 'camera_site': (),
    'joint': (12,), 'joint_qpos': (12,), 'joint_dof': (12,), 'actuator': (12,), 'act': (12,),
    'joint_range': (12, 2), 'foot_geom': (6,), 'body_geom': (3,), 'touch_site': (6,),
    'led_site': (2,), 'ir_site': (5,),
}


def _build(arena='flat', robots=1, **kw):
  cfg = arena if isinstance(arena, arenas.ArenaConfig.__args__) else arenas.arena_config(arena)
  return scene.build_scene(scene.SceneConfig(arena=cfg, robots=robots, **kw))


def _name(m, obj, i):
  return mujoco.mj_id2name(m, obj, int(i))


def _ray(m, d, start, direction, geomgroup=None):
  """(distance, geom id) of the first geom hit (C MuJoCo mj_ray, static geoms included)."""
  gid = np.zeros(1, np.int32)
  dist = mujoco.mj_ray(m, d, np.asarray(start, float), np.asarray(direction, float), geomgroup,
                       1, -1, gid)
  return dist, int(gid[0])


@pytest.fixture(scope='module')
def robot_alone():
  return robot.robot_spec().compile()


# ----------------------------------------------------------------------------- arenas
@pytest.mark.parametrize('n', [1, 3])
@pytest.mark.parametrize('name', ARENA_NAMES)
def test_arena_compiles_with_index_table(name, n, robot_alone):
  s = _build(name, n)
  m, ix = s.model, s.index
  assert s.robots == n and s.info['arena'] == name
  assert m.nu == 12 * n and m.na == 12 * n
  assert m.nq == 7 * n + 12 * n and m.nv == 6 * n + 12 * n

  for field, shape in PER_ROBOT_SHAPES.items():
    arr = getattr(ix, field)
    assert arr.shape == (n,) + shape, field
    if field != 'joint_range':
      assert len(np.unique(arr)) == arr.size, f'{field} ids are not distinct: {arr}'
  assert ix.geom_robot.shape == (m.ngeom,)

  for i in range(n):
    p = f'r{i}/'
    assert _name(m, mujoco.mjtObj.mjOBJ_BODY, ix.torso_body[i]) == p + 'torso'
    root = m.body_jntadr[ix.torso_body[i]]
    assert m.jnt_type[root] == mujoco.mjtJoint.mjJNT_FREE
    assert ix.root_qpos[i] == m.jnt_qposadr[root] and ix.root_dof[i] == m.jnt_dofadr[root]
    assert [_name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in ix.joint[i]] == [p + j for j in robot.JOINTS]
    np.testing.assert_array_equal(ix.joint_qpos[i], m.jnt_qposadr[ix.joint[i]])
    np.testing.assert_array_equal(ix.joint_dof[i], m.jnt_dofadr[ix.joint[i]])
    np.testing.assert_allclose(ix.joint_range[i], m.jnt_range[ix.joint[i]], atol=1e-6)
    # each actuator drives the joint of the same slot, and its activation address is its own
    np.testing.assert_array_equal(m.actuator_trnid[ix.actuator[i], 0], ix.joint[i])
    np.testing.assert_array_equal(ix.act[i], m.actuator_actadr[ix.actuator[i]])
    assert [_name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in ix.foot_geom[i]] == [p + f for f in robot.FEET]
    assert [_name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in ix.body_geom[i]] == [p + g for g in robot.BODY_GEOMS]
    assert [_name(m, mujoco.mjtObj.mjOBJ_SITE, k) for k in ix.touch_site[i]] == [p + t for t in robot.TOUCH_SITES]
    assert [_name(m, mujoco.mjtObj.mjOBJ_SITE, k) for k in ix.led_site[i]] == [p + t for t in robot.LED_SITES]
    assert [_name(m, mujoco.mjtObj.mjOBJ_SITE, k) for k in ix.ir_site[i]] == [p + t for t in robot.IR_SITES]
    assert _name(m, mujoco.mjtObj.mjOBJ_SITE, ix.camera_site[i]) == p + 'camera'

  # geom_robot: every robot's geoms map to that robot (by name and through the id tables),
  # each robot owns exactly the geoms of one hexapod, everything else is the world (-1)
  np.testing.assert_array_equal(ix.geom_robot[ix.foot_geom], np.repeat(np.arange(n), 6).reshape(n, 6))
  np.testing.assert_array_equal(ix.geom_robot[ix.body_geom], np.repeat(np.arange(n), 3).reshape(n, 3))
  for g in range(m.ngeom):
    # owner by name: named geoms carry the r<i>/ prefix, unnamed ones (leg visuals) their body's
    gname = _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or _name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
    owner = int(gname[1:gname.index('/')]) if gname.startswith('r') and '/' in gname else -1
    assert ix.geom_robot[g] == owner, (g, gname)
    assert (m.geom_bodyid[g] == 0) == (owner == -1), (g, gname)  # world geoms are static
  for i in range(n):
    assert (ix.geom_robot == i).sum() == robot_alone.ngeom
  # landmarks only in the target arena
  assert len(ix.landmark_site) == (2 if name == 'arena' else 0)
  for k in ix.landmark_site:
    assert _name(m, mujoco.mjtObj.mjOBJ_SITE, k).startswith('landmark_')

  facts = s.facts()
  assert facts['robots'] == n and facts['arena'] == name and facts['nq'] == m.nq
  assert facts['contact_budget']['contacts'] == 12 * n + 8


def test_start_frames_match_start_slots():
  """The compiled model's default qpos puts robots at the start slots, facing +x, standing."""
  s = _build('flat', 3)
  slots = scene.start_slots(s.config)
  for i in range(3):
    q = s.model.qpos0[s.index.root_qpos[i]:s.index.root_qpos[i] + 7]
    np.testing.assert_allclose(q[:2], slots[i], atol=1e-9)
    assert q[2] == pytest.approx(robot.STAND_HEIGHT + 0.005)
    assert float(physics.heading_of(np.asarray(q[3:]))) == pytest.approx(0.0, abs=1e-6)


def test_robot_geometry_matches_documented_heights():
  """Standing with joints at 0: torso 0.155 m high, underside 0.10 m, shell top ~0.21 m."""
  s = _build('flat', 1)
  m, ix = s.model, s.index
  d = mujoco.MjData(m)
  d.qpos[ix.root_qpos[0] + 2] = robot.STAND_HEIGHT
  mujoco.mj_forward(m, d)
  feet_bottom = d.geom_xpos[ix.foot_geom[0], 2] - m.geom_size[ix.foot_geom[0], 0]
  np.testing.assert_allclose(feet_bottom, 0.0, atol=1e-9)
  shells = ix.body_geom[0][:2]
  shell_bottom = d.geom_xpos[shells, 2] - m.geom_size[shells, 0]
  shell_top = d.geom_xpos[shells, 2] + m.geom_size[shells, 0]
  np.testing.assert_allclose(shell_bottom, robot.BODY_CLEARANCE, atol=1e-9)
  np.testing.assert_allclose(shell_top, 0.21, atol=1e-9)
  # a ray straight down from above hits the shell top
  dist, g = _ray(m, d, [0.0, 0.0, 1.0], [0, 0, -1])
  assert g in shells and 1.0 - dist == pytest.approx(0.21 - (0.055 - math.sqrt(0.055**2 - 0.04**2)), abs=1e-6)


def test_corridor_walls_inner_faces():
  cfg = arenas.arena_config('corridor')
  s = _build(cfg, 1)
  m = s.model
  d = mujoco.MjData(m)
  mujoco.mj_forward(m, d)
  for sign, wall in ((1, 'wall_left'), (-1, 'wall_right')):
    dist, g = _ray(m, d, [20.0, 0.0, 0.25], [0, sign, 0], np.array([1, 0, 0, 0, 0, 0], np.uint8))
    assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == wall
    assert dist == pytest.approx(0.5 * cfg.width, abs=1e-9)
    # above the wall the ray passes
    dist, _ = _ray(m, d, [20.0, 0.0, cfg.wall_height + 0.01], [0, sign, 0])
    assert dist == -1


# ------------------------------------------------------------------------------- step
@pytest.mark.parametrize('face', ['vertical', 'acute', 'obtuse'])
@pytest.mark.parametrize('height', [0.36, 0.45, 0.54])
def test_step_variants_geometry(height, face):
  cfg = arenas.arena_config('step', height=height, face=face)
  s = _build(cfg, 1)
  m = s.model
  d = mujoco.MjData(m)
  mujoco.mj_forward(m, d)
  step = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'step')
  assert step >= 0 and m.geom_contype[step] == 1
  assert s.info['step_height'] == height and s.info['x_face'] == cfg.x_face
  assert s.info['replace_x'] == pytest.approx(cfg.x_face - cfg.replace_back)
  # the top: straight down from above, anywhere on the step, hits the step at z = height
  for x in (cfg.x_face + 0.05, 0.5 * (cfg.x_face + cfg.x_end), cfg.x_end - 0.05):
    for y in (-0.5 * cfg.width + 0.05, 0.0, 0.5 * cfg.width - 0.05):
      dist, g = _ray(m, d, [x, y, 2.0], [0, 0, -1])
      assert g == step and 2.0 - dist == pytest.approx(height, abs=1e-6), (x, y)
  # the face: a horizontal ray towards +x at height z hits it at x_face -/+ (h - z)/tan(angle)
  run = height / math.tan(math.radians(cfg.face_angle))
  sign = {'vertical': 0.0, 'acute': 1.0, 'obtuse': -1.0}[face]
  for z in (0.25 * height, 0.5 * height, 0.9 * height):
    dist, g = _ray(m, d, [cfg.x_face - 3.0, 0.3, z], [1, 0, 0])
    expected = cfg.x_face + sign * run * (1.0 - z / height)
    assert g == step and cfg.x_face - 3.0 + dist == pytest.approx(expected, abs=1e-6), z
  if face == 'acute':  # mid-height, explicitly as in the thesis figure
    dist, _ = _ray(m, d, [10.0, 0.0, 0.5 * height], [1, 0, 0])
    assert 10.0 + dist == pytest.approx(cfg.x_face + 0.5 * height / math.tan(math.radians(cfg.face_angle)), abs=1e-6)
    # the top overhangs: just past x_face, straight down, we hit the top
    dist, g = _ray(m, d, [cfg.x_face + 0.5 * run, 0.0, 2.0], [0, 0, -1])
    assert g == step and 2.0 - dist == pytest.approx(height, abs=1e-6)
  elif face == 'obtuse':
    # in front of x_face the face leans back like a ramp: a downward ray hits the slope
    x = cfg.x_face - 0.5 * run
    dist, g = _ray(m, d, [x, 0.0, 2.0], [0, 0, -1])
    assert g == step and 2.0 - dist == pytest.approx(0.5 * height, abs=1e-6)
  else:
    dist, g = _ray(m, d, [cfg.x_face - 0.01, 0.0, 2.0], [0, 0, -1])
    assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == 'floor' and 2.0 - dist == pytest.approx(0.0, abs=1e-9)


# ----------------------------------------------------------------------- robot variants
@pytest.mark.parametrize('joint_range', ['narrow', 'wide'])
def test_robot_joint_range_variant(joint_range):
  s = _build('flat', 2, robot=robot.RobotConfig(joint_range=joint_range))
  m, ix = s.model, s.index
  s_lo, s_hi, l_lo, l_hi = robot.JOINT_RANGES[joint_range]
  expected = np.array([[s_lo, s_hi], [l_lo, l_hi]] * 6)
  for i in range(2):
    np.testing.assert_allclose(m.jnt_range[ix.joint[i]], expected, atol=1e-9)
    np.testing.assert_allclose(m.actuator_actrange[ix.actuator[i]], expected, atol=1e-9)
    assert m.jnt_limited[ix.joint[i]].all() and m.actuator_actlimited[ix.actuator[i]].all()
  assert s.facts()['joint_range'] == joint_range


def test_robot_servo_parameters_apply():
  cfg = robot.RobotConfig(max_joint_speed=4.0, servo_kp=25.0, max_torque=3.0)
  s = _build('flat', 1, robot=cfg)
  m, a = s.model, s.index.actuator[0]
  np.testing.assert_allclose(m.actuator_ctrlrange[a], [[-4.0, 4.0]] * 12)
  np.testing.assert_allclose(m.actuator_forcerange[a], [[-3.0, 3.0]] * 12)
  np.testing.assert_allclose(m.actuator_gainprm[a, 0], 25.0)
  np.testing.assert_allclose(m.actuator_biasprm[a, 1], -25.0)
  assert m.actuator_forcelimited[a].all()


@pytest.mark.parametrize('shell,radius,top', [('normal', 0.055, 0.21), ('thick', 0.07, 0.24)])
def test_robot_shell_variant(shell, radius, top):
  s = _build('flat', 2, robot=robot.RobotConfig(shell=shell))
  m, ix = s.model, s.index
  for i in range(2):
    shells = ix.body_geom[i][:2]
    np.testing.assert_allclose(m.geom_size[shells, 0], radius, atol=1e-12)
    np.testing.assert_allclose(m.geom_size[shells, 1], 0.2, atol=1e-12)  # half length kept
    z = m.geom_pos[shells, 2]
    # the underside stays at the normal clearance; the top rises by 3 cm for `thick`
    np.testing.assert_allclose(robot.STAND_HEIGHT + z - radius, robot.BODY_CLEARANCE, atol=1e-9)
    np.testing.assert_allclose(robot.STAND_HEIGHT + z + radius, top, atol=1e-9)
  assert s.facts()['shell'] == shell


# --------------------------------------------------------------------------- validation
BAD_CONFIGS = [
    (lambda: scene.SceneConfig(robots=0), 'SceneConfig.robots'),
    (lambda: scene.SceneConfig(robots=2.0), 'SceneConfig.robots'),
    (lambda: scene.SceneConfig(arena='flat'), 'SceneConfig.arena'),
    (lambda: robot.RobotConfig(joint_range='x'), 'RobotConfig.joint_range'),
    (lambda: robot.RobotConfig(shell='x'), 'RobotConfig.shell'),
    (lambda: robot.RobotConfig(max_torque=0.0), 'RobotConfig.max_torque'),
    (lambda: robot.RobotConfig(servo_kp=-1.0), 'RobotConfig.servo_kp'),
    (lambda: physics.PhysicsConfig(solver='foo'), 'PhysicsConfig.solver'),
    (lambda: physics.PhysicsConfig(impl='cuda'), 'PhysicsConfig.impl'),
    (lambda: physics.PhysicsConfig(cone='round'), 'PhysicsConfig.cone'),
    (lambda: physics.PhysicsConfig(substeps=0), 'PhysicsConfig.substeps'),
    (lambda: physics.PhysicsConfig(iterations=0), 'PhysicsConfig.iterations'),
    (lambda: arenas.arena_config('nope'), "arena='nope'"),
    (lambda: arenas.Step(face='x'), 'Step.face'),
    (lambda: arenas.arena_config('step', height=-0.1), 'Step.height'),
    (lambda: arenas.arena_config('step', face_angle=90.0), 'Step.face_angle'),
    (lambda: arenas.arena_config('step', x_step=14.0), 'x_step'),
    (lambda: arenas.Terrain(delta_h=-0.1), 'Terrain.delta_h'),
    (lambda: arenas.Terrain(region=(1.0, 0.0, 0.0, 1.0)), 'Terrain.region'),
    (lambda: arenas.Terrain(samples_per_block=1), 'Terrain.samples_per_block'),
    (lambda: scene.Placement(spacing=0.5), 'Placement.spacing'),
    (lambda: scene.Placement(layout='circle'), 'Placement.layout'),
    (lambda: scene.Placement(jitter=0.2), 'Placement.jitter'),
    (lambda: scene.Placement(heading_spread=4.0), 'Placement.heading_spread'),
    (lambda: scene.ContactBudget(contacts=0), 'ContactBudget.contacts'),
    (lambda: scene.ContactBudget(constraints=1.5), 'ContactBudget.constraints'),
]


@pytest.fixture
def no_compile(monkeypatch):
  """Makes any MuJoCo compile or MJX model transfer fail loudly."""
  def boom(*args, **kwargs):
    raise AssertionError('compiled a model while validating a config')
  monkeypatch.setattr(mujoco.MjSpec, 'compile', boom)
  monkeypatch.setattr(mujoco.MjSpec, 'from_file', boom)
  monkeypatch.setattr(physics.mjx, 'put_model', boom)


@pytest.mark.parametrize('make,field', BAD_CONFIGS, ids=[f for _, f in BAD_CONFIGS])
def test_bad_config_raises_before_compiling(make, field, no_compile):
  with pytest.raises(ValueError, match=None) as err:
    make()
  assert field in str(err.value), str(err.value)


def test_no_compile_guard_is_effective(no_compile):
  """The guard above really intercepts compilation (so the validation test means something)."""
  with pytest.raises(AssertionError, match='compiled'):
    scene.build_scene(scene.SceneConfig())


def test_replace_robots_needs_step_arena():
  s = _build('flat', 1)
  env = physics.Env(s, physics.PhysicsConfig(impl='jax'))
  with pytest.raises(ValueError, match='step arena'):
    env.replace_robots(None, None)


def test_env_does_not_modify_scene_model():
  s = _build('flat', 1)
  dt = s.model.opt.timestep
  env = physics.Env(s, physics.PhysicsConfig(impl='jax', substeps=4, solver='cg', iterations=3))
  assert s.model.opt.timestep == dt
  assert env.mj_model.opt.timestep == pytest.approx(physics.CONTROL_DT / 4)
  assert env.mj_model.opt.solver == mujoco.mjtSolver.mjSOL_CG and env.mj_model.opt.iterations == 3
  assert float(env.model.opt.timestep) == pytest.approx(physics.CONTROL_DT / 4)


# ----------------------------------------------------------------------------- terrain
TERRAINS = {
    'default': arenas.Terrain(),
    'ch5': arenas.ROUGH_REGIONS['ch5'],
    # a small patch whose lowest block is well above 0 (sin never reaches -1 there)
    'offset': arenas.Terrain(delta_h=0.2, omega=1.0, region=(0.0, 3.0, -1.0, 2.0)),
}


@pytest.mark.parametrize('name', ['default', 'ch5', 'ch7'])
def test_terrain_samples_span_0_to_delta_h(name):
  t = TERRAINS.get(name) or arenas.ROUGH_REGIONS[name]
  h = t.samples()
  nrow, ncol = t.shape
  assert h.shape == (nrow, ncol)
  assert h.min() >= 0.0 and h.max() <= t.delta_h
  # over several periods of the sine the blocks come close to both ends of [0, delta_h]
  assert h.min() < 0.01 * t.delta_h and h.max() > 0.99 * t.delta_h
  # flat block tops: each k x k tile is one value, the formula at the block centre
  k = t.samples_per_block
  x0, x1, y0, y1 = t.extent()
  assert (x1 - x0) / t.block == ncol // k and (y1 - y0) / t.block == nrow // k
  tiles = h.reshape(nrow // k, k, ncol // k, k)
  assert (tiles == tiles[:, :1, :, :1]).all()
  i, j = nrow // k // 3, ncol // k // 2
  xc, yc = x0 + (j + 0.5) * t.block, y0 + (i + 0.5) * t.block
  assert tiles[i, 0, j, 0] == pytest.approx(
      t.delta_h / 4 * (2 + math.sin(t.omega * xc) + math.sin(t.omega * yc)), abs=1e-12)


def _terrain_scene(t):
  return _build(arenas.Rough(terrain=t), 1)


@pytest.mark.parametrize('name', ['default', 'offset'])
def test_compiled_hfield_reproduces_samples(name):
  t = TERRAINS[name]
  m = _terrain_scene(t).model
  hid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, 'terrain')
  nrow, ncol = m.hfield_nrow[hid], m.hfield_ncol[hid]
  assert (nrow, ncol) == t.shape
  field = m.hfield_data[m.hfield_adr[hid]:m.hfield_adr[hid] + nrow * ncol].reshape(nrow, ncol)
  geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'terrain')
  heights = m.geom_pos[geom, 2] + field * m.hfield_size[hid, 2]
  np.testing.assert_allclose(heights, t.samples(), atol=1e-5)


@pytest.mark.parametrize('name', ['default', 'offset'])
def test_hfield_block_tops_by_ray(name):
  """Rays straight down onto every block centre hit the terrain at the block's height."""
  t = TERRAINS[name]
  s = _terrain_scene(t)
  m = s.model
  d = mujoco.MjData(m)
  d.qpos[s.index.root_qpos[0]] = 1000.0  # the robot out of the rays' way
  mujoco.mj_forward(m, d)
  geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'terrain')
  x0, _, y0, _ = t.extent()
  bh = t.block_heights()
  err = []
  for i in range(0, bh.shape[0], 3):
    for j in range(0, bh.shape[1], 3):
      x, y = x0 + (j + 0.5) * t.block, y0 + (i + 0.5) * t.block
      dist, g = _ray(m, d, [x, y, 1.0], [0, 0, -1])
      assert g == geom
      err.append(1.0 - dist - bh[i, j])
  # tolerance 2e-4 m: the default terrain's lowest block is 7e-5 m above 0 (see the bug above)
  assert np.abs(err).max() < 2e-4
