"""Re-evaluation of trained PPO policies (Ch7 §7.3.4): the deterministic policy (clipped mean
action) of each of P policies in E fresh episodes that never restart inside, with the swarm
measurement factors (:mod:`mjxswarm.measures.swarm_metrics`) at every step, as one compiled
program per (task, PPO config, P, E, steps) whose policies are its arguments.  The analysis
layer (``mjxswarm.analysis.evaluate.reevaluate_policies``, ``mjxswarm analyze evaluate``) builds
its tables and figures on it."""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Sequence

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm import config as config_lib, sharding
from mjxswarm.rl import ppo, swarm_env
from mjxswarm.rl.train import TrainConfig, stack_params

EVALUATION_PROGRAMS: Dict[str, Callable] = {}
"""Compiled re-evaluation programs by (task, PPO config, policies, episodes, steps): the
policies' parameters are arguments, so every run of that shape shares one."""


def _episode(env: swarm_env.SwarmEnv, act: Callable, steps: int, per_step: Callable) -> Callable:
  """``(net, obs_stats, key, params) -> (start, out)``: one episode of the deterministic policy
  from the reset of ``key`` that never restarts inside; ``out`` holds per step the swarm's mean
  reward, r1, r2 and ``per_step(state)``, and ``flagged`` (whether physics flagged the scene)."""

  def run(net, obs_stats, k, params):
    start, obs = env.reset(k)
    if params is not None:  # the policy's reward setting (else the task's)
      start = env.with_reward_params(start, params)

    def body(carry, _):
      state, obs, flagged = carry
      state, obs, reward, _, info = env.advance(state, act(net, obs_stats, obs))
      out = dict(reward=reward.mean(), r1=info['r1'], r2=info['r2'], **per_step(state))
      return (state, obs, flagged | (info['flagged'] > 0)), out

    (_, _, flagged), out = jax.lax.scan(body, (start, obs, jp.asarray(False)), None, length=steps)
    return start, dict(out, flagged=flagged)

  return run


def _evaluation_program(
  config: TrainConfig, task: swarm_env.SwarmTask, policies: int, episodes: int, steps: int
) -> Callable:
  from mjxswarm.measures import swarm_metrics  # pylint: disable=import-outside-toplevel

  cache_key = repr((task, config.ppo, policies, episodes, steps))
  if cache_key in EVALUATION_PROGRAMS:
    return EVALUATION_PROGRAMS[cache_key]
  env = swarm_env.SwarmEnv(task, actors=policies * episodes)  # the batch Warp's budgets are sized for
  torso = env.scene.index.torso_body

  def factors(state):
    xy = state.env.data.xpos[torso][:, :2]
    f = swarm_metrics.swarm_factors(xy)
    return dict(xy=xy, n_largest_cluster=f.n_largest_cluster, mean_x=f.mean_x, d_major=f.d_major, d_minor=f.d_minor)

  episode = _episode(env, ppo.make_policy(config.ppo, env.action_size), steps, factors)

  def program(nets, stats, keys, params):  # (policies, episodes) in one flat vmap
    take = lambda tree, i: jax.tree.map(lambda x: x[i], tree)
    one = lambda p, e: episode(take(nets, p), take(stats, p), keys[e], take(params, p))[1]
    return sharding.vmap_product(one, (policies, keys.shape[0]))

  program = jax.jit(program)
  EVALUATION_PROGRAMS[cache_key] = program
  return program


def evaluate_policy(
  config: TrainConfig,
  net: Any,
  obs_stats: ppo.ObsStats,
  key: jax.Array,
  episodes: int = 50,
  steps: Optional[int] = None,
  rough: bool = False,
  setting: Optional[str] = None,
) -> dict:
  """Re-evaluation of a trained policy (Ch7 §7.3.4: 50 episodes): the deterministic policy
  (clipped mean action) in ``episodes`` fresh episodes, with the swarm measurement factors
  at every step.  Returns numpy arrays: ``xy`` (E, T, N, 2), ``n_largest_cluster``,
  ``mean_x``, ``d_major``, ``d_minor``, ``reward``, ``r1``, ``r2`` (E, T), ``flagged`` (E,).
  An episode never restarts inside (``SwarmEnv.advance``): its last step, the time limit
  when ``steps`` is the episode length, is recorded as it ended, and a flagged scene goes
  on flagged.  ``setting``: the reward setting (one of ``config.settings``; None: the
  task's).  One policy of :func:`evaluate_policies`."""
  one = evaluate_policies(
    config,
    *jax.tree.map(lambda x: x[None], (net, obs_stats)),
    key,
    episodes,
    steps,
    rough,
    None if setting is None else [setting],
  )
  return {k: v[0] for k, v in one.items()}


