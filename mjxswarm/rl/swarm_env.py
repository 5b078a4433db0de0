"""The Ch7 swarm as a PPO environment (thesis Ch7 §7.2-§7.3, Algorithm 3).

:class:`SwarmEnv` wraps one scene (``Env`` + ``Sensors``) and the per-step Ch7 reward
(:mod:`mjxswarm.rl.rewards`) in the protocol of :mod:`mjxswarm.rl.ppo`: ``reset(key) -> (state,
obs (robots, 68))`` and ``step(state, action, key) -> (state, obs, reward (robots,), done,
info)``.  Every robot is an agent with its own observation; the policy is shared
(centralised training, decentralised execution).  An episode is ``episode_steps`` control
steps (Ch7 §7.2.1: 5000 = 166 s) and ends on that time limit (``info['truncated']``, so
PPO bootstraps).  The episode counter of the actor is part of the state, so reward setting
C switches at E_r_change inside the jitted training.

Physics that flags a scene (NaN, budget overflow: ``physics.ok``) ends its episode at once;
the step's reward is 0 and ``info['flagged']`` counts it, so it is reported in the training
metrics rather than averaged into the returns.

Restarts come from a pool (ours): ``SwarmState.start`` holds the next episode's physics
state, reward kernel state and obs.  ``prepare(state, key)`` redraws it; the learner calls
it once per rollout (``ppo.make_trainer``), so starts cost one ``mjx.forward`` per actor per
rollout (128 steps) instead of one per step, and ``step`` only selects the start where the
episode ended (under ``vmap`` over actors a restart is a select, never a branch).

The reward's :class:`~mjxswarm.rl.rewards.RewardParams` are the task's (constants of the
compiled program) unless the state carries its own, ``SwarmState.reward_params``
(:meth:`SwarmEnv.with_reward_params`, an input like any other leaf): then actors of one
program can train different reward settings (A-D, ``mjxswarm.rl.train.TrainConfig.settings``).
A restart keeps them.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jp
from flax import struct

from mjxswarm.config import check_choice, check_instance, check_int
from mjxswarm.sim import arenas, physics, scene as scene_lib, sensors
from mjxswarm.rl import rewards
from mjxswarm.measures.stepinfo import step_info


@dataclasses.dataclass(frozen=True)
class SwarmTask:
  """A swarm RL task.

  Attributes:
    scene: arena and robots (Ch7: 10 robots in a line along x, random headings).
    sensors: observation layout (Ch7: ``'ch7'``, 68 inputs).
    physics: physics options (``batch`` is set to the number of actors by ``make_env``).
    episode_steps: control steps per episode (5000).
    setting: reward setting (``rewards.SETTINGS``).
    reward_params: ``rewards.RewardParams`` (None: ``rewards.reward_params(setting)``).
  """

  scene: scene_lib.SceneConfig
  sensors: sensors.SensorConfig = sensors.SensorConfig('ch7')
  physics: physics.PhysicsConfig = physics.PhysicsConfig()
  episode_steps: int = 5000
  setting: str = 'D'
  reward_params: Any = None

  def __post_init__(self):
    check_instance('SwarmTask', 'scene', self.scene, scene_lib.SceneConfig)
    check_instance('SwarmTask', 'sensors', self.sensors, sensors.SensorConfig)
    check_instance('SwarmTask', 'physics', self.physics, physics.PhysicsConfig)
    check_choice('SwarmTask', 'setting', self.setting, rewards.SETTINGS)
    check_int('SwarmTask', 'episode_steps', self.episode_steps)
    if self.reward_params is None:
      object.__setattr__(self, 'reward_params', rewards.reward_params(self.setting))
    check_instance('SwarmTask', 'reward_params', self.reward_params, rewards.RewardParams, optional=True)


@struct.dataclass
class EpisodeStart:
  """The start of an episode: what ``reset`` computes, kept until an episode ends."""

  env: physics.EnvState
  reward: Any  # the reward kernel's initial state
  obs: jax.Array  # (robots, obs_size)


@struct.dataclass
class SwarmState:
  env: physics.EnvState
  reward: Any  # the reward kernel's windowed state
  t: jax.Array  # () int32 control steps in this episode
  episode: jax.Array  # () int32 episodes this actor has finished
  start: EpisodeStart  # where the next episode starts (``SwarmEnv.prepare``)
  # this actor's rewards.RewardParams, or None: the task's (no leaves, so a state without them
  # has the arrays, and a checkpoint the layout, that it had before this field existed)
  reward_params: Any = None


class SwarmEnv:
  """The protocol :func:`mjxswarm.rl.ppo.make_train` needs (with ``prepare``); pure methods."""

  action_size = 14

  def __init__(self, task: SwarmTask, actors: int = 1):
    self.task = task
    self.scene = scene_lib.build_scene(task.scene)
    if actors > 1:  # before Env: refuse a batch that cannot fit, before anything compiles
      physics.check_batch_memory(
        self.scene,
        task.physics,
        actors,
        f'SwarmEnv: {actors} parallel scenes (PPOConfig.actors × TrainConfig.seeds × settings, or evaluation episodes)',
        'reduce PPOConfig.actors, TrainConfig.seeds, the settings trained together or the episodes evaluated',
      )
    self.env = physics.Env(self.scene, dataclasses.replace(task.physics, batch=actors))
    self.sensors = sensors.Sensors(self.scene, task.sensors)
    self.robots = self.scene.robots

  def _observe(self, env_state):
    obs, parts = self.sensors.observe(env_state)
    return obs, step_info(self.env, env_state, parts)

  def _start(self, key) -> EpisodeStart:
    """A fresh episode start: placement, one ``mjx.forward``, sensors, reward kernel init."""
    env_state = self.env.reset(key)
    obs, info = self._observe(env_state)
    return EpisodeStart(env=env_state, reward=rewards.init(self.robots, info), obs=obs)

  def reset(self, key: jax.Array) -> tuple[SwarmState, jax.Array]:
    """``(state, obs)`` of a fresh episode.  Its pool start is a copy of this episode's start
    (no second ``mjx.forward``): without a ``prepare`` an ended episode replays its start."""
    s = self._start(key)
    state = SwarmState(env=s.env, reward=s.reward, t=jp.zeros((), jp.int32), episode=jp.zeros((), jp.int32), start=s)
    return state, s.obs

  def prepare(self, state: SwarmState, key: jax.Array) -> SwarmState:
    """``state`` with a fresh start for its next episode (``ppo`` calls it once per rollout,
    so every restart within one rollout starts from this one start)."""
    return state.replace(start=self._start(key))

  def with_reward_params(self, state: SwarmState, params: rewards.RewardParams) -> SwarmState:
    """``state`` rewarded with ``params`` (traced leaves) instead of the task's from now on, its
    restarts included.  ``params.window`` must be the task's (it fixes the reward state's shape)."""
    if params.window != self.task.reward_params.window:
      raise ValueError(
        f'SwarmEnv.with_reward_params: window={params.window}; allowed: the task\'s {self.task.reward_params.window}'
      )
    return state.replace(reward_params=params)

  def advance(self, state: SwarmState, action: jax.Array) -> tuple[SwarmState, jax.Array, jax.Array, jax.Array, dict]:
    """One control step that never restarts: ``(state, obs, reward, done, info)``.

    ``done`` (the time limit, or physics flagged the scene) counts a finished episode in
    ``state.episode``, but the state goes on; fixed-length evaluations use this.
    """
    env_state = self.env.step(state.env, action)
    obs, info = self._observe(env_state)
    params = self.task.reward_params if state.reward_params is None else state.reward_params
    rstate, reward, terms = rewards.step(state.reward, info, params, state.episode)
    ok = physics.ok(env_state)
    reward = jp.where(ok, reward, 0.0)
    t = state.t + 1
    done = (t >= self.task.episode_steps) | ~ok
    new = state.replace(env=env_state, reward=rstate, t=t, episode=state.episode + done.astype(jp.int32))
    out = dict(
      truncated=done & ok,
      final_obs=obs,
      flagged=(~ok).astype(jp.float32),
      **{k: jp.where(ok, jp.mean(v), 0.0) for k, v in terms.items() if k in ('r1', 'r2')},
    )
    return new, obs, reward, done, out

  def step(
    self, state: SwarmState, action: jax.Array, key: jax.Array
  ) -> tuple[SwarmState, jax.Array, jax.Array, jax.Array, dict]:
    """One control step; an ended episode restarts here from ``state.start`` (use
    ``PPOConfig(auto_reset=False)``), keeping the actor's episode counter, with the last obs
    in ``info['final_obs']``.  ``key`` is unused (restarts are drawn by ``prepare``)."""
    del key
    new, obs, reward, done, info = self.advance(state, action)
    return _restart(new, done), jp.where(done, state.start.obs, obs), reward, done, info


def _restart(state: SwarmState, done) -> SwarmState:
  """``state`` with its episode replaced by ``state.start`` where ``done`` (a select)."""

  def pick(fresh, now):
    return jax.tree.map(lambda a, b: jp.where(done, a, b), fresh, now)

  s = state.start
  return state.replace(
    env=physics.select(done, s.env, state.env), reward=pick(s.reward, state.reward), t=jp.where(done, 0, state.t)
  )


CH7_TERRAIN = dataclasses.replace(
  arenas.ROUGH_REGIONS['ch7'],
  region=(
    arenas.ROUGH_REGIONS['ch7'].region[2],
    arenas.ROUGH_REGIONS['ch7'].region[3],
    arenas.ROUGH_REGIONS['ch7'].region[0],
    arenas.ROUGH_REGIONS['ch7'].region[1],
  ),
)
"""§7.5's blocks, (Δh, ω) = (0.3, 1.0), in {−30 ≤ x ≤ 30, −10 ≤ y ≤ 150} as printed
(``arenas.ROUGH_REGIONS['ch7']``) with x and y swapped: the long side along +x, where the
robots walk (the ch7-line preset's docstring)."""

CH7_FIELDS = ('flat', 'rough', 'corridor')


def ch7_scene(robots: int = 10, field: str = 'corridor') -> scene_lib.SceneConfig:
  """Ch7 Fig 7.1's start, ``robots`` aligned along x with random headings, on ``field``:
  ``'flat'`` (the ch7-line preset: §7.2.1 and Fig 7.1 show no walls), ``'rough'`` (the block
  field of D′ and D″, :data:`CH7_TERRAIN`) or ``'corridor'`` (ours: walls, for test scenes
  whose robots meet them)."""
  check_choice('ch7_scene', 'field', field, CH7_FIELDS)
  placement = scene_lib.Placement(layout='line', spacing=1.0, heading_spread=3.141592653589793)
  if field == 'flat':
    arena = arenas.Flat()
  elif field == 'rough':
    arena = arenas.Rough(terrain=CH7_TERRAIN)
  else:
    arena = arenas.Corridor()
  return scene_lib.SceneConfig(arena=arena, robots=robots, placement=placement)
