"""Batched swarm physics on MJX: ``EnvState``, ``reset(key)``, ``step(state, action)``.

One :class:`Env` wraps one scene model.  Its ``reset`` and ``step`` are pure functions of
explicit state and keys, so callers ``jax.vmap`` them over scenes and ``lax.scan`` them over
time.  The action per robot is 14 numbers: 12 joint targets in [-1, 1] (scaled to the
robot's maximum joint speed and tracked by the integrated-velocity servos) and 2 LED
switches (on when > 0.5, Ch4 §4.2).  Each 30 Hz control step runs ``substeps`` physics
steps.

Nothing is dropped silently: every control step ORs into ``EnvState.flags`` (per scene)
``NONFINITE`` when qpos/qvel/act stop being finite, ``CONTACT_OVERFLOW`` when the contact
budget overflowed (Warp: its narrow/broad-phase overflow bits; JAX with a contact cap: the
capped slots are all in use, so a real contact may have been cut), ``CONSTRAINT_OVERFLOW``
when Warp's per-scene constraint budget overflowed, and ``COLLISION_OVERFLOW`` for Warp's
other collision buffers (CCD, height field, EPA).  :func:`ok` turns them into a mask that
the evaluation layer uses to refuse or mark scenes.

Importing this module lowers batched Cholesky factorisations on the CPU one matrix at a time
on jaxlib < 0.11.2 (:mod:`mjxswarm.sim.cpu_cholesky`: bit-identical results, no thread-pool
deadlock).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import sys
from typing import Optional

import jax
import jax.numpy as jp
import mujoco
import numpy as np
from flax import struct
from jax.typing import ArrayLike

# Without warp-lang, mujoco-mjx prints "Failed to import warp" / "mujoco_warp" to stdout on
# import; stdout belongs to the command's output (``mjxswarm info --json``), so it goes to stderr.
with contextlib.redirect_stdout(sys.stderr):
  from mujoco import mjx

from mjxswarm.config import check_bool, check_choice, check_int
from mjxswarm.sim import cpu_cholesky, robot
from mjxswarm.sim.scene import INT32_MAX, Scene, start_slots

cpu_cholesky.install()  # jaxlib < 0.11.2: batched CPU Cholesky one matrix at a time (no pool deadlock)

CONTROL_DT = 1.0 / 30.0
"""The thesis's control step: 5000 steps = 166 s (Ch7 §7.2.1), i.e. 30 Hz."""

NONFINITE = 1
CONTACT_OVERFLOW = 2
CONSTRAINT_OVERFLOW = 4
COLLISION_OVERFLOW = 8
FLAG_NAMES = {
  NONFINITE: 'nonfinite',
  CONTACT_OVERFLOW: 'contact_overflow',
  CONSTRAINT_OVERFLOW: 'constraint_overflow',
  COLLISION_OVERFLOW: 'collision_overflow',
}

# MuJoCo Warp's per-world overflow bits (mujoco_warp OverflowType).  ITERATIONS and
# LS_ITERATIONS only say the solver used all its iterations, which is expected with
# fixed small iteration counts; they are not budget overflows.
_WARP_CONTACT_BITS = (1 << 2) | (1 << 3)  # BROADPHASE, NARROWPHASE
_WARP_CONSTRAINT_BITS = (1 << 0) | (1 << 1) | (1 << 7)  # NEFC, NJMAX_NNZ, NVMAX
_WARP_COLLISION_BITS = (1 << 4) | (1 << 5) | (1 << 8)  # CCD, HFIELD, EPA_HORIZON
_WARP_SOLVER_BITS = (1 << 9) | (1 << 10)  # ITERATIONS, LS_ITERATIONS

_SOLVERS = {'newton': mujoco.mjtSolver.mjSOL_NEWTON, 'cg': mujoco.mjtSolver.mjSOL_CG}
_CONES = {'pyramidal': mujoco.mjtCone.mjCONE_PYRAMIDAL, 'elliptic': mujoco.mjtCone.mjCONE_ELLIPTIC}


