"""What a scene is and whether the physics runs here: :func:`scene_facts` (the sizes, contact
budget and physics settings of a scene, from its MjModel alone; ``mjxswarm info``) and
:func:`smoke_run` (one jitted, vmapped control step on a backend; ``mjxswarm check``).
Both return JSON-ready dicts (``runio.plain``), for the command line and for a notebook alike."""

from __future__ import annotations

import time

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm import runio
from mjxswarm.sim import arenas, physics, scene

SMOKE_SCENES = 2
"""Scenes :func:`smoke_run` steps together (vmapped, as runs do)."""


def package_versions() -> dict:
  """Versions of mjxswarm, MuJoCo, MJX, JAX and jaxlib ('not installed' where absent), and of
  warp-lang where it is installed."""
  found = runio.versions()
  out = {d: found[d] or 'not installed' for d in ('mjxswarm', 'mujoco', 'mujoco-mjx', 'jax', 'jaxlib')}
  if found['warp-lang'] is not None:
    out['warp-lang'] = found['warp-lang']
  return out


def scene_facts(scene_cfg: scene.SceneConfig, physics_cfg: physics.PhysicsConfig, impl: str) -> dict:
  """Facts of the scene ``scene_cfg`` (``Scene.facts``: robots, nq, nv, geoms, contact budget …)
  and of ``physics_cfg`` run on backend ``impl`` ('jax' or 'warp'): timestep, substeps, solver,
  iterations, cone, Warp's contact/constraint budget, and package versions.  Builds the MjModel
  only; compiles no JAX code."""
  if impl not in ('jax', 'warp'):
    raise ValueError(f"impl: {impl!r}; allowed: ['jax', 'warp']")
  facts = dict(scene.build_scene(scene_cfg).facts())
  facts.update(
    backend=impl,
    jax_backend=jax.default_backend(),
    warp_available=physics.warp_available(),
    dt=physics_cfg.timestep,
    control_dt=physics.CONTROL_DT,
    substeps=physics_cfg.substeps,
    solver=physics_cfg.solver,
    iterations=physics_cfg.iterations,
    ls_iterations=physics_cfg.ls_iterations,
    cone=physics_cfg.cone,
  )
  if impl == 'warp':
    facts['warp_budget'] = dict(scene_cfg.budget.warp(scene_cfg.robots, physics_cfg.batch), batch=physics_cfg.batch)
  facts['versions'] = package_versions()
  return runio.plain(facts)


def smoke_run(impl: str, scenes: int = SMOKE_SCENES) -> dict:
  """One reset and one 30 Hz control step (zero action) of ``scenes`` scenes of one robot on
  the flat field, vmapped and jitted, on physics backend ``impl``.  Returns ``first_s`` (the
  first call: compilation and run), ``step_s`` (a second call), ``finite`` (qpos, qvel and act
  finite), ``flags`` (physics flags set in any scene) and ``ok`` (finite and no flags)."""
  if impl not in ('jax', 'warp'):
    raise ValueError(f"impl: {impl!r}; allowed: ['jax', 'warp']")
  if not isinstance(scenes, int) or scenes < 1:
    raise ValueError(f'scenes: {scenes!r}; allowed: an integer >= 1')
  env = physics.Env(
    scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1)),
    physics.PhysicsConfig(impl=impl, batch=scenes),
  )
  action = jp.zeros((env.robots, 14))
  run = jax.jit(jax.vmap(lambda key: env.step(env.reset(key), action)))
  keys = jax.random.split(jax.random.key(0), scenes)
  t0 = time.perf_counter()
  state = jax.block_until_ready(run(keys))
  first_s = time.perf_counter() - t0
  t0 = time.perf_counter()
  jax.block_until_ready(run(keys))
  step_s = time.perf_counter() - t0
  d = state.data
  finite = all(bool(np.isfinite(np.asarray(x)).all()) for x in (d.qpos, d.qvel, d.act))
  flags = sorted({name for f in np.asarray(state.flags).reshape(-1) for name in physics.describe_flags(f)})
  return dict(
    impl=env.impl,
    scenes=scenes,
    robots=env.robots,
    substeps=env.config.substeps,
    first_s=first_s,
    step_s=step_s,
    finite=finite,
    flags=flags,
    ok=finite and not flags,
  )
