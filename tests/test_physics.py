"""Physics behaviour on the MJX JAX backend (CPU): standing, stacking, walls, the step,
vmap/determinism, flags, reset layout and re-placing.

Each scene is compiled once per module (module-scoped ``Sim`` fixtures); states that
tests build by hand go through ``Sim.place`` / ``Sim.blank`` so they never trigger a
second compile (see conftest.py).
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.sim import arenas, physics, robot, scene
from simtools import Sim, collision_extent, up_z

STAND_Z = robot.STAND_HEIGHT + 0.005  # where _place / reset put a torso on flat ground
COS_10DEG = math.cos(math.radians(10.0))


def _stack(states):
  return jax.tree_util.tree_map(lambda *x: jp.stack(x), *states)


def _scene_of(batch, i):
  return jax.tree_util.tree_map(lambda x: x[i], batch)


def _heading(sim, state):
  return np.asarray(robot.heading_of(jp.asarray(sim.root(state)[:, 3:])))


def _angle_diff(a, b):
  return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi


# ------------------------------------------------------------------------------ scenes
@pytest.fixture(scope='module')
def flat3():
  """Flat, 3 robots, headings 0.6 +- 0.5 rad: standing, vmap, determinism, flags, reset."""
  return Sim(scene.SceneConfig(arena=arenas.Flat(), robots=3,
                               placement=scene.Placement(heading=0.6, heading_spread=0.5)))


@pytest.fixture(scope='module')
def flat4():
  """Flat, 4 robots, all headings 1.0 (spread 0): two stacks of two, heading spread 0."""
  return Sim(scene.SceneConfig(arena=arenas.Flat(), robots=4,
                               placement=scene.Placement(heading=1.0, heading_spread=0.0)))


@pytest.fixture(scope='module')
def step2():
  """The step corridor, 2 robots: its walls are the corridor's (``arenas.Step`` is a
  ``Corridor`` with a step at x = 15 m, built by the same wall code), so the wall test runs
  here too, away from the step, and one step program serves both."""
  return Sim(scene.SceneConfig(arena=arenas.arena_config('step'), robots=2))


@pytest.fixture(scope='module')
def tiny_budget2():
  """Flat, 2 robots, room for only 2 contacts (12 feet touch the floor when standing)."""
  return Sim(scene.SceneConfig(arena=arenas.Flat(), robots=2,
                               budget=scene.ContactBudget(contacts=2)))


@pytest.fixture(scope='module')
def flat3_walk(flat3):
  """flat3 after reset(key 0) and 60 zero-action control steps (2 s), with the trace."""
  s0 = flat3.reset(jax.random.PRNGKey(0))
  final, trace = flat3.rollout(s0, 60)
  return s0, final, trace


# ---------------------------------------------------------------------------- standing
def test_robots_stand_on_their_feet(flat3, flat3_walk):
  sim = flat3
  s0, final, trace = flat3_walk
  assert int(final.step) == 60
  roots = np.stack([sim.root(s) for s in trace])  # (T, N, 7)
  z = roots[..., 2]
  assert z.min() >= 0.12 and z.max() <= 0.19, (z.min(), z.max())
  # settled near the documented stand height, upright, not drifting, joints held at 0
  np.testing.assert_allclose(z[-1], robot.STAND_HEIGHT, atol=0.01)
  assert up_z(roots[..., 3:]).min() > COS_10DEG
  drift = np.linalg.norm(roots[-1, :, :2] - sim.root(s0)[:, :2], axis=1)
  assert drift.max() < 0.02, drift
  q = np.asarray(final.data.qpos)[sim.index.joint_qpos]
  assert np.abs(q).max() < 0.05
  assert all(int(s.flags) == 0 for s in trace)
  assert bool(physics.ok(final))

  floor = sim.geom_id('floor')
  feet = set(sim.index.foot_geom.ravel().tolist())
  bodies = set(sim.index.body_geom.ravel().tolist())
  for state in (trace[29], final):
    pairs = sim.contacts(state)
    assert pairs, 'no contacts at all: robots are floating?'
    on_floor = {b if a == floor else a for a, b in pairs if floor in (a, b)}
    assert on_floor <= feet, f'non-foot geoms touch the floor: {on_floor - feet}'
    assert on_floor == feet, 'every robot stands on all six feet'
    assert not any(a in bodies or b in bodies for a, b in pairs), 'a shell or tail touches something'


def test_jax_contact_slots_agree_with_mjdata(flat3, flat3_walk):
  """The raw MJX contact arrays (dist < 0) name the same geom pairs as get_data's MjData."""
  _, final, _ = flat3_walk
  c = final.data._impl.contact  # pylint: disable=protected-access
  dist, geom = np.asarray(c.dist), np.asarray(c.geom)
  raw = {tuple(sorted(map(int, g))) for g, d in zip(geom, dist) if d < 0}
  assert raw == {tuple(sorted(p)) for p in flat3.contacts(final)}
  assert len(raw) == 18


