"""Where a control step's time goes: a ``jax.profiler`` trace of the physics rollout (or the
physics + sensors rollout) of ``bench_physics.py``, or of a preset's whole program (``--preset``:
an evolve preset's generations as ``bench_evolve.py`` runs them, sensors, controller and fitness
included; a train preset's PPO updates as ``bench_ppo.py`` runs them), reduced to a table of the
top kernels.

  python scripts/profile_physics.py --robots 10 --batch 320 --steps 30 --out runs/profile
  python scripts/profile_physics.py --robots 10 --batch 320 --solver cg --iterations 12 --ls-iterations 8
  python scripts/profile_physics.py --preset ch4-exp1:1-A --set steps=100 --out runs/profile_full
  python scripts/profile_physics.py --preset ch7-line:D --updates 1 --out runs/profile_ppo

The trace (Perfetto JSON, ``--out``/``*.trace.json.gz``; open it in ui.perfetto.dev) is
reduced to kernel time per kernel name (GPU streams; on a CPU, the XLA ops), summed over the
timed call: calls, total ms, share of the kernel time, µs per control step.  On a GPU the rows
are the kernels of the streams (they do not overlap on one stream); on a CPU they are the
XLA thunks, which nest (a ``while`` row contains its body's rows), so shares there are rough.
``wall_ms`` is the traced call's wall time and ``busy`` = kernel time / wall time: well below 1
on a GPU, the program waits on launches and host work rather than on kernels (more scenes per
call then come almost free).  On a CPU the nested rows make ``busy`` exceed 1: read it on a GPU
only.  The table goes to stdout and ``--out``/``profile.json``.
"""

import argparse
import collections
import glob
import gzip
import json
import os
import sys
import time

import jax
import jax.numpy as jp

from bench_physics import rollout
from mjxswarm.benchmarks import quiet_warp, versions
from mjxswarm.sim import arenas, physics, scene, sensors


def kernel_time(trace_path: str) -> tuple:
  """(per-name [calls, us], the threads counted) from a Perfetto trace: the 'X' events of the
  GPU streams (kernels; not the XLA-op rows that span them), or on a CPU of the XLA Eigen
  threads."""
  with gzip.open(trace_path, 'rt') as f:
    events = json.load(f)['traceEvents']
  meta = [e for e in events if e.get('ph') == 'M']
  procs = {e['pid']: e['args']['name'] for e in meta if e.get('name') == 'process_name'}
  threads = {(e['pid'], e['tid']): e['args']['name'] for e in meta if e.get('name') == 'thread_name'}
  gpu = {p for p, n in procs.items() if 'gpu' in n.lower()}
  if gpu:
    keep = {k for k, n in threads.items() if k[0] in gpu and n.lower().startswith('stream')}
  else:
    keep = {k for k, n in threads.items() if 'eigen' in n.lower()}
  out = collections.defaultdict(lambda: [0, 0.0])
  for e in events:
    if e.get('ph') == 'X' and (e.get('pid'), e.get('tid')) in keep and 'dur' in e:
      out[e['name']][0] += 1
      out[e['name']][1] += float(e['dur'])
  return dict(out), sorted({f'{procs.get(k[0], k[0])}/{threads[k]}' for k in keep})


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--robots', type=int, default=10)
  p.add_argument('--batch', type=int, default=320)
  p.add_argument('--steps', type=int, default=30, help='control steps in the traced call')
  p.add_argument('--solver', default=physics.PhysicsConfig().solver, choices=['newton', 'cg'])
  p.add_argument('--iterations', type=int, default=physics.PhysicsConfig().iterations)
  p.add_argument('--ls-iterations', type=int, default=physics.PhysicsConfig().ls_iterations)
  p.add_argument('--substeps', type=int, default=physics.PhysicsConfig().substeps)
  p.add_argument('--impl', default=None, choices=['jax', 'warp'], help='default: physics.default_impl()')
  p.add_argument('--arena', default='corridor')
  p.add_argument('--layout', default=None, help='also every sensor of this layout (e.g. ch4)')
  p.add_argument(
    '--preset',
    default=None,
    metavar='NAME[:SETTING]',
    help="profile this preset's program instead (the physics flags above then do not apply; use --set)",
  )
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE', help='override of --preset')
  p.add_argument('--trials', type=int, default=5, help='trials of an evolve --preset')
  p.add_argument('--generations', type=int, default=1, help='generations in the traced call (evolve --preset)')
  p.add_argument('--updates', type=int, default=1, help='PPO updates in the traced call (train --preset)')
  p.add_argument('--top', type=int, default=25)
  p.add_argument('--out', default='runs/profile')
  args = p.parse_args(argv)
  quiet_warp()
  if args.preset:
    call, steps, facts = preset_program(args)
  else:
    call, steps, facts = physics_program(args)
  jax.block_until_ready(call())
  os.makedirs(args.out, exist_ok=True)
  with jax.profiler.trace(args.out, create_perfetto_trace=True):
    t0 = time.perf_counter()
    jax.block_until_ready(call())
    wall_us = 1e6 * (time.perf_counter() - t0)
  traces = sorted(
    glob.glob(os.path.join(args.out, '**', 'perfetto_trace.json.gz'), recursive=True), key=os.path.getmtime
  )
  if not traces:
    sys.exit(f'no Perfetto trace under {args.out}')
  per_name, procs = kernel_time(traces[-1])
  total = sum(us for _, us in per_name.values()) or 1.0
  rows = sorted(per_name.items(), key=lambda kv: -kv[1][1])
  table = [
    dict(kernel=k, calls=c, ms=round(us / 1e3, 3), share=round(us / total, 4), us_per_step=round(us / steps, 1))
    for k, (c, us) in rows
  ]
  print(f"{facts['what']}:")
  print(
    f'kernel time {total / 1e3:.1f} ms over {steps} control steps in a call of {wall_us / 1e3:.1f} ms wall '
    f'(busy {total / wall_us:.2f}; {", ".join(procs)})'
  )
  print(f'{"share":>6} {"ms":>9} {"calls":>6}  kernel')
  for r in table[: args.top]:
    print(f'{r["share"]:6.1%} {r["ms"]:9.2f} {r["calls"]:6d}  {r["kernel"][:110]}')
  summary = dict(
    device=jax.devices()[0].device_kind,
    versions=versions(),
    **{k: v for k, v in facts.items() if k != 'what'},
    steps=steps,
    kernel_ms=round(total / 1e3, 3),
    wall_ms=round(wall_us / 1e3, 3),
    busy=round(total / wall_us, 4),
    kernels=table[: max(args.top, 50)],
    trace=traces[-1],
    command='python ' + ' '.join(sys.argv),
  )
  with open(os.path.join(args.out, 'profile.json'), 'w') as f:
    json.dump(summary, f, indent=1)


