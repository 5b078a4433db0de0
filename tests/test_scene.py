"""Scene building: arenas, the index table, step geometry, robot variants, validation.

Only C MuJoCo here (no MJX compile), so the whole module runs in a few seconds.
"""
from __future__ import annotations

import math
import types

import mujoco
import numpy as np
import pytest

from mjxswarm.sim import arenas, physics, robot, scene
from simtools import collision_extent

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
    assert float(robot.heading_of(np.asarray(q[3:]))) == pytest.approx(0.0, abs=1e-6)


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


# ---------------------------------------------------------------------- closed arenas
CLOSED_CORRIDORS = {
    'corridor': arenas.Corridor(),
    'step-0.36': arenas.Step(height=0.36),
    'step-0.45': arenas.Step(height=0.45),
    'step-0.54': arenas.Step(height=0.54),
    'step-0.54-obtuse': arenas.Step(height=0.54, face='obtuse'),
}
CORRIDOR_WALLS = ('wall_back', 'wall_front', 'wall_left', 'wall_right')
ARENA_WALLS = ('wall_north', 'wall_south', 'wall_east', 'wall_west')
NO_DECOR = np.array([1, 1, 1, 0, 1, 1], np.uint8)  # rays skip decor (group 3), as the IR rays do


def _static(cfg):
  """(scene, model, data) of ``cfg``, its one robot moved far outside, out of the rays' way."""
  s = _build(cfg, 1)
  m = s.model
  d = mujoco.MjData(m)
  d.qpos[s.index.root_qpos[0]:s.index.root_qpos[0] + 2] = 1000.0
  mujoco.mj_forward(m, d)
  return s, m, d


def _heights(lo, top):
  """Heights from just above ``lo`` up to just under the wall top ``top``."""
  return list(np.linspace(lo + 0.02, top - 0.01, 6)) + [top - 0.002]


def _fan(k=24):
  a = 2 * np.pi * np.arange(k) / k
  return np.stack([np.cos(a), np.sin(a), np.zeros(k)], 1)


def _assert_closed(m, d, points, box, allowed):
  """Every horizontal ray from ``points`` (a fan, and one at each inner corner of ``box``)
  hits a geom of ``allowed`` no farther out than ``box`` = (x0, x1, y0, y1), the walls'
  inner faces."""
  x0, x1, y0, y1 = box
  corners = [(x, y) for x in (x0, x1) for y in (y0, y1)]
  for p in points:
    p = np.asarray(p, float)
    dirs = list(_fan())
    for c in corners:
      v = np.array([c[0] - p[0], c[1] - p[1], 0.0])
      dirs.append(v / np.linalg.norm(v))
    for v in dirs:
      dist, g = _ray(m, d, p, v, NO_DECOR)
      assert dist >= 0, f'ray from {p} along {np.round(v, 3)} escapes'
      name = _name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
      assert name in allowed, (p, v, name)
      hit = p + dist * v
      assert x0 - 1e-6 <= hit[0] <= x1 + 1e-6 and y0 - 1e-6 <= hit[1] <= y1 + 1e-6, (p, v, hit)