# ---------------------------------------------------------------------------- stacking
def test_robot_on_another_robots_shell_rests_on_it(flat4):
  """Robot 1 dropped onto robot 0 (aligned), robot 3 onto robot 2 (turned 45 deg).

  Neither falls through nor slides off: the upper torso stays above the lower one by at
  least the shell-on-shell stack height (0.055 + 0.055 = 0.11 m, less a small penetration),
  it touches the lower robot and not the floor, and the lower robot keeps standing.
  """
  sim = flat4
  top_z = robot.STAND_HEIGHT + 0.21 + 0.02
  xy = [(0.0, 0.0), (0.0, 0.0), (3.0, 0.0), (3.0, 0.0)]
  state = sim.place(sim.blank(), xy, [STAND_Z, top_z, STAND_Z, top_z],
                    [0.0, 0.0, 0.5, 0.5 + math.pi / 4])
  final, trace = sim.rollout(state, 60)
  floor = sim.geom_id('floor')
  robot_of = sim.index.geom_robot
  pairs = sim.contacts(final)
  for lower, upper in ((0, 1), (2, 3)):
    r = np.stack([sim.root(s) for s in trace])
    gap = r[:, upper, 2] - r[:, lower, 2]
    print(f'stack {lower}/{upper}: gap min {gap.min():.4f} last s {gap[30:].min():.4f}..{gap[30:].max():.4f}')
    # never through: falling through would take the gap to 0 and below; the landing
    # (a 12 cm drop for the aligned robot, whose feet straddle the 0.19 m wide shell)
    # briefly compresses the soft contact by a few cm
    assert gap.min() > 0.05, f'robot {upper} went into robot {lower}: gap {gap.min():.3f}'
    # at rest on it during the last second: shell on shell (0.11 m) or better, and steady
    assert gap[30:].min() > 0.09, f'robot {upper} sank into robot {lower}: gap {gap[30:].min():.3f}'
    assert np.ptp(gap[30:]) < 0.005, 'still moving'
    assert gap[-1] < 0.25  # it came down onto the shell (feet-on-shell would be 0.21)
    assert np.linalg.norm(r[-1, upper, :2] - r[-1, lower, :2]) < 0.15, 'slid off'
    assert r[:, lower, 2].min() > 0.08, f'robot {lower} collapsed'
    assert up_z(r[-1, lower, 3:]) > COS_10DEG
    touching = {(int(robot_of[a]), int(robot_of[b])) for a, b in pairs}
    assert (lower, upper) in touching or (upper, lower) in touching
    upper_on_floor = [(a, b) for a, b in pairs if floor in (a, b) and upper in (robot_of[a], robot_of[b])]
    assert not upper_on_floor
  assert all(int(s.flags) == 0 for s in trace)
  assert np.isfinite(np.asarray(final.data.qpos)).all()