def warp_available() -> bool:
  """Whether warp-lang is installed (without importing it)."""
  import importlib.util

  return importlib.util.find_spec('warp') is not None


def default_impl() -> str:
  """``'warp'`` on a GPU with warp-lang installed, else ``'jax'``."""
  return 'warp' if (jax.default_backend() == 'gpu' and warp_available()) else 'jax'


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
  """Physics options (defaults are ours; docs/benchmarks.md measures the levers).

  Attributes:
    impl: ``'warp'`` (MuJoCo Warp through MJX), ``'jax'`` or None (``default_impl()``).
    substeps: physics steps per 30 Hz control step; dt = (1/30) / substeps.
    solver: ``'newton'`` or ``'cg'``.
    iterations, ls_iterations: constraint-solver and line-search iterations.  Newton 5/5:
      fewer Newton iterations stop unconverged when several feet strike at once (a fast
      leg is first seen up to v*dt = 4 m/s * 1/60 s deep), and the unconverged foot forces
      throw the robot: 3 iterations added up to 11.7 J in one step over the converged
      solve (an upside-down robot flailing its legs was thrown at 3.6 m/s), 4
      up to 4.5 J, 5 at most 0.94 J (600 flailing runs, tests/test_drop.py).  The line
      search is not the limit (3/10 behaves as 3/5).  Cost: Warp's step went from 654k to
      576k control-steps/s for 3/5 -> 4/6; the full Ch4 pipeline runs 481k control-steps/s
      under 5/5 on an H200.  CG 16/8 runs it 1.83x faster and keeps gaits within 3 %, but a
      robot resting on another's shell creeps (docs/benchmarks.md), so it is an option for
      walking-only experiments, not the default.  Gaits need >= 3/5: a gait evolved
      under 4/6 walks 4.9 m of its 5.2 m under 3/5 but not at all under 2/4 or CG 4/6
      (docs/benchmarks.md).
    cone: friction cone, ``'pyramidal'`` or ``'elliptic'``.
    batch: scenes stepped together; Warp's contact budget is a total over them
      (``naconmax = contacts × batch``), so set it to the vmapped batch size.
    replace_past_step: in a ``step`` arena, re-place robots past x_step 5 m before the
      step, at rest, at the start of every control step (Ch3 §3.1.1).
  """

  impl: Optional[str] = None
  substeps: int = 2
  solver: str = 'newton'
  iterations: int = 5
  ls_iterations: int = 5
  cone: str = 'pyramidal'
  batch: int = 1
  replace_past_step: bool = True

  def __post_init__(self):
    check_choice('PhysicsConfig', 'impl', self.impl, ['jax', 'warp', None])
    check_int('PhysicsConfig', 'substeps', self.substeps)
    check_choice('PhysicsConfig', 'solver', self.solver, sorted(_SOLVERS))
    check_choice('PhysicsConfig', 'cone', self.cone, sorted(_CONES))
    for name in ('iterations', 'ls_iterations'):
      check_int('PhysicsConfig', name, getattr(self, name), high=INT32_MAX, note=' (MuJoCo stores an int32)')
    check_int('PhysicsConfig', 'batch', self.batch)
    check_bool('PhysicsConfig', 'replace_past_step', self.replace_past_step)

  @property
  def timestep(self) -> float:
    return CONTROL_DT / self.substeps


def with_options(model: mujoco.MjModel, config: PhysicsConfig) -> mujoco.MjModel:
  """A copy of ``model`` with ``config``'s solver options (the scene's model stays as built)."""
  m = copy.copy(model)
  m.opt.timestep = config.timestep
  m.opt.solver = _SOLVERS[config.solver]
  m.opt.iterations = config.iterations
  m.opt.ls_iterations = config.ls_iterations
  m.opt.cone = _CONES[config.cone]
  m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
  return m


