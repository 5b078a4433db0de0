"""Renders an image strip of a gait of the demo's sine controller (an evolved genome or the
hand-set tripod): one robot on the flat arena, a side view tracking it, a frame every
``--every`` control steps; prints the distance walked.

  python scripts/gait_strip.py --genome runs/demo/best_genome.npy --out docs/img/demo_gait.png
  python scripts/gait_strip.py --tripod --out docs/img/tripod_gait.png
"""

import argparse

import numpy as np

from mjxswarm.experiments import demo


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  g = p.add_mutually_exclusive_group(required=True)
  g.add_argument('--genome', help='a best_genome.npy from mjxswarm demo')
  g.add_argument('--tripod', action='store_true', help='the hand-set tripod gait')
  p.add_argument('--steps', type=int, default=150)
  p.add_argument('--every', type=int, default=15)
  p.add_argument('--impl', choices=['jax', 'warp'], default='jax')
  p.add_argument('--out', required=True)
  args = p.parse_args(argv)
  config = demo.make_config(steps=args.steps, impl=args.impl)
  genome = demo.tripod_genome(config) if args.tripod else np.load(args.genome)
  out = demo.gait_strip(config, genome, args.out, every=args.every)
  dx, seconds = out['terms']['forward'], args.steps / 30
  print(
    f'{args.out}: walked {dx:.2f} m in {seconds:.1f} s ({dx / seconds:.2f} m/s); torso height '
    f"{out['torso_z'][0]:.3f}..{out['torso_z'][1]:.3f} m; flags {out['flags']}"
  )


if __name__ == '__main__':
  main()