# ------------------------------------------------------------------------------- walls
def test_corridor_walls_block_robots(step2):
  """Robot 0 launched nose-first at 3 m/s into the left wall, robot 1 sideways into the right
  (in the step arena's plain corridor, x = 0..3 m, 12 m before the step's face)."""
  sim = step2
  assert isinstance(sim.scene.config.arena, arenas.Corridor)
  assert sim.scene.info['x_face'] > 10.0  # the step is far from the robots
  wall = 0.5 * sim.scene.config.arena.width  # inner faces at y = +-2
  state = sim.place(sim.blank(), [(0.0, 1.4), (3.0, -1.4)], [STAND_Z] * 2, [math.pi / 2, 0.0])
  state = sim.set_root_qvel(state, 0, [0, 3.0, 0, 0, 0, 0])
  state = sim.set_root_qvel(state, 1, [0, -3.0, 0, 0, 0, 0])
  walls = {sim.geom_id('wall_left'), sim.geom_id('wall_right')}
  reach0, reach1, hit = -np.inf, np.inf, set()
  for _ in range(45):
    state = sim.step(state)
    data = jax.device_get(state.data)
    root = sim.root(state)
    assert root[0, 1] < wall - 0.03 and root[1, 1] > -wall + 0.03, root[:, 1]
    hi0 = collision_extent(sim, data, 0, axis=1)[1]
    lo1 = collision_extent(sim, data, 1, axis=1)[0]
    assert hi0 < wall + 0.03 and lo1 > -wall - 0.03, (hi0, lo1)
    reach0, reach1 = max(reach0, hi0), min(reach1, lo1)
    hit |= {int(sim.index.geom_robot[a if b in walls else b]) for a, b in sim.contacts(state)
            if a in walls or b in walls}
  # not vacuous: both robots got to their wall and pressed on it
  assert reach0 > wall - 0.01 and reach1 < -wall + 0.01, (reach0, reach1)
  assert hit == {0, 1}
  assert int(state.flags) == 0


# -------------------------------------------------------------------------------- step
def test_step_face_blocks_robots(step2):
  """Robots launched at the 0.36 m vertical face (3 and 5 m/s) cannot pass through it."""
  sim = step2
  info = sim.scene.info
  x_face, h = info['x_face'], info['step_height']
  state = sim.place(sim.blank(), [(14.3, -1.0), (14.3, 1.0)], [STAND_Z] * 2, [0.0, 0.0])
  state = sim.set_root_qvel(state, 0, [3.0, 0, 0, 0, 0, 0])
  state = sim.set_root_qvel(state, 1, [5.0, 0, 0, 0, 0, 0])
  ix, m = sim.index, sim.model
  step_geom = sim.geom_id('step')
  reach, hit = np.full(2, -np.inf), set()
  for _ in range(60):
    state = sim.step(state)
    data = jax.device_get(state.data)
    root = sim.root(state)
    for i in range(2):
      assert root[i, 0] < x_face or root[i, 2] > h + 0.05, (i, root[i, :3])
      # no collision geom is past the face unless it is above the step's top
      pos = np.asarray(data.geom_xpos)
      for g in list(ix.body_geom[i]) + list(ix.foot_geom[i]):
        ext = m.geom_size[g, 0] + (m.geom_size[g, 1] if g in ix.body_geom[i] else 0.0)
        if pos[g, 0] - ext > x_face + 0.03:
          assert pos[g, 2] - ext > h - 0.03, (i, g, pos[g])
      reach[i] = max(reach[i], collision_extent(sim, data, i, axis=0)[1])
    hit |= {int(ix.geom_robot[a if b == step_geom else b]) for a, b in sim.contacts(state)
            if step_geom in (a, b)}
  assert (reach > x_face - 0.01).all() and (reach < x_face + 0.05).all(), reach
  assert hit == {0, 1}
  np.testing.assert_array_equal(np.asarray(state.climbs), [0, 0])
  assert int(state.flags) == 0


