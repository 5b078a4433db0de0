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

SETTINGS = (
  ('newton', 5, 5),
  ('newton', 4, 6),
  ('newton', 3, 5),
  ('newton', 2, 4),
  ('cg', 4, 6),
  ('cg', 6, 6),
  ('cg', 8, 8),
  ('cg', 12, 8),
)


def _setting(text: str) -> tuple:
  parts = text.split(':')
  if len(parts) not in (3, 4):
    raise ValueError(text)
  return (parts[0],) + tuple(int(x) for x in parts[1:])


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--genome', required=True, help='best_genome.npy from mjxswarm demo')
  p.add_argument('--steps', type=int, default=150)
  p.add_argument('--impl', default='jax', choices=['jax', 'warp'])
  p.add_argument(
    '--settings',
    nargs='+',
    default=None,
    metavar='SOLVER:IT:LS[:SUB]',
    help='instead of the built-in list, e.g. cg:16:8 or newton:5:5:1 (SUB physics substeps per control step)',
  )
  args = p.parse_args(argv)
  evolved = np.load(args.genome)
  settings = SETTINGS
  if args.settings:
    try:
      settings = [_setting(s) for s in args.settings]
    except (IndexError, ValueError):
      p.error(f'--settings {args.settings}: expected SOLVER:ITERATIONS:LS_ITERATIONS[:SUBSTEPS] items, e.g. cg:16:8')
  for solver, it, ls, *sub in settings:
    subs = [f'physics.substeps={sub[0]}'] if sub else []
    config = demo.make_config(
      steps=args.steps,
      impl=args.impl,
      overrides=[f'physics.solver={solver}', f'physics.iterations={it}', f'physics.ls_iterations={ls}'] + subs,
    )
    replay = program.Replay(config)
    tri, evo = (demo.walk(replay, g) for g in (demo.tripod_genome(config), evolved))
    print(
      f"{solver} {it}/{ls}{', ' + str(sub[0]) + ' substeps' if sub else ''}: tripod {tri['terms']['forward']:+.2f} m forward ({tri['terms']['lateral']:+.2f} "
      f"lateral) | evolved {evo['terms']['forward']:+.2f} m forward ({evo['terms']['lateral']:+.2f} lateral) | "
      f"flags {[tri['flags'], evo['flags']]}",
      flush=True,
    )


if __name__ == '__main__':
  main()
