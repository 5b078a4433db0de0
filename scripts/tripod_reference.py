"""The hand-set alternating tripod (``mjxswarm.experiments.demo.tripod_gait``) on the flat arena, recorded
like ``evolve_media.py record`` does, as a reference for how steady a torso this robot can
have while walking (its roll/pitch spread is the yardstick for an evolved gait's).

  python scripts/tripod_reference.py --steps 1000 --freq 2.0 --out /tmp/tripod.npz
  python scripts/evolve_media.py trace /tmp/tripod.npz runs/exp0/best_s0.npz --out trace.png

Open loop: each 30 Hz step commands the servo velocity that moves its set-point onto the
sine's next angle (``demo.make_gait_step``, as the demo's evaluation), one robot facing +x, no sensors.
"""
import argparse
import json

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.experiments import demo


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--steps', type=int, default=1000)
  p.add_argument('--freq', type=float, default=2.0, help='gait frequency (Hz)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--impl', choices=['jax', 'warp'], default=None)
  p.add_argument('--out', required=True, metavar='FILE.npz')
  args = p.parse_args(argv)
  env = demo.build_env(demo.DemoConfig(population=2, parents=1, impl=args.impl))
  gait, gait_step = demo.tripod_gait(freq=args.freq), demo.make_gait_step(env)

  def run(key):
    start = env.reset(key)
    def control(state, _):
      state = gait_step(gait, state)
      return state, state.data.qpos
    state, qs = jax.lax.scan(control, start, None, length=args.steps)
    return jp.concatenate([start.data.qpos[None], qs]), state.flags

  qpos, flags = jax.jit(run)(jax.random.key(args.seed))
  qpos, flags = np.asarray(qpos), int(flags)
  np.savez_compressed(args.out, qpos=qpos, leds=np.zeros((len(qpos), 1, 2), bool),
                      terms=json.dumps({}), flags=flags)
  print(json.dumps(dict(out=args.out, steps=args.steps, freq=args.freq, flags=flags,
                        x_end=float(qpos[-1, 0]), y_end=float(qpos[-1, 1]))))


if __name__ == '__main__':
  main()