def test_robot_past_step_is_replaced(step2):
  sim = step2
  info = sim.scene.info
  h = info['step_height']
  y1, head1 = 0.8, 0.3
  state = sim.place(sim.blank(), [(13.0, -1.0), (info['x_step'] + 0.1, y1)],
                    [STAND_Z, h + STAND_Z], [0.0, head1])
  # robot 1 is moving, its servos hold non-zero targets and its joints are bent
  state = sim.set_root_qvel(state, 1, [1.0, 0.5, 0.0, 0.0, 0.0, 0.3])
  act = state.data.act.at[sim.index.act[1]].set(0.2)
  qpos = state.data.qpos.at[sim.index.joint_qpos[1]].set(0.2)
  state = state.replace(data=state.data.replace(act=act, qpos=qpos))
  np.testing.assert_array_equal(np.asarray(sim.env.past_step(state)), [False, True])

  s1 = sim.step(state)
  np.testing.assert_array_equal(np.asarray(s1.climbs), [0, 1])
  r = sim.root(s1)
  assert r[1, 0] == pytest.approx(info['replace_x'], abs=0.01)
  assert info['replace_x'] == pytest.approx(info['x_face'] - 5.0)
  assert r[1, 1] == pytest.approx(y1, abs=0.01)
  assert 0.14 < r[1, 2] < 0.17
  assert abs(_angle_diff(_heading(sim, s1)[1], head1)) < 0.02
  qvel = np.asarray(s1.data.qvel)
  v = qvel[sim.index.root_dof[1] + np.arange(6)]
  # put at rest 5 mm above the floor at the start of the step: since then it only fell
  assert np.abs(v[[0, 1, 3, 4, 5]]).max() < 0.05, v
  assert -9.81 * physics.CONTROL_DT - 0.01 < v[2] <= 0.01, v
  assert np.abs(np.asarray(s1.data.qpos)[sim.index.joint_qpos[1]]).max() < 0.02
  assert np.abs(np.asarray(s1.data.act)[sim.index.act[1]]).max() < 1e-6
  # robot 0 was not moved
  assert np.linalg.norm(r[0, :2] - [13.0, -1.0]) < 0.01
  assert not np.asarray(sim.env.past_step(s1)).any()

  s2 = sim.step(s1)
  np.testing.assert_array_equal(np.asarray(s2.climbs), [0, 1])
  assert int(s2.flags) == 0


def test_replace_robots_only_touches_masked_robots(step2):
  """Eager, no compile: masked robots move to replace_x (y clipped into the corridor)."""
  sim = step2
  info = sim.scene.info
  state = sim.place(sim.blank(), [(12.0, -0.5), (20.0, 1.9)], [STAND_Z, 0.5], [0.2, -0.4])
  state = sim.set_root_qvel(state, 0, [0.3, 0.1, 0, 0, 0, 0.2])
  state = sim.set_root_qvel(state, 1, [0.3, 0.1, 0, 0, 0, 0.2])
  out = sim.env.replace_robots(state, jp.array([False, True]))
  ix = sim.index
  keep = np.concatenate([ix.root_qpos[0] + np.arange(7), ix.joint_qpos[0]])
  np.testing.assert_array_equal(np.asarray(out.data.qpos)[keep], np.asarray(state.data.qpos)[keep])
  keep_v = np.concatenate([ix.root_dof[0] + np.arange(6), ix.joint_dof[0]])
  np.testing.assert_array_equal(np.asarray(out.data.qvel)[keep_v], np.asarray(state.data.qvel)[keep_v])
  r = sim.root(out)
  np.testing.assert_allclose(r[1, :3], [info['replace_x'], info['half_width'] - 0.45, STAND_Z], atol=1e-6)
  assert abs(_angle_diff(_heading(sim, out)[1], -0.4)) < 1e-5
  assert np.abs(np.asarray(out.data.qvel)[ix.root_dof[1] + np.arange(6)]).max() == 0.0
  np.testing.assert_array_equal(np.asarray(out.climbs), [0, 1])