# ----------------------------------------------------------------------------- memory
CARRY_FACTOR = 4.0
"""Device bytes of one scene in a batched rollout per byte of its ``mjx.Data``: the time
scan holds the carry in and out and ``mjx.step`` makes temporaries of the Data's order.
Measured as XLA:CPU's temporary bytes per added scene of a compiled evaluation (population
4 -> 16, 40 steps): 1.9 for one robot on the flat field, 4.2 for ten in the corridor."""


def scene_bytes(scene: Scene, config: PhysicsConfig = PhysicsConfig()) -> int:
  """Bytes of one scene's ``mjx.Data`` (JAX backend layout: contacts, constraint rows and
  all), from the shapes alone: ``jax.eval_shape`` of ``mjx.make_data``, nothing is allocated
  or compiled.  Warp's per-scene layout is smaller, so for it this is an upper bound."""
  m = with_options(scene.model, config)
  shapes = jax.eval_shape(lambda: mjx.make_data(m, impl='jax'))
  return int(sum(np.prod(x.shape, dtype=np.int64) * np.dtype(x.dtype).itemsize for x in jax.tree.leaves(shapes)))


def device_memory(devices: int = 1) -> tuple:
  """``(bytes, shared, where)``: the memory of each of the first ``devices`` JAX devices
  (``memory_stats()['bytes_limit']``, the smallest of them), or where a device reports none
  (CPU) the host's RAM (``os.sysconf``), which the devices then share (``shared`` True)."""
  import os

  have = jax.devices()[:devices]
  limits = [(d.memory_stats() or {}).get('bytes_limit') for d in have]
  if all(limits):
    return int(min(limits)), False, f'{have[0].device_kind} ({have[0].platform})'
  ram = os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES')
  return int(ram), True, f'the host RAM ({have[0].platform})'


def check_batch_memory(
  scene: Scene,
  config: PhysicsConfig,
  scenes: int,
  what: str,
  reduce: str,
  devices: int = 1,
  extra_bytes: int = 0,
) -> int:
  """Refuses a batch of ``scenes`` rollouts that cannot fit, before anything compiles.

  Estimate: ``scenes × scene_bytes × CARRY_FACTOR + extra_bytes`` (e.g. the population's
  genomes), split over ``devices``; compared with :func:`device_memory`.  ``what`` says what
  the batch is (``'trials 1 × population 64 × evaluations 1'``), ``reduce`` what to reduce.
  Returns the estimate in bytes per device."""
  per_scene = scene_bytes(scene, config)
  total = scenes * per_scene * CARRY_FACTOR + extra_bytes
  have, shared, where = device_memory(devices)
  need = total if shared else total / devices
  if need > have:
    gib = 2.0**30
    spread = f' over {devices} devices' if devices > 1 else ''
    raise ValueError(
      f'{what} = {scenes} scenes need about {need / gib:.3g} GiB{"" if shared else " per device"}{spread} '
      f'({per_scene / 1024:.3g} KiB of mjx.Data per scene × {CARRY_FACTOR:g} for the scan carry and '
      f'step temporaries), but {where} has {have / gib:.3g} GiB; {reduce}'
    )
  return int(need)


@struct.dataclass
class EnvState:
  """State of one scene.  Batched states carry a leading scenes axis on every field."""

  data: mjx.Data
  leds: jax.Array  # (N, 2) bool: front, rear LED on
  climbs: jax.Array  # (N,) int32: times each robot was re-placed after passing x_step
  step: jax.Array  # () int32 control steps since reset
  flags: jax.Array  # () int32 bitmask of NONFINITE | *_OVERFLOW, sticky until reset


def ok(state: EnvState) -> jax.Array:
  """True where a scene is usable: finite and no budget overflow (shape of ``state.flags``)."""
  return state.flags == 0


