"""Trains PPO (mjxswarm/rl/ppo.py) on the built-in pendulum swing-up and plots the learning curve.

  python scripts/ppo_pendulum.py --out docs/img/ppo_pendulum.png

Several seeds train in one program (``jax.vmap`` over keys of one jitted ``train``); the
plot shows each seed's mean return of the episodes finished in each update, their mean,
the return of uniform random actions and the "good policy" level (-200; about -150 is
near optimal for Gym's Pendulum-v1).  The settings are pendulum ones, not Table B.2's
(those are for 5000-step swarm episodes): γ 0.95, λ 0.95, ε 0.2, Adam 1e-3, 16 actors ×
64 steps, 10 epochs of 4 minibatches, 600k env steps per seed.  About a minute on a
2-core CPU.  It also prints the return of each trained policy without exploration noise.
"""

import argparse
import time

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.rl import pendulum, ppo

GOOD = -200.0


def config(steps: int) -> ppo.PPOConfig:
  return ppo.PPOConfig(
    horizon=64,
    actors=16,
    total_steps=steps,
    epochs=10,
    minibatch_size=256,
    lr=1e-3,
    gamma=0.95,
    gae_lambda=0.95,
    clip_eps=0.2,
  )


def random_return(env: pendulum.Pendulum, episodes: int = 1024) -> float:
  """Mean return of uniform random actions in [-1, 1]."""

  def episode(key):
    k0, k1 = jax.random.split(key)
    s, _ = env.reset(k0)

    def body(c, k):
      s, ret = c
      s, _, r, _, _ = env.step(s, jax.random.uniform(k, (env.agents, 1), minval=-1, maxval=1), k)
      return (s, ret + r), None

    (_, ret), _ = jax.lax.scan(body, (s, jp.zeros(env.agents)), jax.random.split(k1, env.max_steps))
    return ret.mean()

  return float(jax.jit(jax.vmap(episode))(jax.random.split(jax.random.key(123), episodes)).mean())


def greedy_return(cfg: ppo.PPOConfig, env: pendulum.Pendulum, net, obs_stats, episodes: int = 128) -> jax.Array:
  """Mean return of the trained policy's clipped mean action (no exploration noise)."""
  act = ppo.make_policy(cfg, env.action_size)

  def episode(key):
    s, obs = env.reset(key)

    def body(c, _):
      s, obs, ret = c
      s, obs, r, _, _ = env.step(s, act(net, obs_stats, obs), key)
      return (s, obs, ret + r), None

    (_, _, ret), _ = jax.lax.scan(body, (s, obs, jp.zeros(env.agents)), None, length=env.max_steps)
    return ret.mean()

  return jax.vmap(episode)(jax.random.split(jax.random.key(321), episodes)).mean()


def plot(steps, returns, random, path):
  import matplotlib

  matplotlib.use('Agg')
  import matplotlib.pyplot as plt

  fig, ax = plt.subplots(figsize=(7.2, 4.3), dpi=100)
  for i, r in enumerate(returns):
    ok = np.isfinite(r)
    ax.plot(steps[ok], r[ok], lw=0.8, alpha=0.45, label='seeds' if i == 0 else None)
  ok = np.isfinite(returns).all(0)
  ax.plot(steps[ok], returns[:, ok].mean(0), color='k', lw=2, label=f'mean of {len(returns)} seeds')
  ax.axhline(random, color='tab:red', ls='--', lw=1, label=f'random actions ({random:.0f})')
  ax.axhline(GOOD, color='tab:green', ls=':', lw=1.2, label=f'good policy ({GOOD:.0f})')
  ax.set_xlabel('environment steps')
  ax.set_ylabel('episode return (200 steps)')
  ax.set_title('PPO on the pendulum swing-up (mjxswarm.rl.ppo)')
  ax.legend(loc='lower right', fontsize=8)
  ax.grid(alpha=0.3)
  fig.tight_layout()
  fig.savefig(path)
  plt.close(fig)


def main():
  p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  p.add_argument('--out', default='docs/img/ppo_pendulum.png')
  p.add_argument('--seeds', type=int, default=3)
  p.add_argument('--steps', type=int, default=600_000, help='env steps per seed')
  args = p.parse_args()
  env = pendulum.Pendulum()
  cfg = config(args.steps)
  train = jax.jit(jax.vmap(ppo.make_train(cfg, env)))
  keys = jax.random.split(jax.random.key(0), args.seeds)
  t0 = time.time()
  compiled = train.lower(keys).compile()
  t1 = time.time()
  state, metrics = compiled(keys)
  returns = np.asarray(jax.block_until_ready(metrics['episode_return']))  # (seeds, updates)
  t2 = time.time()
  steps = (np.arange(cfg.updates) + 1) * cfg.horizon * cfg.actors
  random = random_return(env)
  plot(steps, returns, random, args.out)
  final = [r[np.isfinite(r)][-3:].mean() for r in returns]
  greedy = jax.jit(jax.vmap(lambda n, o: greedy_return(cfg, env, n, o)))(state.net, state.obs_stats)
  print(f'compile {t1 - t0:.1f} s, train {t2 - t1:.1f} s ({args.seeds} seeds × {cfg.updates} updates)')
  print(
    f'random actions {random:.0f}; final return per seed (last 3 evaluations): ' + ', '.join(f'{f:.0f}' for f in final)
  )
  print(
    'trained policy without noise (mean action, 128 episodes) per seed: ' + ', '.join(f'{float(g):.0f}' for g in greedy)
  )
  print(f'wrote {args.out}')


if __name__ == '__main__':
  main()