# ------------------------------------------------------------------ vmap / determinism
def test_vmap_over_scenes_equals_loop(flat3):
  sim = flat3
  singles = [sim.reset(jax.random.PRNGKey(k)) for k in (1, 2, 3)]
  batch = _stack(singles)
  actions = jax.random.uniform(jax.random.PRNGKey(9), (6, 3, sim.n, 14), minval=-1, maxval=1)
  for t in range(6):
    singles = [sim.step(s, actions[t, i]) for i, s in enumerate(singles)]
    batch = sim.vstep(batch, actions[t])
  for i, s in enumerate(singles):
    b = _scene_of(batch, i)
    for field in ('qpos', 'qvel', 'act'):
      np.testing.assert_allclose(np.asarray(getattr(b.data, field)), np.asarray(getattr(s.data, field)),
                                 atol=1e-4, rtol=1e-4, err_msg=f'scene {i} {field}')
    np.testing.assert_array_equal(np.asarray(b.leds), np.asarray(s.leds))
    assert int(b.step) == int(s.step) == 6 and int(b.flags) == int(s.flags) == 0
  # the three scenes really differ (different reset keys and actions)
  q = np.asarray(batch.data.qpos)
  assert np.abs(q[0] - q[1]).max() > 0.05 and np.abs(q[1] - q[2]).max() > 0.05


def _run(sim, key, steps=10):
  k_reset, k_act = jax.random.split(key)
  state = sim.reset(k_reset)
  actions = jax.random.uniform(k_act, (steps, sim.n, 14), minval=-1, maxval=1)
  for t in range(steps):
    state = sim.step(state, actions[t])
  return jax.device_get(state)


def test_same_key_gives_identical_results(flat3):
  a = _run(flat3, jax.random.PRNGKey(42))
  b = _run(flat3, jax.random.PRNGKey(42))
  leaves_a, tree_a = jax.tree_util.tree_flatten(a)
  leaves_b, tree_b = jax.tree_util.tree_flatten(b)
  assert tree_a == tree_b
  for x, y in zip(leaves_a, leaves_b):
    np.testing.assert_array_equal(np.asarray(x), np.asarray(y))  # bitwise (NaN == NaN)
  c = _run(flat3, jax.random.PRNGKey(43))
  assert np.abs(np.asarray(c.data.qpos) - np.asarray(a.data.qpos)).max() > 0.01
  # the actions moved the robots (so the comparison above is about real dynamics)
  assert np.abs(np.asarray(a.data.qpos)[flat3.index.joint_qpos]).max() > 0.05


# ------------------------------------------------------------------------------- flags
def test_nonfinite_state_is_flagged_per_scene(flat3):
  sim = flat3
  batch = _stack([sim.reset(jax.random.PRNGKey(k)) for k in (4, 5, 6)])
  dof = int(sim.index.root_dof[1])
  bad = batch.replace(data=batch.data.replace(qvel=batch.data.qvel.at[1, dof].set(jp.nan)))
  zeros = sim.zeros(batch=3)
  out = sim.vstep(bad, zeros)
  flags = np.asarray(out.flags)
  assert flags[1] & physics.NONFINITE
  assert flags[0] == 0 and flags[2] == 0
  np.testing.assert_array_equal(np.asarray(physics.ok(out)), [True, False, True])
  assert 'nonfinite' in physics.describe_flags(flags[1])
  # the NaN stays in its scene: the others step exactly as without it
  clean = sim.vstep(batch, zeros)
  for i in (0, 2):
    np.testing.assert_array_equal(np.asarray(out.data.qpos[i]), np.asarray(clean.data.qpos[i]))
  assert (np.asarray(clean.flags) == 0).all()
  # sticky until reset
  out2 = sim.vstep(out, zeros)
  np.testing.assert_array_equal(np.asarray(physics.ok(out2)), [True, False, True])