def select(cond: ArrayLike, a: EnvState, b: EnvState) -> EnvState:
  """``a`` where ``cond`` else ``b``: an episode restart.  ``cond`` is a scalar per scene, or
  covers the leading (scene) axes of a batched state (e.g. ``(actors,)``).

  The backend's own derived buffers (``data._impl``: contacts, constraint rows, Warp's
  batch-shared contact arrays) are taken from ``b`` whatever ``cond``: the next step recomputes
  them from the state fields, and selecting Warp's contact buffers under ``vmap`` leaks a
  tracer into its FFI call (seen with mujoco-mjx 3.17, warp-lang 1.18)."""
  cond = jp.asarray(cond)

  def pick(x, y):
    return jp.where(cond.reshape(cond.shape + (1,) * (jp.ndim(x) - cond.ndim)), x, y)

  impl = b.data._impl  # pylint: disable=protected-access
  data = jax.tree.map(pick, a.data.replace(_impl=None), b.data.replace(_impl=None))
  rest = jax.tree.map(pick, a.replace(data=None), b.replace(data=None))
  return rest.replace(data=data.replace(_impl=impl))


def describe_flags(flags: ArrayLike) -> list:
  """Names of the bits set in one scene's ``flags``."""
  return [name for bit, name in FLAG_NAMES.items() if int(flags) & bit]