def physics_program(args) -> tuple:
  """(call, control steps per call, facts) of bench_physics' rollout under the physics flags."""
  cfg = physics.PhysicsConfig(
    impl=args.impl,
    substeps=args.substeps,
    solver=args.solver,
    iterations=args.iterations,
    ls_iterations=args.ls_iterations,
    batch=args.batch,
  )
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.arena_config(args.arena), robots=args.robots))
  env = physics.Env(sc, cfg)
  sense = sensors.Sensors(env, sensors.SensorConfig(args.layout)) if args.layout else None
  n, b = args.robots, args.batch
  steps = rollout(env, n, b, args.steps, sense)

  def run(s):
    s, acc = steps(s)
    return s.flags, acc

  s0 = jax.block_until_ready(jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.key(0), b)))
  compiled = jax.jit(run).lower(s0).compile()
  facts = dict(
    what=f'{env.impl} N={n} B={b} {args.solver} {args.iterations}/{args.ls_iterations} substeps {args.substeps}',
    program='physics+sensors' if args.layout else 'physics',
    backend=env.impl,
    N=n,
    B=b,
    solver=args.solver,
    iterations=args.iterations,
    ls_iterations=args.ls_iterations,
    substeps=args.substeps,
    layout=args.layout,
  )
  return lambda: compiled(s0), args.steps, facts


def preset_program(args) -> tuple:
  """(call, control steps per call, facts) of a preset's program: ``--generations`` of an
  evolve preset's last stage (B = trials × λ × M scenes), or ``--updates`` PPO updates of a
  train preset (B = seeds × actors)."""
  from bench_evolve import lower_generations, stage_program
  from bench_ppo import lower_updates, ppo_program
  from mjxswarm.experiments import presets
  from mjxswarm.rl import train

  name, _, setting = args.preset.partition(':')
  setting = setting or None
  if presets.get(name).kind == 'evolve':
    config, stage, prog, state, key, params = stage_program(name, setting, args.set, args.trials)
    compiled = lower_generations(prog, state, key, params, args.generations).compile()
    b = config.trials * config.population * stage.evaluations
    impl, sc, ph, steps = prog.env.impl, stage.scene, stage.physics, stage.steps * args.generations
    call = lambda: compiled(state, jp.int32(0), key, params)
    extra = dict(T=stage.steps, generations=args.generations, trials=config.trials, population=config.population)
  else:
    config = train.apply_overrides(presets.preset(name, setting), args.set)
    env, trainer, state = ppo_program(config)
    compiled = lower_updates(trainer, state, args.updates).compile()
    b = config.seeds * config.ppo.actors
    impl, sc, ph = env.env.impl, config.task.scene, config.task.physics
    steps = config.ppo.horizon * args.updates
    call = lambda: compiled(state)
    extra = dict(updates=args.updates, seeds=config.seeds, actors=config.ppo.actors, horizon=config.ppo.horizon)
  facts = dict(
    what=f'{args.preset} {impl} N={sc.robots} B={b} {ph.solver} {ph.iterations}/{ph.ls_iterations} substeps {ph.substeps}',
    program=presets.get(name).kind,
    preset=name,
    setting=setting,
    backend=impl,
    N=sc.robots,
    B=b,
    solver=ph.solver,
    iterations=ph.iterations,
    ls_iterations=ph.ls_iterations,
    substeps=ph.substeps,
    **extra,
  )
  return call, steps, facts


if __name__ == '__main__':
  main()
