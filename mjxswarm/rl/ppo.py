"""Proximal policy optimisation in pure JAX + optax, the whole run inside one ``lax.scan``.

The learner of Ch7 (§7.1 Eq 7.2-7.3, §7.3.1 Fig 7.3, §7.3.2 Eq 7.4 and Algorithm 3,
parameters Table B.2).  It knows nothing about robots: an environment is anything with

* ``action_size: int``,
* ``reset(key) -> (env_state, obs)`` with ``obs`` of shape ``(agents, obs_size)``,
* ``step(env_state, action, key) -> (env_state, obs, reward, done, info)`` with ``action``
  ``(agents, action_size)`` in [-1, 1], ``reward`` ``(agents,)``, ``done`` a scalar bool
  (the episode of the whole env ended: all its agents restart together) and ``info`` a
  dict.  ``info['truncated']`` (scalar bool, optional) says the episode ended on a time
  limit, so the learner bootstraps from V(last obs) instead of treating it as terminal;
  every other scalar-or-array entry of ``info`` is averaged over the rollout and logged,
* optionally ``prepare(env_state, key) -> env_state``, called once per update before the
  rollout (vmapped over actors, fresh keys): an env that restarts its own episodes
  (``PPOConfig.auto_reset=False``) draws the next episodes' starts there instead of in every
  ``step`` (:class:`mjxswarm.rl.swarm_env.SwarmEnv` does).

An env with several agents (a swarm of robots) gives several samples per step; they share
one policy and each acts on its own observation: centralised training, decentralised
execution (§7.3.2).  Which samples are learnt from is ``PPOConfig.agent_sampling``:
``'one'`` follows Algorithm 3 (one randomly chosen agent per actor, re-chosen when its
episode ends), ``'all'`` learns from every agent.

The defaults follow the thesis and the implementation it used (PFRL's MuJoCo PPO, which
the thesis names in §7.3.2); what neither fixes is marked "(ours)".  ``make_train(config,
env)`` builds ``train(key, params=None) -> (TrainState, metrics)``, jittable once and
vmappable over seeds (``jax.vmap(train)(keys)``) and over the sweepable numbers in
:class:`PPOParams` (``jax.vmap(train, in_axes=(None, 0))``).  The actor-critic networks and
the observation statistics are :mod:`mjxswarm.rl.networks` (re-exported here).

:class:`mjxswarm.rl.pendulum.Pendulum` is a tiny test task (Gym's ``Pendulum-v1`` in JAX, several
independent pendulums per env) with a known good return, used by the tests and by
``scripts/ppo_pendulum.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Callable, List, NamedTuple, Optional, Protocol, Sequence, Tuple

import jax
import jax.numpy as jp
import optax
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import MAX_LAYER_WIDTH, check_bool, check_choice, check_ints, check_leaf, check_range
from mjxswarm.sim import physics
from mjxswarm import sharding
from mjxswarm.rl.networks import ACTIVATIONS as ACTIVATIONS
from mjxswarm.rl.networks import ActorCritic as ActorCritic
from mjxswarm.rl.networks import ObsStats as ObsStats
from mjxswarm.rl.networks import gaussian_entropy as gaussian_entropy
from mjxswarm.rl.networks import gaussian_log_prob as gaussian_log_prob
from mjxswarm.rl.networks import normalize as normalize
from mjxswarm.rl.networks import obs_stats_init as obs_stats_init
from mjxswarm.rl.networks import obs_stats_update as obs_stats_update
from mjxswarm.rl.networks import orthogonal as orthogonal

AGENT_SAMPLING = ('one', 'all')
_RESERVED_INFO = ('truncated', 'final_obs')


class VecAgentEnv(Protocol):
  """What :func:`make_train` needs from an environment (see the module docstring)."""

  action_size: int

  def reset(self, key: jax.Array) -> tuple[Any, jax.Array]: ...

  def step(
    self, state: Any, action: jax.Array, key: jax.Array
  ) -> tuple[Any, jax.Array, jax.Array, jax.Array, dict]: ...

  # optional: def prepare(self, state: Any, key: jax.Array) -> Any (a new start per rollout)


# ---------------------------------------------------------------------------- config
@struct.dataclass
class PPOParams:
  """The numbers a sweep may vary (leaves may be batched for ``jax.vmap``).

  Attributes:
    lr: Adam step size η (Eq 7.1; Table B.2: 3e-4).
    gamma: discount γ (Table B.2: 0.995).
    gae_lambda: GAE parameter λ (Table B.2: 0.97).
    clip_eps: clipping ε of Eq 7.2 (Table B.2: 0.05).
    vf_coef: c1, weight of the squared-error value loss (Eq 7.4 has 1; PFRL's default 1).
    ent_coef: c2, weight of the entropy bonus (Eq 7.4 has none; PFRL's MuJoCo setting 0).
    max_grad_norm: global gradient-norm clip; ``inf`` disables it (PFRL: none).
  """

  lr: float = 3e-4
  gamma: float = 0.995
  gae_lambda: float = 0.97
  clip_eps: float = 0.05
  vf_coef: float = 1.0
  ent_coef: float = 0.0
  max_grad_norm: float = math.inf

  def __post_init__(self):
    # see config.check_leaf: numbers are checked here; swept arrays are left alone
    _check_params('PPOParams', self, check_leaf)


_PARAM_RANGES = {
  # name: (low, high, low open, high open)
  'lr': (0.0, None, True, False),
  'gamma': (0.0, 1.0, True, False),
  'gae_lambda': (0.0, 1.0, False, False),
  'clip_eps': (0.0, 1.0, True, True),
  'vf_coef': (0.0, None, False, False),
  'ent_coef': (0.0, None, False, False),
  'max_grad_norm': (0.0, None, True, False),  # inf disables clipping
}


def _check_params(owner: str, obj: Any, check: Callable[..., None]) -> None:
  """``check`` (:func:`check_leaf` for :class:`PPOParams`, float32 :func:`check_range` for
  :class:`PPOConfig`'s plain numbers) on each :class:`PPOParams` field of ``obj`` against
  ``_PARAM_RANGES``; ``max_grad_norm`` may be inf."""
  for name, (low, high, low_open, high_open) in _PARAM_RANGES.items():
    check(
      owner,
      name,
      getattr(obj, name),
      low,
      high,
      low_open=low_open,
      high_open=high_open,
      allow_inf=name == 'max_grad_norm',
    )


@dataclasses.dataclass(frozen=True)
class PPOConfig:
  """Static PPO settings (shapes and program structure) plus the default :class:`PPOParams`.

  Table B.2 defaults.  "Minibatch size 64×16" is read as PFRL's batched PPO with 16 envs
  writes it: 64 samples per actor × 16 actors = 1024 samples per minibatch, so one update
  of horizon 128 × 16 actors = 2048 samples (one sampled robot per actor, Algorithm 3) is
  2 minibatches per epoch.  With ``agent_sampling='all'`` the batch is ``agents`` times
  larger and holds that many more minibatches of the same size.

  Attributes:
    horizon: T, env steps per actor per update (128).
    actors: N, parallel envs (16).
    total_steps: env steps over the run, ``updates × horizon × actors`` (1.6e7); the
      number of updates is the floor of ``total_steps / (horizon × actors)``.
    epochs: K, passes over each rollout (10).
    minibatch_size: M samples per gradient step (64 × 16 = 1024, see above).
    hidden: widths of the two hidden layers of the policy and of the value MLP (Fig 7.3;
      64, 64 as in the PPO paper [129] and PFRL's MuJoCo example: ours).
    activation: hidden nonlinearity, ``'tanh'`` or ``'relu'`` (tanh as [129]: ours).
    init_log_std: initial state-independent log std of the Gaussian (0 = std 1, PFRL).
    agent_sampling: ``'one'`` (Algorithm 3) or ``'all'`` (every agent is a sample).
    normalize_obs: observations normalised by running mean and variance, then clipped
      to ±``obs_clip`` (PFRL's EmpiricalNormalization, clip 5).  Ours: the statistics are
      frozen during a rollout and updated from it after the optimisation, so the ratios
      of Eq 7.3 start at exactly 1.
    obs_clip: clip of normalised observations.
    normalize_advantages: advantages standardised over the whole rollout before the
      epochs (PFRL's ``standardize_advantages``).
    auto_reset: the learner resets an env whose episode ended (the env's ``reset`` result
      is selected where done; see ``reset_pool``).  False: the env resets itself inside
      ``step`` and returns the new episode's obs (drawing its starts in ``prepare`` if it
      has one); then a truncating env must also give ``info['final_obs']`` for the bootstrap.
      A ``physics.EnvState`` inside the env state is selected with ``physics.select`` on
      either path, which keeps the backend's derived buffers (Warp's batch-shared contact
      arrays would leak a tracer under ``vmap``).
    reset_pool: with ``auto_reset``, the restart states are computed once per update (one
      vmapped ``reset`` before the rollout, ours) instead of at every step: an actor that
      ends two episodes within one rollout restarts from the same start twice.  False
      (every step) for envs whose episodes are much shorter than the horizon.
    bootstrap_truncated: on ``info['truncated']`` add γ·V(last obs) to the last reward
      instead of cutting the return (PFRL bootstraps time-limit resets too).
    devices: devices the actor axis of the rollout (env steps, resets) is sharded over
      (:mod:`mjxswarm.sharding`; 1 = none); ``actors`` must be divisible by it.  The policy,
      GAE and the optimiser stay replicated.
    anneal_lr: decay the step size linearly to 0 over the updates (ours, off: PFRL's
      MuJoCo example keeps it constant).
    adam_eps: Adam's ε (PFRL's MuJoCo example: 1e-5).
    lr, gamma, gae_lambda, clip_eps, vf_coef, ent_coef, max_grad_norm: defaults of
      :class:`PPOParams` (:attr:`params`).
  """

  horizon: int = 128
  actors: int = 16
  total_steps: int = 16_000_000
  epochs: int = 10
  minibatch_size: int = 64 * 16
  hidden: tuple = (64, 64)
  activation: str = 'tanh'
  init_log_std: float = 0.0
  agent_sampling: str = 'one'
  normalize_obs: bool = True
  obs_clip: float = 5.0
  normalize_advantages: bool = True
  auto_reset: bool = True
  reset_pool: bool = True
  devices: int = 1
  bootstrap_truncated: bool = True
  anneal_lr: bool = False
  adam_eps: float = 1e-5
  lr: float = 3e-4
  gamma: float = 0.995
  gae_lambda: float = 0.97
  clip_eps: float = 0.05
  vf_coef: float = 1.0
  ent_coef: float = 0.0
  max_grad_norm: float = math.inf

  def __post_init__(self):
    check_ints('PPOConfig', self, ('horizon', 'actors', 'total_steps', 'epochs', 'minibatch_size'))
    sharding.check('PPOConfig', 'actors', self.actors, self.devices)
    if self.total_steps < self.horizon * self.actors:
      raise ValueError(
        f'PPOConfig.total_steps={self.total_steps}; must be >= horizon × actors '
        f'= {self.horizon * self.actors} (one update)'
      )
    if (
      not isinstance(self.hidden, tuple)
      or len(self.hidden) != 2
      or not all(isinstance(h, int) and not isinstance(h, bool) and 1 <= h <= MAX_LAYER_WIDTH for h in self.hidden)
    ):
      raise ValueError(
        f'PPOConfig.hidden={self.hidden!r}; must be a tuple of two ints in 1..{MAX_LAYER_WIDTH} '
        '(two hidden layers, Fig 7.3)'
      )
    check_choice('PPOConfig', 'activation', self.activation, sorted(ACTIVATIONS))
    check_choice('PPOConfig', 'agent_sampling', self.agent_sampling, list(AGENT_SAMPLING))
    for name in (
      'normalize_obs',
      'normalize_advantages',
      'auto_reset',
      'reset_pool',
      'bootstrap_truncated',
      'anneal_lr',
    ):
      check_bool('PPOConfig', name, getattr(self, name))
    check_range('PPOConfig', 'init_log_std', self.init_log_std, -20.0, 20.0, note=' (std e^-20 .. e^20)')
    check_range('PPOConfig', 'obs_clip', self.obs_clip, 0.0, low_open=True, float32=True)
    check_range('PPOConfig', 'adam_eps', self.adam_eps, 0.0, low_open=True, float32=True)
    _check_params('PPOConfig', self, functools.partial(check_range, float32=True))

  @property
  def params(self) -> PPOParams:
    return PPOParams(
      lr=self.lr,
      gamma=self.gamma,
      gae_lambda=self.gae_lambda,
      clip_eps=self.clip_eps,
      vf_coef=self.vf_coef,
      ent_coef=self.ent_coef,
      max_grad_norm=self.max_grad_norm,
    )

  @property
  def updates(self) -> int:
    return self.total_steps // (self.horizon * self.actors)


# ---------------------------------------------------------------------------- estimators
def gae(
  rewards: jax.Array, values: jax.Array, dones: jax.Array, last_value: jax.Array, gamma: ArrayLike, lam: ArrayLike
) -> tuple[jax.Array, jax.Array]:
  """Generalised advantage estimates and value targets (Schulman et al. 2016).

  ``rewards, values, dones``: (T, ...); ``dones[t]`` says the episode ended after step t,
  so nothing flows back across it.  ``last_value``: (...), V of the state after step T-1.
  δ_t = r_t + γ(1 - d_t)V_{t+1} - V_t,  Â_t = δ_t + γλ(1 - d_t)Â_{t+1}.
  Returns ``(advantages, targets = advantages + values)``, both (T, ...).
  """
  not_done = 1.0 - dones.astype(values.dtype)
  next_values = jp.concatenate([values[1:], last_value[None]], 0)
  deltas = rewards + gamma * not_done * next_values - values

  def back(adv, x):
    delta, nd = x
    adv = delta + gamma * lam * nd * adv
    return adv, adv

  _, adv = jax.lax.scan(back, jp.zeros_like(last_value), (deltas, not_done), reverse=True)
  return adv, adv + values


def clipped_surrogate(
  log_prob: jax.Array, old_log_prob: jax.Array, advantages: jax.Array, clip_eps: ArrayLike
) -> jax.Array:
  """L^CLIP of Ch7 Eq 7.2 (higher is better), the mean over samples.

  r_t = π_θ(a_t|s_t) / π_θold(a_t|s_t) = exp(log_prob - old_log_prob) (Eq 7.3);
  L^CLIP = mean_t min(r_t Â_t, clip(r_t, 1-ε, 1+ε) Â_t).
  """
  ratio = jp.exp(log_prob - old_log_prob)
  return jp.mean(jp.minimum(ratio * advantages, jp.clip(ratio, 1.0 - clip_eps, 1.0 + clip_eps) * advantages))


def loss_terms(
  log_prob: jax.Array,
  old_log_prob: jax.Array,
  advantages: jax.Array,
  values: jax.Array,
  targets: jax.Array,
  entropy: jax.Array,
  params: PPOParams,
) -> dict:
  """The minimised loss -(L^CLIP - c1 L^VF + c2 S) of Ch7 Eq 7.4 and its parts.

  ``L^VF = mean (V_θ(s_t) - V_t^targ)^2`` (§7.3.2; no 1/2, as PFRL), ``S`` the policy's
  entropy.  Returns a dict with ``loss``, ``policy_loss = -L^CLIP``, ``value_loss``,
  ``entropy``, ``clip_fraction`` (share of samples with |r_t - 1| > ε) and ``approx_kl``
  (mean of (r - 1) - log r, an unbiased, non-negative estimate of KL(π_old ‖ π_θ)).
  """
  policy_loss = -clipped_surrogate(log_prob, old_log_prob, advantages, params.clip_eps)
  value_loss = jp.mean(jp.square(values - targets))
  loss = policy_loss + params.vf_coef * value_loss - params.ent_coef * entropy
  log_ratio = log_prob - old_log_prob
  ratio = jp.exp(log_ratio)
  return dict(
    loss=loss,
    policy_loss=policy_loss,
    value_loss=value_loss,
    entropy=entropy,
    clip_fraction=jp.mean((jp.abs(ratio - 1.0) > params.clip_eps).astype(jp.float32)),
    approx_kl=jp.mean((ratio - 1.0) - log_ratio),
  )


# ---------------------------------------------------------------------------- training
@struct.dataclass
class TrainState:
  """Carry of the update scan.  Batched envs have a leading ``actors`` axis."""

  net: Any  # flax params of ActorCritic
  opt_state: Any  # Adam state
  obs_stats: ObsStats
  env_state: Any  # (actors, ...)
  obs: jax.Array  # (actors, agents, obs_size), raw
  ep_return: jax.Array  # (actors, agents) return of the running episode so far
  selected: jax.Array  # (actors,) int32, the agent learnt from ('one' sampling)
  update: jax.Array  # () int32 updates done
  key: jax.Array


@struct.dataclass
class Transition:
  obs: jax.Array  # (actors, agents, obs_size) raw
  action: jax.Array  # (actors, agents, action_size) unclipped Gaussian sample
  log_prob: jax.Array  # (actors, agents)
  value: jax.Array  # (actors, agents)
  reward: jax.Array  # (actors, agents), with the truncation bootstrap added
  done: jax.Array  # (actors,) bool
  selected: jax.Array  # (actors,) the agent learnt from at this step
  finished: jax.Array  # (actors,) mean-over-agents return of an episode that ended, else 0
  env_reward: jax.Array  # (actors, agents) the env's reward
  info: dict


def learning_samples(
  fields: Sequence[jax.Array],
  done: jax.Array,
  selected: jax.Array,
  last_value: jax.Array,
  last_selected: jax.Array,
  sampling: str,
) -> tuple[List[jax.Array], jax.Array, jax.Array]:
  """The rollout as learning sequences (T, B, ...) for GAE, per ``PPOConfig.agent_sampling``.

  ``fields``: arrays (T, actors, agents, ...); ``done`` (T, actors); ``selected`` (T,
  actors) the agent each actor follows at each step; ``last_value`` (actors, agents) V
  after the rollout; ``last_selected`` (actors,) the agent followed after it.  ``'one'``
  (Algorithm 3) keeps the followed agent's samples, B = actors: the agent is re-drawn
  only after a done, where GAE cuts anyway, so each sequence is one robot's trajectory
  per episode.  ``'all'`` keeps every agent, B = actors × agents (actor-major).
  Returns ``(fields (T, B, ...), done (T, B), last_value (B,))``.
  """
  if sampling == 'one':

    def take(x):  # (T, actors, agents, ...) -> (T, actors, ...)
      idx = selected.reshape(selected.shape + (1,) * (x.ndim - 2))
      return jp.take_along_axis(x, idx, axis=2)[:, :, 0]

    last = jp.take_along_axis(last_value, last_selected[:, None], axis=1)[:, 0]
    return [take(x) for x in fields], done, last
  agents = last_value.shape[1]
  seqs = [x.reshape((x.shape[0], -1) + x.shape[3:]) for x in fields]
  return seqs, jp.repeat(done, agents, axis=1), last_value.reshape(-1)


def _where_done(done, new, old):
  """Per-actor select on every leaf with a leading actors axis; a physics state inside is
  selected by ``physics.select`` (which keeps the backend's derived buffers, see there)."""

  def pick(n, o):
    if isinstance(n, physics.EnvState):
      return physics.select(done, n, o)
    return jp.where(done.reshape(done.shape + (1,) * (n.ndim - 1)), n, o)

  return jax.tree.map(pick, new, old, is_leaf=lambda x: isinstance(x, physics.EnvState))


def make_network(config: PPOConfig, action_size: int) -> ActorCritic:
  return ActorCritic(
    action_size=action_size, hidden=config.hidden, activation=config.activation, init_log_std=config.init_log_std
  )


def make_policy(config: PPOConfig, action_size: int) -> Callable:
  """``act(net, obs_stats, obs, key=None) -> action`` in [-1, 1] for evaluation.

  ``obs`` (..., obs_size) raw; with ``key`` None the action is the clipped mean.
  """
  network = make_network(config, action_size)

  def act(net, obs_stats: ObsStats, obs: jax.Array, key: Optional[jax.Array] = None):
    x = normalize(obs_stats, obs, config.obs_clip) if config.normalize_obs else obs
    mean, log_std, _ = network.apply(net, x)
    if key is not None:
      mean = mean + jp.exp(log_std) * jax.random.normal(key, mean.shape)
    return jp.clip(mean, -1.0, 1.0)

  return act


class Trainer(NamedTuple):
  """PPO as two pure pieces, for chunked runs with checkpoints between chunks.

  ``init(key) -> TrainState``; ``run(state, length, params=None) -> (state, metrics)`` does
  ``length`` updates (``length`` static).  The key lives in the state, so any split of the
  updates into chunks gives the same run as one ``train``.  ``init_policy(key) -> (net,
  obs_stats)`` is the untrained policy that ``init(key)`` starts from, without the envs.
  """

  init: Callable
  run: Callable
  updates: int
  init_policy: Callable


def make_train(config: PPOConfig, env: VecAgentEnv) -> Callable:
  """``train(key, params=None) -> (TrainState, metrics)`` over all ``config.updates``
  updates (pure; jit it once); see :func:`make_trainer` for the pieces."""
  trainer = make_trainer(config, env)

  def train(key: jax.Array, params: Optional[PPOParams] = None):
    return trainer.run(trainer.init(key), trainer.updates, params)

  return train


def make_trainer(config: PPOConfig, env: VecAgentEnv) -> Trainer:
  """Builds the :class:`Trainer` of ``config`` on ``env``.

  ``metrics`` has one row per update (leading axis ``config.updates``): ``episode_return``
  (mean over finished episodes of the mean-over-agents return; NaN where none finished),
  ``episodes`` (how many finished), ``reward`` (mean per-step env reward), ``policy_loss``,
  ``value_loss``, ``entropy``, ``clip_fraction``, ``approx_kl`` (means over the epochs'
  minibatch steps), ``grad_norm`` and ``info`` (rollout means of the env's info entries).
  """
  obs_shape = jax.eval_shape(env.reset, jax.random.key(0))[1].shape
  if len(obs_shape) != 2:
    raise ValueError(f'env.reset must give obs of shape (agents, obs_size); got {obs_shape}')
  agents, obs_size = obs_shape
  action_size = int(env.action_size)
  samples = config.horizon * config.actors * (agents if config.agent_sampling == 'all' else 1)
  if samples % config.minibatch_size:
    raise ValueError(
      f'PPOConfig.minibatch_size={config.minibatch_size} must divide the '
      f'{samples} samples of one update (horizon × actors'
      f'{" × agents" if config.agent_sampling == "all" else ""})'
    )
  minibatches = samples // config.minibatch_size
  updates = config.updates
  network = make_network(config, action_size)
  adam = optax.scale_by_adam(eps=config.adam_eps)
  mesh = sharding.mesh(config.devices, 'PPOConfig.devices')
  v_reset = sharding.over_population(jax.vmap(env.reset), mesh, (True,))
  v_step = sharding.over_population(jax.vmap(env.step), mesh, (True, True, True))
  v_prepare = sharding.over_population(jax.vmap(env.prepare), mesh, (True, True)) if hasattr(env, 'prepare') else None

  def norm(stats, obs):
    return normalize(stats, obs, config.obs_clip) if config.normalize_obs else obs

  def restarts(key):
    """``(env_state, obs)`` of fresh episodes, one per actor (``auto_reset``)."""
    return v_reset(jax.random.split(key, config.actors))

  def rollout_step(carry, _, net, stats, p, pool):
    env_state, obs, ep_return, selected, key = carry
    # k_reset goes unused with a pool, so the other streams do not depend on reset_pool
    key, k_act, k_step, k_reset, k_sel = jax.random.split(key, 5)
    mean, log_std, value = network.apply(net, norm(stats, obs))
    raw = mean + jp.exp(log_std) * jax.random.normal(k_act, mean.shape)
    log_prob = gaussian_log_prob(raw, mean, log_std)
    # the env sees the clipped action; Eq 7.3's ratio uses the density of the raw sample
    env_state, next_obs, reward, done, info = v_step(
      env_state, jp.clip(raw, -1.0, 1.0), jax.random.split(k_step, config.actors)
    )
    reward = reward.astype(jp.float32)
    done = jp.broadcast_to(done, (config.actors,)).astype(bool)  # one flag per env
    learn_reward = reward
    if config.bootstrap_truncated and 'truncated' in info:
      if config.auto_reset:
        final_obs = next_obs
      elif 'final_obs' in info:
        final_obs = info['final_obs']
      else:
        raise ValueError(
          "PPOConfig.auto_reset=False with info['truncated'] needs "
          "info['final_obs'] for the bootstrap (or bootstrap_truncated=False)"
        )
      _, _, final_value = network.apply(net, norm(stats, final_obs))
      trunc = jp.broadcast_to(info['truncated'], (config.actors,)) & done
      learn_reward = reward + p.gamma * final_value * trunc[:, None]
    ep_return = ep_return + reward
    finished = jp.where(done, ep_return.mean(-1), 0.0)
    ep_return = jp.where(done[:, None], 0.0, ep_return)
    if config.auto_reset:
      fresh_state, fresh_obs = restarts(k_reset) if pool is None else pool
      env_state = _where_done(done, fresh_state, env_state)
      next_obs = _where_done(done, fresh_obs, next_obs)
    # Algorithm 3 line 6: a new robot is drawn when its episode ends
    next_selected = jp.where(done, jax.random.randint(k_sel, (config.actors,), 0, agents), selected)
    logged = {k: jp.mean(v.astype(jp.float32)) for k, v in info.items() if k not in _RESERVED_INFO}
    tr = Transition(
      obs=obs,
      action=raw,
      log_prob=log_prob,
      value=value,
      reward=learn_reward,
      done=done,
      selected=selected,
      finished=finished,
      env_reward=reward,
      info=logged,
    )
    return (env_state, next_obs, ep_return, next_selected, key), tr

  def minibatch_step(carry, mb, p, lr):
    net, opt_state = carry
    obs, action, old_log_prob, adv, target = mb

    def loss_fn(net):
      mean, log_std, value = network.apply(net, obs)
      terms = loss_terms(
        gaussian_log_prob(action, mean, log_std), old_log_prob, adv, value, target, gaussian_entropy(log_std), p
      )
      return terms['loss'], terms

    grads, terms = jax.grad(loss_fn, has_aux=True)(net)
    grad_norm = optax.tree.norm(grads)
    scale = jp.where(grad_norm > p.max_grad_norm, p.max_grad_norm / grad_norm, 1.0)
    grads = jax.tree.map(lambda g: g * scale, grads)
    steps, opt_state = adam.update(grads, opt_state)
    net = jax.tree.map(lambda w, s: w - lr * s, net, steps)
    terms = dict(terms, grad_norm=grad_norm)
    return (net, opt_state), terms

  def update_step(state: TrainState, _, p: PPOParams):
    key, k_roll, k_perm, k_pool, k_prep = jax.random.split(state.key, 5)
    stats = state.obs_stats
    env_state = state.env_state
    if v_prepare is not None:  # the env's own restarts for this rollout
      env_state = v_prepare(env_state, jax.random.split(k_prep, config.actors))
    # the learner's restarts for this rollout (auto_reset): one reset per actor, not per step
    pool = restarts(k_pool) if config.auto_reset and config.reset_pool else None
    carry = (env_state, state.obs, state.ep_return, state.selected, k_roll)
    carry, traj = jax.lax.scan(
      lambda c, x: rollout_step(c, x, state.net, stats, p, pool), carry, None, length=config.horizon
    )
    env_state, obs, ep_return, selected, _ = carry
    _, _, last_value = network.apply(state.net, norm(stats, obs))
    (s_obs, s_act, s_logp, s_value, s_reward), s_done, s_last = learning_samples(
      (traj.obs, traj.action, traj.log_prob, traj.value, traj.reward),
      traj.done,
      traj.selected,
      last_value,
      selected,
      config.agent_sampling,
    )
    adv, target = gae(s_reward, s_value, s_done, s_last, p.gamma, p.gae_lambda)
    flat = [x.reshape((samples,) + x.shape[2:]) for x in (norm(stats, s_obs), s_act, s_logp, adv, target)]
    if config.normalize_advantages:
      flat[3] = (flat[3] - flat[3].mean()) / (flat[3].std() + 1e-8)
    lr = p.lr
    if config.anneal_lr:
      lr = lr * (1.0 - state.update.astype(jp.float32) / updates)

    def epoch(carry, k):
      perm = jax.random.permutation(k, samples)
      mbs = [x[perm].reshape((minibatches, config.minibatch_size) + x.shape[1:]) for x in flat]
      return jax.lax.scan(lambda c, mb: minibatch_step(c, mb, p, lr), carry, mbs)

    (net, opt_state), terms = jax.lax.scan(epoch, (state.net, state.opt_state), jax.random.split(k_perm, config.epochs))
    if config.normalize_obs:
      stats = obs_stats_update(stats, traj.obs)
    episodes = jp.sum(traj.done)
    metrics = {k: jp.mean(v) for k, v in terms.items() if k != 'loss'}
    metrics.update(
      episode_return=jp.where(episodes > 0, jp.sum(traj.finished) / jp.maximum(episodes, 1), jp.nan),
      episodes=episodes,
      reward=jp.mean(traj.env_reward),
      info={k: jp.mean(v) for k, v in traj.info.items()},
    )
    state = TrainState(
      net=net,
      opt_state=opt_state,
      obs_stats=stats,
      env_state=env_state,
      obs=obs,
      ep_return=ep_return,
      selected=selected,
      update=state.update + 1,
      key=key,
    )
    return state, metrics

  def init_policy(key: jax.Array) -> Tuple[Any, ObsStats]:
    return network.init(jax.random.split(key, 4)[0], jp.zeros((1, obs_size))), obs_stats_init(obs_size)

  def init(key: jax.Array) -> TrainState:
    _, k_env, k_sel, k_run = jax.random.split(key, 4)
    net, obs_stats = init_policy(key)
    env_state, obs = v_reset(jax.random.split(k_env, config.actors))
    return TrainState(
      net=net,
      opt_state=adam.init(net),
      obs_stats=obs_stats,
      env_state=env_state,
      obs=obs,
      ep_return=jp.zeros((config.actors, agents)),
      selected=jax.random.randint(k_sel, (config.actors,), 0, agents),
      update=jp.zeros((), jp.int32),
      key=k_run,
    )

  def run(state: TrainState, length: int, params: Optional[PPOParams] = None):
    p = config.params if params is None else params
    return jax.lax.scan(lambda s, x: update_step(s, x, p), state, None, length=length)

  return Trainer(init=init, run=run, updates=updates, init_policy=init_policy)
