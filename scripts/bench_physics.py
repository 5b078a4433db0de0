"""Physics (and physics+sensors) benchmark: MJX (Warp / JAX backends) vs C MuJoCo.

Times a jitted ``lax.scan`` of T control steps of ``jax.vmap(env.step)`` for B scenes of N
hexapods walking an open-loop tripod gait (no controller), and optionally the
identical model and controls in C MuJoCo (``mujoco.rollout``, os.cpu_count() threads).
Units: control steps per second (robot-steps: × N).  One JSON line per configuration goes to
stdout and is appended to ``--out``; a table follows at the end (``scripts/bench_table.py``
turns the JSON lines into docs/benchmarks.md).

Here (CPU, a smoke test):
  python scripts/bench_physics.py --backends jax warp --robots 1 2 --batch 2 4 --steps 5 \
      --repeats 1 --cpu-rollout --out /tmp/bench_test.jsonl
On a GPU (MuJoCo Warp installed: pip install -e '.[warp,cuda]'):
  python scripts/bench_physics.py --backends warp \
      --robots 1 10 20 --batch 64 320 1024 4096 --cpu-rollout --out runs/bench/benchmarks.jsonl
Lists given to --substeps, --solver and the paired --iterations/--ls-iterations are swept
(substeps x solver x (iterations, ls_iterations) pairs), e.g. the levers at N=10, B=320:
  ... --backends warp --robots 10 --batch 320 --substeps 2 3 4 --iterations 4 2 1 \
      --ls-iterations 6 4 4 --cpu-rollout
``--pipelines physics physics+sensors`` times each configuration twice: physics alone, and
physics followed by every sensor kernel of ``--layout`` (the observation is reduced into the
carry so XLA cannot drop it); the second line carries ``sensor_overhead`` = its time over
the first's, minus 1.
--time-budget bounds a call's length (configurations not started by then are listed as
skipped) and --skip jax:20:4096 for known OOMs.
"""

import argparse
import copy
import dataclasses
import datetime
import gc
import itertools
import os
import sys
import time

import jax
import jax.numpy as jp
import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from mjxswarm.benchmarks import cpu_model, emit, median_time, peak_bytes, quiet_warp, versions
from mjxswarm.evo import controllers
from mjxswarm.sim import arenas, physics, scene, sensors

GAIT = controllers.OscillatorConfig(freq=1.0, swing=0.4, lift=0.4, ramp_steps=9)
"""The benchmark's motion: the library's tripod oscillator (ramped in from the rest pose)."""


def tripod_action(k: jax.Array, n: int, max_speed: float) -> jax.Array:
  """(n, 14) action at control step ``k``: the tripod's velocity commands (``controllers.oscillator``),
  LEDs off, the same for every robot."""
  vel = controllers.oscillator(dataclasses.replace(GAIT, max_joint_speed=max_speed), k)
  return jp.broadcast_to(jp.concatenate([vel, jp.zeros(2)]), (n, 14))


def rollout(env, n: int, b: int, steps: int, sense=None):
  """``run(states) -> (states, acc)``: ``steps`` control steps of the ``b`` scenes of ``n``
  robots walking the benchmark tripod in a ``lax.scan``, then ``sense`` per step if given (its
  observation reduced into ``acc`` so that XLA cannot drop it)."""
  speed = float(env.scene.config.robot.max_joint_speed)

  def run(s):
    def body(carry, k):
      s, acc = carry
      s = jax.vmap(env.step, in_axes=(0, None))(s, tripod_action(k, n, speed))
      if sense is not None:
        obs, _ = jax.vmap(sense.observe)(s)
        acc = acc + obs.sum(axis=(1, 2))
      return (s, acc), None

    return jax.lax.scan(body, (s, jp.zeros(b)), jp.arange(steps))[0]

  return run


