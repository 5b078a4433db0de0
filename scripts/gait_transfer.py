"""Does a gait survive a cheaper solver?  Re-runs gaits under several solver settings.

  python scripts/gait_transfer.py --genome runs/demo/best_genome.npy

Runs the hand-set tripod and the given evolved genome (from ``mjxswarm demo``) for 5 s on
the flat arena under each (solver, iterations, ls_iterations) and prints the forward and
lateral distance.  A setting whose physics changes the outcome of a gait that works under
the reference is too coarse to evolve in (docs/benchmarks.md, "gait check").
"""

import argparse

import numpy as np

from mjxswarm.evo import program
from mjxswarm.experiments import demo
from solver_checks import parse_setting

SETTINGS = ('newton:5:5', 'newton:4:6', 'newton:3:5', 'newton:2:4', 'cg:4:6', 'cg:6:6', 'cg:8:8', 'cg:12:8')


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--genome', required=True, help='best_genome.npy from mjxswarm demo')
  p.add_argument('--steps', type=int, default=150)
  p.add_argument('--impl', default='jax', choices=['jax', 'warp'])
  p.add_argument(
    '--settings',
    nargs='+',
    default=list(SETTINGS),
    metavar='SOLVER:IT:LS[:SUB]',
    help='instead of the built-in list, e.g. cg:16:8 or newton:5:5:1 (SUB physics substeps per control step)',
  )
  args = p.parse_args(argv)
  try:
    settings = [parse_setting(s) for s in args.settings]
  except ValueError as e:
    p.error(str(e))
  evolved = np.load(args.genome)
  for phys in settings:
    config = demo.make_config(
      steps=args.steps,
      impl=args.impl,
      overrides=[
        f'physics.solver={phys.solver}',
        f'physics.iterations={phys.iterations}',
        f'physics.ls_iterations={phys.ls_iterations}',
        f'physics.substeps={phys.substeps}',
      ],
    )
    replay = program.Replay(config)
    tri, evo = (demo.walk(replay, g) for g in (demo.tripod_genome(config), evolved))
    print(
      f"{phys.solver} {phys.iterations}/{phys.ls_iterations}, {phys.substeps} substeps: tripod "
      f"{tri['terms']['forward']:+.2f} m forward ({tri['terms']['lateral']:+.2f} "
      f"lateral) | evolved {evo['terms']['forward']:+.2f} m forward ({evo['terms']['lateral']:+.2f} lateral) | "
      f"flags {[tri['flags'], evo['flags']]}",
      flush=True,
    )


if __name__ == '__main__':
  main()
