"""A hand-set genome of the Ch3 controller (``ch3-step``, any setting): every perceptron output
``tanh(w · cos(heading))``, i.e. about 1 for a robot facing within ±π/4 of +x, so each joint
follows the tripod oscillator at (nearly) full amplitude and the LEDs are on.  No steering,
no sensing: the yardstick for how far and how fast the Ch3 oscillator can carry a robot, and
a check that Env-2's robots can reach the step within T (docs/results/ch3.md, "Reaching the
step").  A diagnostic, never an initial population of a reported run.

  python scripts/ch3_full_oscillator.py --out /tmp/ch3/full_osc.npy
  mjxswarm analyze evaluate /tmp/ch3/full_osc.npy --preset ch3-step --setting A --evaluations 8 --out /tmp/ch3/eval
"""

import argparse
import os

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.experiments import presets
from mjxswarm.sim import sensors


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--weight', type=float, default=3.0, help='w: the weight of cos(heading) on every output')
  p.add_argument('--setting', default='A', help='the ch3-step setting whose controller shape is used')
  p.add_argument('--out', required=True, metavar='FILE.npy')
  args = p.parse_args(argv)
  controller = presets.preset('ch3-step', args.setting).make_controller()
  params = controller.init(jax.random.key(0))
  kernel = params['params']['perceptron']['kernel']
  cos_input = sensors.layout_slices('ch3')['compass'][0] + 1  # (sin, cos) of the heading
  kernel = jp.zeros_like(kernel).at[cos_input, :].set(args.weight)
  genome = np.asarray(controller.flatten({'params': {'perceptron': {'kernel': kernel}}}), np.float32)
  os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
  np.save(args.out, genome[None])
  print(f'{args.out}: 1 genome of {genome.size} (ch3-step {args.setting}), weight {args.weight} on input {cos_input}')


if __name__ == '__main__':
  main()
