"""Where a control step's time goes: a ``jax.profiler`` trace of the physics rollout (or the
physics + sensors rollout) of ``bench_physics.py``, reduced to a table of the top kernels.

  python scripts/profile_physics.py --robots 10 --batch 320 --steps 30 --out runs/profile
  python scripts/profile_physics.py --robots 10 --batch 320 --solver cg --iterations 12 --ls-iterations 8

The trace (Perfetto JSON, ``--out``/``*.trace.json.gz``; open it in ui.perfetto.dev) is
reduced to kernel time per kernel name (GPU streams; on a CPU, the XLA ops), summed over the
timed call: calls, total ms, share of the kernel time, µs per control step.  On a GPU the rows
are the kernels of the streams (they do not overlap on one stream); on a CPU they are the
XLA thunks, which nest (a ``while`` row contains its body's rows), so shares there are rough.  The table goes to
stdout and ``--out``/``profile.json``.
"""

import argparse
import collections
import glob
import gzip
import json
import os
import sys

import jax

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
  p.add_argument('--top', type=int, default=25)
  p.add_argument('--out', default='runs/profile')
  args = p.parse_args(argv)
  quiet_warp()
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
  jax.block_until_ready(compiled(s0))
  os.makedirs(args.out, exist_ok=True)
  with jax.profiler.trace(args.out, create_perfetto_trace=True):
    jax.block_until_ready(compiled(s0))
  traces = sorted(
    glob.glob(os.path.join(args.out, '**', 'perfetto_trace.json.gz'), recursive=True), key=os.path.getmtime
  )
  if not traces:
    sys.exit(f'no Perfetto trace under {args.out}')
  per_name, procs = kernel_time(traces[-1])
  total = sum(us for _, us in per_name.values()) or 1.0
  rows = sorted(per_name.items(), key=lambda kv: -kv[1][1])
  table = [
    dict(kernel=k, calls=c, ms=round(us / 1e3, 3), share=round(us / total, 4), us_per_step=round(us / args.steps, 1))
    for k, (c, us) in rows
  ]
  print(f'{env.impl} N={n} B={b} {args.solver} {args.iterations}/{args.ls_iterations} substeps {args.substeps}: ')
  print(f'kernel time {total / 1e3:.1f} ms over {args.steps} control steps ({", ".join(procs)})')
  print(f'{"share":>6} {"ms":>9} {"calls":>6}  kernel')
  for r in table[: args.top]:
    print(f'{r["share"]:6.1%} {r["ms"]:9.2f} {r["calls"]:6d}  {r["kernel"][:110]}')
  summary = dict(
    device=jax.devices()[0].device_kind,
    versions=versions(),
    backend=env.impl,
    N=n,
    B=b,
    steps=args.steps,
    solver=args.solver,
    iterations=args.iterations,
    ls_iterations=args.ls_iterations,
    substeps=args.substeps,
    layout=args.layout,
    kernel_ms=round(total / 1e3, 3),
    kernels=table[: max(args.top, 50)],
    trace=traces[-1],
    command='python ' + ' '.join(sys.argv),
  )
  with open(os.path.join(args.out, 'profile.json'), 'w') as f:
    json.dump(summary, f, indent=1)


if __name__ == '__main__':
  main()