class Env:
  """Physics of one scene.  ``reset`` and ``step`` are pure and vmappable."""

  def __init__(self, scene: Scene, config: PhysicsConfig = PhysicsConfig()):
    impl = config.impl or default_impl()
    if impl == 'warp' and not warp_available():
      raise ValueError("PhysicsConfig.impl='warp' needs warp-lang: pip install 'mjxswarm[warp]'")
    self.scene = scene
    self.config = config
    self.impl = impl
    self.robots = scene.robots
    m = with_options(scene.model, config)
    self.mj_model = m
    self.budget = scene.config.budget.resolve(self.robots)
    if impl == 'warp':
      import warp

      warp.config.log_level = warp.LOG_WARNING  # no per-kernel load messages
      model = mjx.put_model(m, impl='warp')
      # Warp prints every overflow from the GPU at every step; keep the budget warnings
      # (they are also flagged in EnvState.flags) but not "solver used all iterations",
      # which fixed small iteration counts hit by design.
      opt_impl = model.opt._impl.replace(warn_overflow=int(model.opt._impl.warn_overflow) & ~_WARP_SOLVER_BITS)  # pylint: disable=protected-access
      self.model = model.replace(opt=model.opt.replace(_impl=opt_impl))
      self._data0 = mjx.make_data(m, impl='warp', **scene.config.budget.warp(self.robots, config.batch))
    else:
      self.model = mjx.put_model(m, impl='jax')
      self._data0 = mjx.make_data(m, impl='jax')
      self._jax_checks = _jax_budget_checks(m, self.budget)
    ix = scene.index
    self._act = jp.asarray(ix.actuator.reshape(-1))
    self._speed = jp.asarray(m.actuator_ctrlrange[ix.actuator.reshape(-1), 1], jp.float32)
    self._slots = jp.asarray(start_slots(scene.config), jp.float32)
    self._terrain = _terrain_lookup(scene.config.arena)
    self._step_info = scene.info if 'x_step' in scene.info else None

  # ---------------------------------------------------------------- reset
  def reset(self, key: jax.Array) -> EnvState:
    """Robots at the layout's slots with jitter and random headings, joints at 0, at rest."""
    p = self.scene.config.placement
    k_pos, k_head = jax.random.split(key)
    n = self.robots
    xy = self._slots + jax.random.uniform(k_pos, (n, 2), minval=-p.jitter, maxval=p.jitter)
    heading = p.heading + jax.random.uniform(k_head, (n,), minval=-p.heading_spread, maxval=p.heading_spread)
    z = robot.STAND_HEIGHT + 0.005 + self._ground_under(xy)
    data = self._place(self._data0, jp.ones(n, bool), xy, z, heading)
    data = mjx.forward(self.model, data)
    return EnvState(
      data=data,
      leds=jp.zeros((n, 2), bool),
      climbs=jp.zeros(n, jp.int32),
      step=jp.zeros((), jp.int32),
      flags=jp.zeros((), jp.int32),
    )

  def _ground_under(self, xy):
    if self._terrain is None:
      return jp.zeros(xy.shape[0])
    heights, (x0, y0, block) = self._terrain
    # highest block within a robot's reach (3 x 3 blocks around the centre)
    i = jp.floor((xy[:, 1] - y0) / block).astype(jp.int32)
    j = jp.floor((xy[:, 0] - x0) / block).astype(jp.int32)
    di = jp.array([-1, 0, 1])
    ii = jp.clip(i[:, None, None] + di[None, :, None], 0, heights.shape[0] - 1)
    jj = jp.clip(j[:, None, None] + di[None, None, :], 0, heights.shape[1] - 1)
    inside = (i >= -1) & (i <= heights.shape[0]) & (j >= -1) & (j <= heights.shape[1])
    return jp.where(inside, heights[ii, jj].max(axis=(1, 2)), 0.0)

  def _place(self, data, mask, xy, z, heading):
    """Robots where ``mask``: free joint at (xy, z) facing ``heading``, joints 0, at rest."""
    ix = self.scene.index
    qpos, qvel, act = data.qpos, data.qvel, data.act
    root = np.asarray(ix.root_qpos)[:, None] + np.arange(7)[None]
    pose = jp.concatenate([xy, z[:, None], robot.yaw_quat(heading)], axis=1)
    qpos = qpos.at[root].set(jp.where(mask[:, None], pose, qpos[root]))
    qpos = qpos.at[ix.joint_qpos].set(jp.where(mask[:, None], 0.0, qpos[ix.joint_qpos]))
    dofs = np.concatenate([np.asarray(ix.root_dof)[:, None] + np.arange(6)[None], ix.joint_dof], 1)
    qvel = qvel.at[dofs].set(jp.where(mask[:, None], 0.0, qvel[dofs]))
    act = act.at[ix.act].set(jp.where(mask[:, None], 0.0, act[ix.act]))
    return data.replace(qpos=qpos, qvel=qvel, act=act)

  # ---------------------------------------------------------------- re-place
  def replace_robots(self, state: EnvState, mask: jax.Array) -> EnvState:
    """Re-places robots where ``mask`` (N,) 5 m before the step, at rest (Ch3 §3.1.1).

    Keeps each robot's y (inside the corridor) and heading; sets joints and velocities to 0.
    Pure and cheap (a few scatters), so it runs inside ``lax.scan``; derived quantities
    (``xpos``...) refresh at the next physics step.
    """
    if self._step_info is None:
      raise ValueError(f'replace_robots needs a step arena; this scene is {self.scene.config.arena.name!r}')
    info = self._step_info
    ix = self.scene.index
    root = state.data.qpos[np.asarray(ix.root_qpos)[:, None] + np.arange(7)[None]]
    y = jp.clip(root[:, 1], -info['half_width'] + 0.45, info['half_width'] - 0.45)
    xy = jp.stack([jp.full_like(y, info['replace_x']), y], axis=1)
    z = jp.full_like(y, robot.STAND_HEIGHT + 0.005)
    data = self._place(state.data, mask, xy, z, robot.heading_of(root[:, 3:]))
    return state.replace(data=data, climbs=state.climbs + mask.astype(jp.int32))

  def past_step(self, state: EnvState) -> jax.Array:
    """(N,) bool: torso x beyond x_step."""
    x = state.data.qpos[self.scene.index.root_qpos]
    return x > self._step_info['x_step']

  # ---------------------------------------------------------------- step
  def step(self, state: EnvState, action: jax.Array) -> EnvState:
    """One 30 Hz control step.  ``action``: (N, 14) = 12 joint targets in [-1, 1], 2 LEDs."""
    n = self.robots
    if action.shape != (n, 14):
      raise ValueError(
        f'action shape {action.shape}; expected (robots={n}, 14): 12 joint targets in [-1, 1] then 2 LED switches'
      )
    if self._step_info is not None and self.config.replace_past_step:
      state = self.replace_robots(state, self.past_step(state))
    targets = jp.clip(action[:, :12], -1.0, 1.0).reshape(-1) * self._speed
    data = state.data.replace(ctrl=state.data.ctrl.at[self._act].set(targets))

    def substep(_, carry):
      # flags after every substep: a contact cut in an early substep must not go unseen
      d, f = carry
      d = mjx.step(self.model, d)
      return d, f | self._flags(d)

    data, flags = jax.lax.fori_loop(0, self.config.substeps, substep, (data, state.flags))
    return state.replace(data=data, leds=action[:, 12:14] > 0.5, step=state.step + 1, flags=flags)

  def _flags(self, data) -> jax.Array:
    finite = jp.isfinite(data.qpos).all() & jp.isfinite(data.qvel).all() & jp.isfinite(data.act).all()
    flags = jp.where(finite, 0, NONFINITE)
    if self.impl == 'warp':
      ov = data._impl.overflow.astype(jp.int32)  # pylint: disable=protected-access
      flags |= jp.where(ov & _WARP_CONTACT_BITS, CONTACT_OVERFLOW, 0)
      flags |= jp.where(ov & _WARP_CONSTRAINT_BITS, CONSTRAINT_OVERFLOW, 0)
      flags |= jp.where(ov & _WARP_COLLISION_BITS, COLLISION_OVERFLOW, 0)
    else:
      flags |= self._jax_checks(data)
    return flags.astype(jp.int32)