def evaluate_policies(
  config: TrainConfig,
  nets: Any,
  obs_stats: ppo.ObsStats,
  key: jax.Array,
  episodes: int = 50,
  steps: Optional[int] = None,
  rough: bool = False,
  settings: Optional[Sequence[str]] = None,
) -> dict:
  """:func:`evaluate_policy` of P stacked policies (``nets`` and ``obs_stats`` with a leading
  policy axis: seeds of a run, trained and untrained) in one program, every policy on the same
  ``episodes`` placements (``key``): the arrays gain a leading P axis.  ``settings``: each
  policy's reward setting (of :attr:`TrainConfig.training_settings`), needed for a config with
  ``settings``; None, or the task's own setting throughout, rewards with the task's params (the
  single-setting program)."""
  task = config.rough_task if (rough and config.rough_task is not None) else config.task
  steps = task.episode_steps if steps is None else steps
  config_lib.check_int('evaluate_policies', 'episodes', episodes)
  config_lib.check_int(
    'evaluate_policies',
    'steps',
    steps,
    note=f' (at most the episode length {task.episode_steps})',
    high=task.episode_steps,
  )
  policies = jax.tree.leaves(nets)[0].shape[0]
  params = _policy_reward_params(config, settings, policies)
  program = _evaluation_program(config, task, policies, episodes, steps)
  out = program(nets, obs_stats, jax.random.split(key, episodes), params)
  return jax.tree.map(np.asarray, out)


RECORD_PROGRAMS: Dict[str, Callable] = {}
"""Compiled one-episode recordings by (task, PPO config, steps); the policy is an argument."""


def _record_program(config: TrainConfig, task: swarm_env.SwarmTask, steps: int) -> Callable:
  cache_key = repr((task, config.ppo, steps))
  if cache_key in RECORD_PROGRAMS:
    return RECORD_PROGRAMS[cache_key]
  env = swarm_env.SwarmEnv(task, actors=1)
  pose = lambda state: dict(qpos=state.env.data.qpos, leds=state.env.leds)
  episode = _episode(env, ppo.make_policy(config.ppo, env.action_size), steps, pose)

  def run(net, obs_stats, k, params):
    start, out = episode(net, obs_stats, k, params)
    first = pose(start)  # the reset state, before the first step
    return dict(out, **{key: jp.concatenate([first[key][None], out[key]]) for key in first})

  program = jax.jit(run)
  RECORD_PROGRAMS[cache_key] = program
  return program


def record_policy(
  config: TrainConfig,
  net: Any,
  obs_stats: ppo.ObsStats,
  key: jax.Array,
  steps: Optional[int] = None,
  rough: bool = False,
  setting: Optional[str] = None,
) -> dict:
  """One episode of a policy (one seed's ``net`` and ``obs_stats``, no seed axis) recorded for
  pictures and videos: the deterministic policy of :func:`evaluate_policy` on the placement of
  ``key``.  Returns numpy arrays: ``qpos`` (T+1, nq) and ``leds`` (T+1, N, 2) from the reset
  on, ``reward``, ``r1``, ``r2`` (T,) and ``flagged`` (whether physics flagged the scene)."""
  task = config.rough_task if (rough and config.rough_task is not None) else config.task
  steps = task.episode_steps if steps is None else steps
  config_lib.check_int(
    'record_policy', 'steps', steps, note=f' (at most the episode length {task.episode_steps})', high=task.episode_steps
  )
  params = _policy_reward_params(config, None if setting is None else [setting], 1)
  if params is not None:
    params = jax.tree.map(lambda x: x[0], params)
  out = _record_program(config, task, steps)(net, obs_stats, key, params)
  return jax.tree.map(np.asarray, out)


def _policy_reward_params(config: TrainConfig, settings: Optional[Sequence[str]], policies: int):
  """The stacked RewardParams of ``policies`` policies of ``settings`` (None: the task's)."""
  if settings is None:
    if config.settings:
      raise ValueError(
        f'evaluate_policies: the config trains settings {config.setting_label}; '
        f'give settings=, one of {list(config.settings)} per policy'
      )
    return None
  settings = list(settings)
  if len(settings) != policies:
    raise ValueError(f'evaluate_policies: settings has {len(settings)} names for {policies} policies; give one each')
  for s in settings:
    config_lib.check_choice('evaluate_policies', 'settings[...]', s, list(config.settings or (config.task.setting,)))
  if not config.settings:
    return None  # the task's own setting: its params are the program's constants
  return stack_params([config.reward_params_of(s) for s in settings])