@pytest.mark.parametrize('key', list(CLOSED_CORRIDORS))
def test_corridor_closed_at_both_ends_and_sides(key):
  """Rays from inside at any height up to the wall top hit a wall in +x, -x, +y, -y (and a
  fan of directions, and the corners); just above the top they pass."""
  cfg = CLOSED_CORRIDORS[key]
  s, m, d = _static(cfg)
  top, hw = cfg.wall_top, 0.5 * cfg.width
  assert s.info['wall_height'] == top and s.info['x_start'] == cfg.x_start
  step_h = getattr(cfg, 'height', 0.0)
  front_x = cfg.face_front if isinstance(cfg, arenas.Step) else cfg.x_end  # the floor ends there
  for name in CORRIDOR_WALLS:  # standing on the floor, as tall as wall_top
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    assert g >= 0 and m.geom_contype[g] == 1, name
    assert m.geom_pos[g, 2] + m.geom_size[g, 2] == pytest.approx(top, abs=1e-12), name
    assert m.geom_pos[g, 2] - m.geom_size[g, 2] == pytest.approx(0.0, abs=1e-12), name
  box = (cfg.x_start, cfg.x_end, -hw, hw)
  walls = set(CORRIDOR_WALLS)
  for z in _heights(0.0, top):
    # the four axis directions, from 1 m in front of the back wall
    p = np.array([cfg.x_start + 1.0, 0.3, z])
    for v, name, dist in (((-1, 0, 0), 'wall_back', 1.0), ((0, 1, 0), 'wall_left', hw - 0.3),
                          ((0, -1, 0), 'wall_right', hw + 0.3)):
      got, g = _ray(m, d, p, v, NO_DECOR)
      assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == name and got == pytest.approx(dist, abs=1e-9), (z, v)
    got, g = _ray(m, d, p, (1, 0, 0), NO_DECOR)
    if z > step_h:  # a plain corridor, or above the step: the front wall
      assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == 'wall_front', z
      assert p[0] + got == pytest.approx(cfg.x_end, abs=1e-9)
    else:           # below the step's top the step runs on to the front wall
      assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == 'step', z
    points = [(cfg.x_start + 0.5, 0.0, z), (0.5 * (cfg.x_start + front_x), hw - 0.3, z),
              (front_x - 0.5, -hw + 0.3, z)]
    if z > step_h + 0.01:  # on top of the step (or far down a plain corridor)
      points.append((cfg.x_end - 0.5, hw - 0.3, z))
    _assert_closed(m, d, points, box, walls | {'step'})
  # just above the wall top, the same rays pass (the walls are no taller than wall_top)
  for v in _fan(8):
    assert _ray(m, d, [cfg.x_end - 0.5, 0.0, top + 0.01], v, NO_DECOR)[0] == -1
    assert _ray(m, d, [cfg.x_start + 0.5, 0.0, top + 0.01], v, NO_DECOR)[0] == -1


@pytest.mark.parametrize('height', [0.36, 0.45, 0.54])
def test_step_walls_rise_climb_clearance_above_the_step(height):
  """Wall top >= step height + 0.6 m (module docstring of arenas): a robot on a robot on the
  step top (h + 0.21 + 0.21 + 0.1 m) stays below it.  Lower explicit walls are refused."""
  cfg = arenas.Step(height=height)
  assert cfg.wall_top >= height + arenas.CLIMB_CLEARANCE - 1e-12
  assert cfg.wall_top == pytest.approx(max(arenas.DEFAULT_WALL_HEIGHT, height + 0.6), abs=1e-12)
  _, m, d = _static(cfg)
  for z in (height + 0.21 + 0.21 + 0.1, height + arenas.CLIMB_CLEARANCE - 0.005):
    p = [0.5 * (cfg.x_step + cfg.x_end), 0.0, z]
    for v, name in (((1, 0, 0), 'wall_front'), ((-1, 0, 0), 'wall_back'),
                    ((0, 1, 0), 'wall_left'), ((0, -1, 0), 'wall_right')):
      _, g = _ray(m, d, p, v, NO_DECOR)
      assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == name, (z, v)
  with pytest.raises(ValueError, match='Step.wall_height'):
    arenas.Step(height=height, wall_height=height + 0.59)
  assert arenas.Step(height=height, wall_height=2.0).wall_top == 2.0


