"""The hand-set alternating tripod of the demo's sine controller (``demo.tripod_genome``) on
the flat arena, recorded with ``mjxswarm analyze record``'s arrays (qpos, leds, terms, flags;
the demo preset's config, no recipe), as a reference for how steady a torso this robot can
have while walking (its roll/pitch spread is the yardstick for an evolved gait's).

  python scripts/tripod_reference.py --steps 1000 --freq 2.0 --out /tmp/tripod.npz
  mjxswarm analyze figures --recording /tmp/tripod.npz --preset demo --set steps=1000 --out /tmp/tripod

Open loop: each 30 Hz step commands the servo velocity that moves its set-point onto the
sine's next angle (``controllers.make_sine``), one robot facing +x.
"""

import argparse
import json

import numpy as np

from mjxswarm.evo import controllers
from mjxswarm.evo import program
from mjxswarm.experiments import demo


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--steps', type=int, default=1000)
  p.add_argument('--freq', type=float, default=2.0, help='gait frequency (Hz)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--impl', choices=['jax', 'warp'], default=None)
  p.add_argument('--out', required=True, metavar='FILE.npz')
  args = p.parse_args(argv)
  config = demo.make_config(steps=args.steps, impl=args.impl)
  genome = demo.tripod_genome(config, controllers.OscillatorConfig(freq=args.freq, swing=0.55, ramp_steps=0))
  out = demo.walk(program.Replay(config), genome, seed=args.seed)
  qpos = out['qpos']
  np.savez_compressed(args.out, qpos=qpos, leds=out['leds'], terms=json.dumps(out['terms']), flags=out['flags'])
  print(
    json.dumps(
      dict(
        out=args.out,
        steps=args.steps,
        freq=args.freq,
        flags=out['flags'],
        x_end=float(qpos[-1, 0]),
        y_end=float(qpos[-1, 1]),
      )
    )
  )


if __name__ == '__main__':
  main()