def test_contact_budget_overflow_is_flagged(tiny_budget2, flat3, flat3_walk):
  sim = tiny_budget2
  assert sim.env.budget['contacts'] == 2
  state = sim.place(sim.blank(), [(0.0, 0.0), (2.0, 0.0)], [STAND_Z] * 2, [0.0, 1.0])
  for _ in range(5):
    state = sim.step(state)
  c = state.data._impl.contact  # pylint: disable=protected-access
  assert c.dist.shape == (2,), 'MJX did not apply the contact cap'
  assert (np.asarray(c.dist) < 0).all()
  assert int(state.flags) & physics.CONTACT_OVERFLOW
  assert not int(state.flags) & physics.NONFINITE
  assert not bool(physics.ok(state))
  assert 'contact_overflow' in physics.describe_flags(state.flags)
  # with the default budget (12 N + 8 = 44 slots for 18 foot contacts) the flag stays clear
  _, final, trace = flat3_walk
  assert flat3.env.budget['contacts'] == 44
  assert final.data._impl.contact.dist.shape[0] == 44  # pylint: disable=protected-access
  assert all(int(s.flags) == 0 for s in trace)


def test_contact_overflow_in_an_early_substep_is_flagged(tiny_budget2):
  """Robot 0 starts with its six feet 0.5 mm in the floor, moving up at 1 m/s: the first of
  the two substeps sees 6 contacts (> 2 slots), the second none.  The control step must
  still report the overflow ("every control step ORs into flags")."""
  sim = tiny_budget2
  state = sim.place(sim.blank(), [(0.0, 0.0), (2.0, 0.0)], [robot.STAND_HEIGHT - 0.0005, 1.0], [0.0, 0.0])
  state = sim.set_root_qvel(state, 0, [0, 0, 1.0, 0, 0, 0])
  out = sim.step(state)
  # premise: by the last substep nothing touches any more
  assert (np.asarray(out.data._impl.contact.dist) > 0).all()  # pylint: disable=protected-access
  assert sim.root(out)[0, 2] > robot.STAND_HEIGHT + 0.01
  assert int(out.flags) & physics.CONTACT_OVERFLOW


# ------------------------------------------------------------------------------- reset
def _pairwise_min(xy):
  d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
  return d[~np.eye(len(xy), dtype=bool)].min()


def test_reset_layout_and_headings(flat3):
  sim = flat3
  p = sim.scene.config.placement
  slots = scene.start_slots(sim.scene.config)
  headings = []
  for k in range(8):
    s = sim.reset(jax.random.PRNGKey(100 + k))
    r = sim.root(s)
    assert _pairwise_min(r[:, :2]) >= 0.8
    assert np.abs(r[:, :2] - slots).max() <= p.jitter + 1e-6
    np.testing.assert_allclose(r[:, 2], STAND_Z, atol=1e-6)
    np.testing.assert_allclose(up_z(r[:, 3:]), 1.0, atol=1e-6)  # level
    h = _heading(sim, s)
    assert np.abs(_angle_diff(h, p.heading)).max() <= p.heading_spread + 1e-5
    headings.append(h)
    assert np.abs(np.asarray(s.data.qvel)).max() == 0.0
    assert np.abs(np.asarray(s.data.qpos)[sim.index.joint_qpos]).max() == 0.0
    assert np.abs(np.asarray(s.data.act)).max() == 0.0
    assert int(s.step) == 0 and int(s.flags) == 0
    assert not np.asarray(s.leds).any() and not np.asarray(s.climbs).any()
  headings = np.concatenate(headings)
  assert headings.std() > 0.1, 'headings are not sampled'
  # they fill the allowed interval rather than clustering at the mean
  assert np.abs(_angle_diff(headings, p.heading)).max() > 0.6 * p.heading_spread


def test_reset_with_zero_spread_gives_equal_headings(flat4):
  sim = flat4
  p = sim.scene.config.placement
  assert p.heading_spread == 0.0
  for k in range(4):
    s = sim.reset(jax.random.PRNGKey(k))
    r = sim.root(s)
    np.testing.assert_allclose(_angle_diff(_heading(sim, s), p.heading), 0.0, atol=1e-5)
    assert _pairwise_min(r[:, :2]) >= 0.8


