"""Helpers for the physics tests: a jitted scene wrapper and geometry probes.

Import after conftest.py has configured JAX (pytest loads conftest first).
"""
from __future__ import annotations

import jax
import jax.numpy as jp
import mujoco
import numpy as np
from mujoco import mjx

from mjxswarm.sim import physics, scene

JAX_PHYSICS = physics.PhysicsConfig(impl='jax', substeps=2)


def commit(tree):
  """Every array of ``tree`` as a committed device array (see conftest.py: jit caches on committed-ness)."""
  dev = jax.devices()[0]
  return jax.tree_util.tree_map(lambda x: jax.device_put(x, dev), tree)


class Sim:
  """One scene, its Env and its jitted reset/step, built lazily (compile on first use)."""

  def __init__(self, config: scene.SceneConfig, physics_config=JAX_PHYSICS):
    self.scene = scene.build_scene(config)
    self.env = physics.Env(self.scene, physics_config)
    self.index = self.scene.index
    self.n = self.scene.robots
    self.model = self.env.mj_model
    self._reset = jax.jit(self.env.reset)
    self._step = jax.jit(self.env.step)
    self._vstep = jax.jit(jax.vmap(self.env.step))

  # --- state construction -------------------------------------------------------------
  def reset(self, key) -> physics.EnvState:
    return self._reset(commit(key))

  def blank(self) -> physics.EnvState:
    """A state without calling (and compiling) reset: all robots at slot 0, to be placed."""
    n = self.n
    return commit(physics.EnvState(data=self.env._data0, leds=jp.zeros((n, 2), bool),
                                   climbs=jp.zeros(n, jp.int32), step=jp.zeros((), jp.int32),
                                   flags=jp.zeros((), jp.int32)))

  def place(self, state, xy, z, heading, mask=None) -> physics.EnvState:
    """Puts robots (where ``mask``, default all) at ``xy`` (N, 2), ``z`` (N,), ``heading``."""
    n = self.n
    mask = jp.ones(n, bool) if mask is None else jp.asarray(mask)
    data = self.env._place(state.data, mask, jp.asarray(xy, jp.float32).reshape(n, 2),
                           jp.asarray(z, jp.float32).reshape(n), jp.asarray(heading, jp.float32).reshape(n))
    return commit(state.replace(data=data))

  def set_root_qvel(self, state, robot_i, values) -> physics.EnvState:
    """Sets robot ``robot_i``'s free-joint velocity (vx, vy, vz, wx, wy, wz)."""
    dof = int(self.index.root_dof[robot_i])
    qvel = state.data.qvel.at[dof:dof + 6].set(jp.asarray(values, jp.float32))
    return commit(state.replace(data=state.data.replace(qvel=qvel)))

  # --- stepping -----------------------------------------------------------------------
  def zeros(self, batch=None):
    shape = (self.n, 14) if batch is None else (batch, self.n, 14)
    return jp.zeros(shape, jp.float32)

  def step(self, state, action=None) -> physics.EnvState:
    action = self.zeros() if action is None else action
    return self._step(commit(state), commit(jp.asarray(action, jp.float32)))

  def vstep(self, states, actions) -> physics.EnvState:
    return self._vstep(commit(states), commit(jp.asarray(actions, jp.float32)))

  def rollout(self, state, steps, action=None):
    """Steps ``steps`` times; returns (final state, list of host copies of the states)."""
    trace = []
    for _ in range(steps):
      state = self.step(state, action)
      trace.append(jax.device_get(state))
    return state, trace

  # --- inspection ---------------------------------------------------------------------
  def root(self, state) -> np.ndarray:
    """(N, 7) free-joint qpos (x y z qw qx qy qz) of every robot."""
    q = np.asarray(state.data.qpos)
    return q[np.asarray(self.index.root_qpos)[:, None] + np.arange(7)[None]]

  def mj_data(self, state) -> mujoco.MjData:
    return mjx.get_data(self.model, jax.device_get(state.data))

  def contacts(self, state):
    """Set of (geom_a, geom_b) pairs in real contact (dist < 0), from C MjData."""
    d = self.mj_data(state)
    return {(int(c.geom1), int(c.geom2)) for c in d.contact[:d.ncon] if c.dist < 0}

  def geom_id(self, name) -> int:
    return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)


def up_z(quat) -> np.ndarray:
  """z component of the torso's up axis (1 = upright) for quaternions (..., 4)."""
  q = np.asarray(quat)
  return 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)


def collision_extent(sim: Sim, data, robot_i: int, axis: int):
  """(min, max) of robot ``robot_i``'s collision geoms (shell, tail, feet) along ``axis``.

  Capsules are bounded exactly (segment end points plus radius), spheres by centre and
  radius, from the geoms' world poses in ``data`` (an mjx.Data of one scene).
  """
  ix = sim.index
  m = sim.model
  pos = np.asarray(data.geom_xpos)
  mat = np.asarray(data.geom_xmat).reshape(-1, 3, 3)
  lo, hi = np.inf, -np.inf
  for g in list(ix.body_geom[robot_i]) + list(ix.foot_geom[robot_i]):
    r = m.geom_size[g, 0]
    if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
      half = m.geom_size[g, 1] * mat[g][:, 2]
      pts = np.stack([pos[g] + half, pos[g] - half])
    else:
      pts = pos[g][None]
    lo = min(lo, float(pts[:, axis].min() - r))
    hi = max(hi, float(pts[:, axis].max() + r))
  return lo, hi