def _terrain_lookup(arena):
  terrain = getattr(arena, 'terrain', None)
  if terrain is None:
    return None
  x0, _, y0, _ = terrain.extent()
  return jp.asarray(terrain.block_heights(), jp.float32), (x0, y0, terrain.block)


def _jax_budget_checks(m: mujoco.MjModel, budget: dict):
  """Overflow checks for MJX's JAX collision caps (max_contact_points, max_geom_pairs).

  MJX keeps the ``max_contact_points`` deepest contacts.  A real contact can only have been
  cut if every kept slot holds a real contact (dist < 0), so a full set of slots is flagged;
  when the cap does not bind (fewer candidates than slots) nothing can be cut.
  ``max_geom_pairs`` keeps, per collision function, the pairs whose bounding spheres are
  closest; a pair can be cut only if more than that many bounding spheres overlap.
  """
  from mujoco.mjx._src import collision_driver  # pinned mujoco-mjx==3.17.0

  cap = budget['contacts']
  uncapped = copy.copy(m)
  nid = mujoco.mj_name2id(uncapped, mujoco.mjtObj.mjOBJ_NUMERIC, 'max_contact_points')
  pairs_id = mujoco.mj_name2id(uncapped, mujoco.mjtObj.mjOBJ_NUMERIC, 'max_geom_pairs')
  if nid >= 0:
    uncapped.numeric_data[uncapped.numeric_adr[nid]] = -1
  if pairs_id >= 0:
    uncapped.numeric_data[uncapped.numeric_adr[pairs_id]] = -1
  candidates = int(collision_driver.make_condim(uncapped).size)
  contact_binds = nid >= 0 and candidates > cap
  pair_groups = []
  if budget['max_geom_pairs'] is not None:
    for key, pairs in collision_driver._geom_groups(m).items():  # pylint: disable=protected-access
      if set(key.types) & {mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD}:
        continue
      if len(pairs) > budget['max_geom_pairs']:
        g = np.asarray(pairs)[:, :2]
        pair_groups.append((g[:, 0], g[:, 1]))
  rbound = jp.asarray(m.geom_rbound, jp.float32)

  def check(data) -> jax.Array:
    flags = jp.zeros((), jp.int32)
    if contact_binds:
      dist = data._impl.contact.dist  # pylint: disable=protected-access
      flags |= jp.where((dist < 0).sum() >= dist.shape[0], CONTACT_OVERFLOW, 0)
    for g1, g2 in pair_groups:
      d = jp.linalg.norm(data.geom_xpos[g1] - data.geom_xpos[g2], axis=-1) - rbound[g1] - rbound[g2]
      flags |= jp.where((d <= 0).sum() > budget['max_geom_pairs'], CONTACT_OVERFLOW, 0)
    return flags

  return check