# -------------------------------------------------------------------------------- warp
@pytest.mark.slow
@pytest.mark.warp
@pytest.mark.skipif(not physics.warp_available(), reason='warp-lang not installed')
def test_warp_backend_robot_stands():
  sim = Sim(scene.SceneConfig(arena=arenas.Flat(), robots=2),
            physics.PhysicsConfig(impl='warp', substeps=2))
  assert sim.env.impl == 'warp'
  state = sim.reset(jax.random.PRNGKey(0))
  s0 = state
  zs, ups = [], []
  for _ in range(60):
    state = sim.step(state)
    r = sim.root(state)
    zs.append(r[:, 2])
    ups.append(up_z(r[:, 3:]))
  zs = np.array(zs)
  assert zs.min() >= 0.12 and zs.max() <= 0.19, (zs.min(), zs.max())
  np.testing.assert_allclose(zs[-1], robot.STAND_HEIGHT, atol=0.01)
  assert np.min(ups) > COS_10DEG
  drift = np.linalg.norm(sim.root(state)[:, :2] - sim.root(s0)[:, :2], axis=1)
  assert drift.max() < 0.02
  assert int(state.flags) == 0 and bool(physics.ok(state))


def test_geom_pair_cap_overflow_is_flagged():
  """With ``max_geom_pairs`` = 1, MJX keeps only the closest capsule-capsule pair; two robots
  lying on each other have several overlapping body pairs, so a contact can be cut: flagged.
  The same robots far apart have no overlapping pair: not flagged."""
  sim = Sim(scene.SceneConfig(arena=arenas.Flat(), robots=2,
                              budget=scene.ContactBudget(max_geom_pairs=1)))
  top = robot.STAND_HEIGHT + 0.11
  stacked = sim.step(sim.place(sim.blank(), [(0.0, 0.0), (0.0, 0.0)], [robot.STAND_HEIGHT, top], [0.0, 0.0]))
  apart = sim.step(sim.place(sim.blank(), [(0.0, 0.0), (3.0, 0.0)], [robot.STAND_HEIGHT] * 2, [0.0, 0.0]))
  assert int(stacked.flags) & physics.CONTACT_OVERFLOW
  assert int(apart.flags) == 0


@pytest.mark.slow
@pytest.mark.warp
@pytest.mark.skipif(not physics.warp_available(), reason='warp-lang not installed')
@pytest.mark.parametrize('budget, flag', [
    (scene.ContactBudget(contacts=2), physics.CONTACT_OVERFLOW),      # 12 foot contacts > 2
    (scene.ContactBudget(constraints=8), physics.CONSTRAINT_OVERFLOW),  # 12 contacts x 4 rows > 8
])
def test_warp_budget_overflow_is_flagged(budget, flag):
  """Warp drops what does not fit its buffers; the scene must say so, not go on silently."""
  sim = Sim(scene.SceneConfig(arena=arenas.Flat(), robots=2, budget=budget),
            physics.PhysicsConfig(impl='warp', substeps=2))
  state = sim.reset(jax.random.PRNGKey(0))
  for _ in range(3):
    state = sim.step(state)
  assert int(state.flags) & flag
  assert not bool(physics.ok(state))


def test_select_takes_fields_per_scene_and_keeps_derived_buffers(flat3_walk):
  """physics.select (episode restarts, rl and the PPO learner alike) with a per-actor cond on
  a batched state: every state field per actor from its side, data._impl (contacts, derived)
  always from the running state."""
  from mjxswarm.rl import ppo
  s0, final, _ = flat3_walk
  fresh, now = _stack([s0, s0]), _stack([final, final])
  done = jp.array([True, False])
  for out in (physics.select(done, fresh, now),
              ppo._where_done(done, {'env': fresh, 'obs': jp.ones((2, 3))},  # pylint: disable=protected-access
                              {'env': now, 'obs': jp.zeros((2, 3))})['env']):
    np.testing.assert_array_equal(out.data.qpos[0], s0.data.qpos)
    np.testing.assert_array_equal(out.data.qpos[1], final.data.qpos)
    np.testing.assert_array_equal(out.step, [s0.step, final.step])
    for a, b in zip(jax.tree.leaves(out.data._impl), jax.tree.leaves(now.data._impl)):  # pylint: disable=protected-access
      np.testing.assert_array_equal(a, b)
  assert not np.array_equal(s0.data.qpos, final.data.qpos)