def bench_gpu(env, n, b, args, key, sense=None):
  """Times T control steps of B scenes (then ``sense`` per step if given); returns the result
  fields and the reset qpos/qvel/act."""
  peak0 = peak_bytes()
  t0 = time.perf_counter()
  s0 = jax.block_until_ready(jax.jit(jax.vmap(env.reset))(jax.random.split(key, b)))
  setup_s = time.perf_counter() - t0
  z_ix = np.asarray(env.scene.index.root_qpos) + 2
  steps = rollout(env, n, b, args.steps, sense)

  def run(s):
    s, acc = steps(s)
    return s.flags, s.data.qpos[:, z_ix], acc

  t0 = time.perf_counter()
  compiled = jax.jit(run).lower(s0).compile()
  xla_compile_s = time.perf_counter() - t0
  jax.block_until_ready(compiled(s0))  # the first call; Warp builds or loads kernels here
  compile_s = time.perf_counter() - t0
  sec, out = median_time(lambda: jax.block_until_ready(compiled(s0)), args.repeats)
  flags, z, _ = (np.asarray(x) for x in out)
  peak = peak_bytes()
  try:
    ma = compiled.memory_analysis()
    xla_bytes = int(ma.argument_size_in_bytes + ma.output_size_in_bytes + ma.temp_size_in_bytes)
  except Exception:  # pylint: disable=broad-except  (not every backend reports it)
    xla_bytes = None
  bad = flags != 0
  counts = {name: int(((flags & bit) != 0).sum()) for bit, name in physics.FLAG_NAMES.items()}
  res = dict(
    setup_s=round(setup_s, 3),
    compile_s=round(compile_s, 3),
    xla_compile_s=round(xla_compile_s, 3),
    seconds=sec,
    # the process-wide peak is this configuration's only if it rose during it
    peak_gpu_bytes=peak if peak is not None and peak != peak0 else None,
    xla_bytes=xla_bytes,
    flagged_fraction=float(bad.mean()),
    flag_counts={k: v for k, v in counts.items() if v},
    mean_torso_z=float(z[~bad].mean()) if (~bad).any() else None,
    min_torso_z=float(z[~bad].min()) if (~bad).any() else None,
  )
  return res, tuple(np.asarray(x) for x in jax.device_get((s0.data.qpos, s0.data.qvel, s0.data.act)))


def bench_cpu(env, n, b, args, init):
  """The same scenes, model and controls in C MuJoCo (mujoco.rollout, all cores)."""
  m, sub = copy.copy(env.mj_model), env.config.substeps
  # C MuJoCo silently resets a diverged simulation to qpos0; keep the NaNs so they are counted.
  m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
  qpos, qvel, act = (x.astype(np.float64) for x in init)
  spec = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
  nstate, nstep = mujoco.mj_stateSize(m, spec), args.steps * sub
  d = mujoco.MjData(m)
  x0 = np.empty((b, nstate))
  for i in range(b):
    d.time, d.qpos[:], d.qvel[:], d.act[:] = 0.0, qpos[i], qvel[i], act[i]
    mujoco.mj_getState(m, d, x0[i], spec)
  speed = float(env.scene.config.robot.max_joint_speed)
  actions = np.asarray(jax.vmap(lambda k: tripod_action(k, n, speed))(jp.arange(args.steps)))
  ctrl = np.zeros((args.steps, m.nu))
  ix = env.scene.index.actuator.reshape(-1)
  ctrl[:, ix] = np.clip(actions[:, :, :12], -1, 1).reshape(args.steps, -1) * m.actuator_ctrlrange[ix, 1]
  control = np.ascontiguousarray(np.broadcast_to(np.repeat(ctrl, sub, 0)[None], (b, nstep, m.nu)))
  out = np.empty((b, nstep, nstate))
  nthread = os.cpu_count()
  with mj_rollout.Rollout(nthread=nthread) as pool:
    datas = [mujoco.MjData(m) for _ in range(nthread)]
    go = lambda: pool.rollout(m, datas, x0, control, state=out)
    t0 = time.perf_counter()
    go()
    first_s = time.perf_counter() - t0
    sec, _ = median_time(go, args.repeats)
  z, finite = np.empty((b, n)), np.isfinite(out[:, -1]).all(-1)
  for i in range(b):
    mujoco.mj_setState(m, d, out[i, -1], spec)
    z[i] = d.qpos[env.scene.index.root_qpos + 2]
  return dict(
    compile_s=None,
    first_run_s=round(first_s, 3),
    seconds=sec,
    peak_gpu_bytes=None,
    flagged_fraction=float((~finite).mean()),
    flag_counts={'nonfinite': int((~finite).sum())} if (~finite).any() else {},
    mean_torso_z=float(z[finite].mean()) if finite.any() else None,
    min_torso_z=float(z[finite].min()) if finite.any() else None,
  )


