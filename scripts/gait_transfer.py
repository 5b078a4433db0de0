"""Does a gait survive a cheaper solver?  Re-runs gaits under several solver settings.

  python scripts/gait_transfer.py --genome runs/demo/best_genome.npy

Runs the hand-set tripod and the given evolved genome (from ``mjxswarm demo``) for 5 s on
the flat arena under each (solver, iterations, ls_iterations) and prints the forward and
lateral distance.  A setting whose physics changes the outcome of a gait that works under
the reference is too coarse to evolve in (docs/benchmarks.md, "gait check").
"""
import argparse

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.sim import arenas, physics, scene
from mjxswarm.experiments import demo

SETTINGS = (('newton', 4, 6), ('newton', 3, 5), ('newton', 2, 4), ('cg', 4, 6), ('cg', 8, 8))


def main():
  p = argparse.ArgumentParser(description=__doc__)
  p.add_argument('--genome', required=True, help='best_genome.npy from mjxswarm demo')
  p.add_argument('--steps', type=int, default=150)
  p.add_argument('--impl', default='jax', choices=['jax', 'warp'])
  args = p.parse_args()
  genomes = jp.stack([jp.asarray(demo.encode(demo.tripod_gait())), jp.asarray(np.load(args.genome))])
  placement = scene.Placement(heading=0.0, heading_spread=0.0, jitter=0.0)
  s = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement))
  keys = jax.random.split(jax.random.key(0), 2)
  for solver, it, ls in SETTINGS:
    env = physics.Env(s, physics.PhysicsConfig(impl=args.impl, solver=solver, iterations=it,
                                               ls_iterations=ls, batch=2))
    out = jax.jit(jax.vmap(demo.make_evaluate(env, args.steps)))(genomes, keys)
    f, l, ok = (np.asarray(out[k]) for k in ('forward', 'lateral', 'ok'))
    print(f'{solver} {it}/{ls}: tripod {f[0]:+.2f} m forward ({l[0]:+.2f} lateral) | '
          f'evolved {f[1]:+.2f} m forward ({l[1]:+.2f} lateral) | ok {ok.tolist()}', flush=True)


if __name__ == '__main__':
  main()
