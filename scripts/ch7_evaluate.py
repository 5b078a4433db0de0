"""Re-evaluates a trained ch7-line policy (Ch7 §7.3.4): 50 episodes by default, the swarm
measurement factors over time, Fig 7.7/7.8-like PNGs and a JSON summary.

  python scripts/ch7_evaluate.py runs/ch7-line-D --setting D --seed-index 0 --episodes 50 \
      [--set episode_steps=1000 ...]   # the same --set values as the training run

Writes <run>/eval/{trajectories.png, factors.png, factors.json}.
"""

import argparse
import json
import pathlib

import jax

from mjxswarm.rl import train
from mjxswarm.experiments import presets


def main():
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('run')
  p.add_argument('--setting', default='D')
  p.add_argument('--seeds', type=int, default=None, help='as in the training run')
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--seed-index', type=int, default=0, help='which trained seed to evaluate')
  p.add_argument('--episodes', type=int, default=50)
  p.add_argument('--steps', type=int, default=None)
  p.add_argument('--rough', action='store_true', help="D'' : evaluate on the rough task")
  args = p.parse_args()
  config = presets.ch7_line(args.setting)
  if args.seeds is not None:
    import dataclasses

    config = dataclasses.replace(config, seeds=args.seeds)
  config = train.apply_overrides(config, args.set)
  state = train.load_run(config, args.run)
  pick = lambda x: x[args.seed_index]
  res = train.evaluate_policy(
    config,
    jax.tree.map(pick, state.net),
    jax.tree.map(pick, state.obs_stats),
    jax.random.key(123),
    episodes=args.episodes,
    steps=args.steps,
    rough=args.rough,
  )
  out = pathlib.Path(args.run) / 'eval'
  paths = train.plot_evaluation(res, out, title=f'ch7-line {args.setting}')
  last = {
    k: dict(mean=float(res[k][:, -1].mean()), std=float(res[k][:, -1].std()))
    for k in ('n_largest_cluster', 'mean_x', 'd_major', 'd_minor')
  }
  summary = dict(
    episodes=args.episodes,
    steps=int(res['xy'].shape[1]),
    flagged=int(res['flagged'].sum()),
    final=last,
    mean_reward=float(res['reward'].mean()),
    mean_r1=float(res['r1'].mean()),
    mean_r2=float(res['r2'].mean()),
  )
  (out / 'factors.json').write_text(json.dumps(summary, indent=2))
  print(json.dumps(summary), *map(str, paths))


if __name__ == '__main__':
  main()