_DEFAULT = physics.PhysicsConfig()  # the library's defaults are the benchmark's


GRAPH_MODES = {'warp': 'WARP', 'warp_staged': 'WARP_STAGED', 'warp_staged_ex': 'WARP_STAGED_EX'}


def with_graph_mode(model, mode: str):
  """``model`` (an MJX Warp model) whose Warp calls capture their CUDA graphs in ``mode``
  (a key of GRAPH_MODES); read when a step is traced, so set it before any jit."""
  import warp

  value = getattr(warp.JaxCallableGraphMode, GRAPH_MODES[mode])
  opt_impl = model.opt._impl.replace(graph_mode=value)  # pylint: disable=protected-access
  return model.replace(opt=model.opt.replace(_impl=opt_impl))


def graph_mode_name(model) -> str:
  """The CUDA-graph mode of an MJX Warp model's calls, e.g. ``'warp'`` or ``'jax'``."""
  import warp

  return warp.JaxCallableGraphMode(int(model.opt._impl.graph_mode)).name.lower()  # pylint: disable=protected-access


def parse_args(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--backends', nargs='+', default=['warp', 'jax'], choices=['warp', 'jax'])
  p.add_argument('--robots', nargs='+', type=int, default=[1, 10, 20])
  p.add_argument('--batch', nargs='+', type=int, default=[64, 320, 1024, 4096])
  p.add_argument('--steps', type=int, default=50, help='control steps T per timed run')
  p.add_argument('--repeats', type=int, default=3)
  p.add_argument('--substeps', nargs='+', type=int, default=[_DEFAULT.substeps])
  p.add_argument('--iterations', nargs='+', type=int, default=[_DEFAULT.iterations])
  p.add_argument(
    '--ls-iterations',
    nargs='+',
    type=int,
    default=[_DEFAULT.ls_iterations],
    help='paired with --iterations (one value: used for all)',
  )
  p.add_argument('--solver', nargs='+', default=[_DEFAULT.solver], choices=['newton', 'cg'])
  p.add_argument('--cone', default='pyramidal', choices=['pyramidal', 'elliptic'])
  p.add_argument(
    '--graph-mode',
    nargs='+',
    default=['warp'],
    choices=list(GRAPH_MODES),
    help="Warp backend: who captures each mjx.step's CUDA graph (warp.JaxCallableGraphMode; 'warp', "
    "MJX's default on a GPU, captures one graph per new set of buffer addresses, up to 32 kept; the staged "
    'modes capture once and copy through fixed buffers); one line per mode',
  )
  p.add_argument('--arena', default='corridor')
  p.add_argument('--pipelines', nargs='+', default=['physics'], choices=['physics', 'physics+sensors'])
  p.add_argument(
    '--layout',
    default='ch4',
    choices=sorted(sensors.LAYOUTS),
    help='observation layout of the physics+sensors pipeline',
  )
  p.add_argument('--cpu-rollout', action='store_true', help='also C MuJoCo, os.cpu_count() threads')
  p.add_argument(
    '--skip', nargs='*', default=[], metavar='BACKEND:N:B', help='configurations not to run, e.g. jax:20:4096'
  )
  p.add_argument(
    '--time-budget',
    type=float,
    default=None,
    help='seconds; configurations not started by then are recorded as skipped (not the C MuJoCo '
    'baseline of an (N, B) whose GPU lines ran)',
  )
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--out', default='docs/benchmarks.jsonl')
  args = p.parse_args(argv)
  ls = args.ls_iterations * len(args.iterations) if len(args.ls_iterations) == 1 else args.ls_iterations
  if len(ls) != len(args.iterations):
    p.error('--ls-iterations needs one value or as many as --iterations')
  args.its = list(zip(args.iterations, ls))
  return args


def main(argv=None):
  args = parse_args(argv)
  quiet_warp()
  start = time.perf_counter()
  common = dict(
    date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds'),
    versions=versions(),
    pipeline='physics',
    arena=args.arena,
    steps=args.steps,
    repeats=args.repeats,
    command='python ' + ' '.join(sys.argv),
  )
  gpu_kind = jax.devices()[0].device_kind
  scenes, rows = {}, []
  sizes = sorted(itertools.product(args.robots, args.batch), key=lambda nb: (nb[0] * nb[1], nb))
  physics_grid = itertools.product(args.substeps, args.solver, args.its)
  runs = [(p, nb) for p in physics_grid for nb in sizes]
  key = jax.random.key(args.seed)
  for (sub, solver, (it, ls)), (n, b) in runs:
    init = None
    backends = list(args.backends) + (['mujoco-c'] if args.cpu_rollout else [])
    # C MuJoCo runs last, from the reset states of the GPU runs; lines are written once the
    # (N, B) group is done so that the GPU lines can carry ratio_gpu_over_cpu.
    pending = []
    jobs = [
      (bk, pl, gm)
      for bk in backends
      for pl in (args.pipelines if bk != 'mujoco-c' else ['physics'])
      for gm in (args.graph_mode if bk == 'warp' else [None])
    ]
    for backend, pipeline, graph_mode in jobs:
      cfg = physics.PhysicsConfig(
        impl='warp' if backend == 'warp' else 'jax',
        substeps=sub,
        solver=solver,
        iterations=it,
        ls_iterations=ls,
        cone=args.cone,
        batch=b,
      )
      row = dict(
        common,
        pipeline=pipeline,
        device=cpu_model() if backend == 'mujoco-c' else gpu_kind,
        backend=backend,
        N=n,
        B=b,
        dt=cfg.timestep,
        substeps=sub,
        solver=solver,
        iterations=it,
        ls_iterations=ls,
        cone=args.cone,
      )
      if pipeline != 'physics':
        row['layout'] = args.layout
      if f'{backend}:{n}:{b}' in args.skip:
        continue
      over = args.time_budget is not None and time.perf_counter() - start > args.time_budget
      # the C MuJoCo baseline of a group whose GPU lines ran is never skipped: their ratio needs it
      if over and not (backend == 'mujoco-c' and any('seconds' in r for r in pending)):
        pending.append(dict(row, skipped='time budget'))  # shown, not written to --out
        continue
      try:
        if n not in scenes:
          scenes[n] = scene.build_scene(scene.SceneConfig(arena=arenas.arena_config(args.arena), robots=n))
        env = physics.Env(scenes[n], cfg)
        if graph_mode not in (None, 'warp'):
          env.model = with_graph_mode(env.model, graph_mode)
        if backend == 'warp':  # the mode in effect (on a CPU device MJX uses JAX's)
          row['graph_mode'] = graph_mode_name(env.model)
        row['budgets'] = env.budget
        if backend == 'jax':
          from mujoco.mjx._src import collision_driver  # pinned mujoco-mjx==3.17.0

          row['contact_cap'] = env.budget['contacts']
          row['contact_slots'] = int(collision_driver.make_condim(env.mj_model).size)
        if backend == 'mujoco-c':
          res = bench_cpu(env, n, b, args, init if init is not None else reset_states(env, b, key))
        else:
          sense = None
          if pipeline == 'physics+sensors':
            sense = sensors.Sensors(scenes[n], sensors.SensorConfig(args.layout))
          res, init = bench_gpu(env, n, b, args, key, sense)
        phys = args.steps * sub * n * b
        row.update(
          res, robot_steps_per_s=phys / res['seconds'], control_steps_per_s=args.steps * n * b / res['seconds']
        )
        if res['flagged_fraction'] > 0:
          row['warning'] = f"{res['flagged_fraction']:.1%} of scenes flagged: {res['flag_counts']}"
      except Exception as e:  # pylint: disable=broad-except
        row['error'] = f'{type(e).__name__}: {e}'[:800]
      pending.append(row)
      gc.collect()
    cpu = next((r for r in pending if r['backend'] == 'mujoco-c' and 'seconds' in r), None)
    for row in pending:
      base = next(
        (
          r
          for r in pending
          if r['backend'] == row['backend']
          and r.get('graph_mode') == row.get('graph_mode')
          and r['pipeline'] == 'physics'
          and 'seconds' in r
        ),
        None,
      )
      if row['pipeline'] != 'physics' and base is not None and 'seconds' in row:
        row['sensor_overhead'] = row['seconds'] / base['seconds'] - 1.0
      if cpu is not None and row['backend'] != 'mujoco-c' and 'seconds' in row:
        row['ratio_gpu_over_cpu'] = row['robot_steps_per_s'] / cpu['robot_steps_per_s']
    for row in pending:
      rows.append(emit(row, None if 'skipped' in row else args.out))
  print_table(rows)


def reset_states(env, b, key):
  """Reset qpos/qvel/act of B scenes (the same keys as the GPU runs), as numpy."""
  d = jax.jit(jax.vmap(env.reset))(jax.random.split(key, b)).data
  return tuple(np.asarray(x) for x in jax.device_get((d.qpos, d.qvel, d.act)))


def print_table(rows):
  head = (
    f"{'backend':9} {'N':>3} {'B':>5} {'sub':>3} {'solver':>10} {'ctrl-steps/s':>13} "
    f"{'robot-steps/s':>14} {'compile':>8} {'peak GB':>8} {'flagged':>8} {'torso z':>8} {'gpu/cpu':>7}"
  )
  print('\n' + head + '\n' + '-' * len(head))
  for r in rows:
    name = r['backend'] + ('+sens' if r.get('pipeline') == 'physics+sensors' else '')
    cfg = (
      f"{name:9} {r['N']:>3} {r['B']:>5} {r['substeps']:>3} "
      f"{r['solver'] + ' ' + str(r['iterations']) + '/' + str(r['ls_iterations']):>10}"
    )
    if 'error' in r or 'skipped' in r:
      print(f"{cfg} {r.get('error', 'skipped: ' + r.get('skipped', ''))[:70]}")
      continue
    gb = f"{r['peak_gpu_bytes'] / 1e9:.2f}" if r.get('peak_gpu_bytes') else '-'
    z = f"{r['mean_torso_z']:.3f}" if r.get('mean_torso_z') is not None else '-'
    ratio = f"{r['ratio_gpu_over_cpu']:.2f}" if 'ratio_gpu_over_cpu' in r else '-'
    comp = f"{r['compile_s']:.1f}" if r.get('compile_s') is not None else '-'
    extra = f"  sensors +{r['sensor_overhead']:.1%}" if 'sensor_overhead' in r else ''
    print(
      f"{cfg} {r['control_steps_per_s']:>13.4g} {r['robot_steps_per_s']:>14.4g} "
      f"{comp:>8} {gb:>8} {r['flagged_fraction']:>8.1%} {z:>8} {ratio:>7}{extra}"
    )


if __name__ == '__main__':
  main()