@pytest.mark.parametrize('terrain', [None, 'ch5'])
def test_target_arena_closed(terrain):
  t = None if terrain is None else arenas.ROUGH_REGIONS[terrain]
  cfg = arenas.TargetArena(terrain=t)
  s, m, d = _static(cfg)
  top, half = cfg.wall_top, 0.5 * cfg.side
  assert top == arenas.DEFAULT_WALL_HEIGHT and top >= cfg.floor_top + arenas.CLIMB_CLEARANCE
  assert s.info['wall_height'] == top
  for name in ARENA_WALLS:
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    assert m.geom_pos[g, 2] + m.geom_size[g, 2] == pytest.approx(top, abs=1e-12), name
  for z in _heights(cfg.floor_top, top):
    p = np.array([1.0, -2.0, z])
    for v, name, dist in (((1, 0, 0), 'wall_east', half - 1.0), ((-1, 0, 0), 'wall_west', half + 1.0),
                          ((0, 1, 0), 'wall_north', half + 2.0), ((0, -1, 0), 'wall_south', half - 2.0)):
      got, g = _ray(m, d, p, v, NO_DECOR)
      assert _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == name and got == pytest.approx(dist, abs=1e-9), (z, v)
    _assert_closed(m, d, [(0.0, 0.0, z), (half - 0.5, half - 0.5, z), (-half + 0.5, 3.0, z)],
                   (-half, half, -half, half), set(ARENA_WALLS))
  for v in _fan(8):
    assert _ray(m, d, [0.0, 0.0, top + 0.01], v, NO_DECOR)[0] == -1


def test_start_slots_keep_clear_of_the_walls():
  """10 robots (the Ch3/Ch4 swarm) start in rows at x = 1, 0, -1, 3.5 m in front of the back
  wall; longer grids move forward, and placements that reach a wall are refused."""
  reach = scene.ROBOT_REACH + scene.Placement().jitter
  for cfg in (arenas.Corridor(), arenas.Step()):
    sc = scene.SceneConfig(arena=cfg, robots=10)
    xy = scene.start_slots(sc)
    assert sc.placement.origin == (0.0, 0.0)
    np.testing.assert_array_equal(np.unique(xy[:, 0]), [-1.0, 0.0, 1.0])
    assert xy[:, 0].min() - reach == pytest.approx(cfg.x_start + 3.5)
    assert np.abs(xy[:, 1]).max() + reach <= 0.5 * cfg.width + 1e-9
  assert scene.start_slots(scene.SceneConfig(arena=arenas.Step(), robots=10))[:, 0].max() + reach < 15.0 - 13.0
  # 100 robots in 25 rows: moved forward so the last row's reach ends at the back wall
  sc = scene.SceneConfig(arena=arenas.Corridor(), robots=100)
  xy = scene.start_slots(sc)
  assert xy[:, 0].min() - reach == pytest.approx(-5.0) and sc.placement.origin[0] > 0
  with pytest.raises(ValueError, match='SceneConfig.placement'):  # 25 rows run into the step
    scene.SceneConfig(arena=arenas.Step(), robots=100)
  with pytest.raises(ValueError, match='SceneConfig.placement'):  # a line of 11 reaches x = -5.5
    scene.SceneConfig(arena=arenas.Corridor(), robots=11, placement=scene.Placement(layout='line'))
  with pytest.raises(ValueError, match='SceneConfig.placement'):  # 6 columns in a 4 m corridor
    scene.SceneConfig(arena=arenas.Corridor(), robots=6, placement=scene.Placement(columns=6))
  scene.SceneConfig(arena=arenas.Flat(), robots=11, placement=scene.Placement(layout='line'))


THROWS = {  # arena, start (x, z), launch velocity (vx, vz): into an end wall at 3 m/s
    'back-low': (arenas.Corridor(), (-4.0, 0.3), (-3.0, 1.0)),
    # above the former 0.5 m walls, as if thrown off a robot standing on a robot
    'back-high': (arenas.Corridor(), (-4.0, 0.75), (-3.0, 0.5)),
    'step-back-high': (arenas.Step(height=0.54), (-4.0, 0.75), (-3.0, 0.5)),
    # off the 0.54 m step top, from 0.45 m above it, at the front wall
    'step-front-top': (arenas.Step(height=0.54), (44.0, 0.54 + 0.45), (3.0, 0.5)),
}


