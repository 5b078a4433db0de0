"""Renders an image strip of a gait from ``mjxswarm demo`` (or the hand-set tripod).

  python scripts/gait_strip.py --genome runs/demo/best_genome.npy --out docs/img/demo_gait.png
  python scripts/gait_strip.py --tripod --out docs/img/tripod_gait.png

One robot on the flat arena, the demo's controller, a frame every ``--every`` control steps
seen from the side with a tracking camera; prints the distance walked.
"""
import argparse

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.experiments import demo
from mjxswarm.sim import physics, render


def main():
  p = argparse.ArgumentParser(description=__doc__)
  g = p.add_mutually_exclusive_group(required=True)
  g.add_argument('--genome', help='a best_genome.npy from mjxswarm demo')
  g.add_argument('--tripod', action='store_true', help='the hand-set tripod gait')
  p.add_argument('--steps', type=int, default=150)
  p.add_argument('--every', type=int, default=15)
  p.add_argument('--out', required=True)
  args = p.parse_args()
  genome = demo.encode(demo.tripod_gait()) if args.tripod else np.load(args.genome)
  config = demo.DemoConfig(population=2, parents=1, impl='jax')  # batch hint only
  env = demo.build_env(config)
  ix = env.scene.index
  act = np.asarray(ix.act[0])
  lo, hi = (jp.asarray(ix.joint_range[0, :, k]) for k in (0, 1))
  per_step = env.scene.config.robot.max_joint_speed * physics.CONTROL_DT
  gait = demo.decode(jp.asarray(genome))

  @jax.jit
  def step(state):
    t_next = (state.step + 1).astype(jp.float32) * physics.CONTROL_DT
    target = jp.clip(demo.gait_angles(gait, t_next), lo, hi)
    command = jp.clip((target - state.data.act[act]) / per_step, -1.0, 1.0)
    return env.step(state, jp.concatenate([command[None], jp.ones((1, 2))], axis=1))

  state = jax.jit(env.reset)(jax.random.key(0))
  x0 = float(state.data.qpos[ix.root_qpos[0]])
  frames, heights = [], []
  with render.SwarmRenderer(env, width=400, height=300) as r:
    for k in range(args.steps + 1):
      if k % args.every == 0:
        frames.append(r.frame(state, camera='track:0', azimuth=90.0, elevation=-10.0, distance=1.6))
      heights.append(float(state.data.qpos[ix.root_qpos[0] + 2]))
      if k < args.steps:
        state = step(state)
  rows = [np.concatenate(frames[i:i + 4], axis=1) for i in range(0, len(frames) - len(frames) % 4, 4)]
  render.render_strip(rows, args.out, axis=0)
  dx = float(state.data.qpos[ix.root_qpos[0]]) - x0
  print(f'{args.out}: walked {dx:.2f} m in {args.steps / 30:.1f} s ({dx / (args.steps / 30):.2f} m/s); '
        f'torso height {min(heights):.3f}..{max(heights):.3f} m; flags {int(state.flags)}')


if __name__ == '__main__':
  main()