@pytest.mark.parametrize('key', list(THROWS))
def test_robot_thrown_at_an_end_wall_stays_inside(key):
  """C MuJoCo (mj_step) with the physics' model options: a robot thrown at 3 m/s at the back
  (or front) wall hits it and stays inside x_start < x < x_end for 1.5 s."""
  cfg, (x, z), (vx, vz) = THROWS[key]
  s = _build(cfg, 1)
  m = physics.Env(s, physics.PhysicsConfig(impl='jax')).mj_model
  d = mujoco.MjData(m)
  ix = s.index
  q, v = ix.root_qpos[0], ix.root_dof[0]
  d.qpos[q:q + 3] = [x, 0.0, z]
  d.qvel[v:v + 3] = [vx, 0.0, vz]
  mujoco.mj_forward(m, d)
  wall = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, 'wall_back' if vx < 0 else 'wall_front')
  probe = types.SimpleNamespace(index=ix, model=m)
  hit, reach = False, []
  for _ in range(int(round(1.5 / m.opt.timestep))):
    mujoco.mj_step(m, d)
    lo, hi = collision_extent(probe, d, 0, axis=0)
    reach.append(lo if vx < 0 else hi)
    assert cfg.x_start < d.qpos[q] < cfg.x_end, d.qpos[q:q + 3]
    # a contact is first seen once the geoms overlap: up to speed * dt deep (5 cm for a foot
    # at 3 m/s and dt = 1/60 s), then the wall must stop it there
    slack = math.hypot(vx, vz) * m.opt.timestep + 0.01
    assert lo > cfg.x_start - slack and hi < cfg.x_end + slack, (lo, hi)
    hit |= any(wall in (c.geom1, c.geom2) for c in d.contact[:d.ncon])
  assert hit, f'{key}: never reached the wall (reach {min(reach) if vx < 0 else max(reach):.3f})'
  assert np.isfinite(d.qpos).all()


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
    (lambda: arenas.Corridor(width=0.0), 'Corridor.width'),
    (lambda: arenas.Corridor(width=float('inf')), 'Corridor.width'),
    (lambda: arenas.Corridor(x_start=45.0), 'Corridor.x_start'),
    (lambda: arenas.Corridor(wall_height=0.5), 'Corridor.wall_height'),
    (lambda: arenas.Corridor(wall_height=float('nan')), 'Corridor.wall_height'),
    (lambda: arenas.Corridor(wall_thickness=0.0), 'Corridor.wall_thickness'),
    (lambda: arenas.Corridor(name='step'), 'Corridor.name'),
    (lambda: arenas.Step(height=0.54, wall_height=1.0), 'Step.wall_height'),
    (lambda: arenas.Step(width=-1.0), 'Step.width'),
    (lambda: arenas.Step(x_start=20.0, x_end=60.0), 'Step.x_face'),
    (lambda: arenas.Step(replace_back=30.0), 'Step.replace_back'),
    (lambda: arenas.Step(height=float('inf')), 'Step.height'),
    (lambda: arenas.TargetArena(wall_height=0.5), 'TargetArena.wall_height'),
    (lambda: arenas.TargetArena(terrain=arenas.Terrain(delta_h=0.5)), 'TargetArena.wall_height'),
    (lambda: arenas.TargetArena(side=0.0), 'TargetArena.side'),
    (lambda: arenas.TargetArena(targets=((9.0, 0.0),)), 'TargetArena.targets'),
    (lambda: arenas.TargetArena(target_radius=0.0), 'TargetArena.target_radius'),
    (lambda: arenas.Flat(size=0.0), 'Flat.size'),
    (lambda: arenas.Rough(size=-1.0), 'Rough.size'),
    (lambda: scene.SceneConfig(arena=arenas.Step(), robots=100), 'SceneConfig.placement'),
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
