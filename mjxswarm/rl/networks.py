"""The PPO agent's networks (Ch7 Table B.2): orthogonally initialised actor and critic MLPs
with a state-independent Gaussian policy, its log-probability and entropy, and the running
observation statistics that normalise the policy's inputs."""

from __future__ import annotations

from typing import Callable

import flax.linen as nn
import jax
import jax.numpy as jp
from flax import struct

ACTIVATIONS = {'tanh': jp.tanh, 'relu': jax.nn.relu}
"""Hidden-layer activations of :class:`ActorCritic` by name."""


def orthogonal(gain: float = 1.0) -> Callable:
  """Initializer of (fan_in, fan_out) kernels with orthonormal rows or columns, × ``gain``.

  Gram-Schmidt (classical, applied twice) on a Gaussian matrix, which gives the same
  Haar-distributed matrix as QR with a positive diagonal.  Why not flax's orthogonal
  initializer: it calls LAPACK's QR, and under ``jax.vmap`` over seeds jaxlib's batched
  CPU QR (``ParallelBatchMap``) can deadlock the XLA thread pool on a 2-core machine.
  """

  def init(key, shape, dtype=jp.float32):
    n_in, n_out = shape
    rows, cols = max(n_in, n_out), min(n_in, n_out)
    a = jax.random.normal(key, (rows, cols), dtype)

    def column(j, q):
      v = a[:, j]
      for _ in range(2):  # later columns of q are still 0, so this projects on 0..j-1
        v = v - q @ (q.T @ v)
      return q.at[:, j].set(v / jp.linalg.norm(v))

    q = jax.lax.fori_loop(0, cols, column, jp.zeros((rows, cols), dtype))
    return gain * (q.T if n_in < n_out else q)

  return init


def _dense(width: int, gain: float) -> nn.Dense:
  # orthogonal weights, zero biases: PFRL's MuJoCo example (after openai/baselines)
  return nn.Dense(width, kernel_init=orthogonal(gain), bias_init=nn.initializers.zeros)


class ActorCritic(nn.Module):
  """Gaussian policy MLP and a separate value MLP of the same hidden shape (Ch7 Fig 7.3).

  ``obs (..., obs_size) -> (mean (..., action_size), log_std (action_size,), value (...))``.
  The log std is one learned vector ("variance parameter s", §7.3.1), independent of the
  state; the output layer of the policy starts small (gain 0.01) so early actions are
  the std's noise around 0.
  """

  action_size: int
  hidden: tuple = (64, 64)
  activation: str = 'tanh'
  init_log_std: float = 0.0

  @nn.compact
  def __call__(self, obs):
    act = ACTIVATIONS[self.activation]
    h = obs
    for width in self.hidden:
      h = act(_dense(width, 1.0)(h))
    mean = _dense(self.action_size, 0.01)(h)
    log_std = self.param('log_std', nn.initializers.constant(self.init_log_std), (self.action_size,))
    v = obs
    for width in self.hidden:
      v = act(_dense(width, 1.0)(v))
    value = _dense(1, 1.0)(v)[..., 0]
    return mean, log_std, value


def gaussian_log_prob(x: jax.Array, mean: jax.Array, log_std: jax.Array) -> jax.Array:
  """log N(x; mean, diag(exp(log_std)^2)) summed over the last axis: (...)."""
  z = (x - mean) * jp.exp(-log_std)
  return jp.sum(-0.5 * z * z - log_std - 0.5 * jp.log(2 * jp.pi), axis=-1)


def gaussian_entropy(log_std: jax.Array) -> jax.Array:
  """Entropy of the diagonal Gaussian with log std ``log_std`` (action_size,): ()."""
  return jp.sum(log_std + 0.5 * (1.0 + jp.log(2 * jp.pi)))


@struct.dataclass
class ObsStats:
  """Running mean and variance of observations (PFRL's EmpiricalNormalization)."""

  mean: jax.Array  # (obs_size,)
  var: jax.Array  # (obs_size,)
  count: jax.Array  # () float32, samples seen


def obs_stats_init(obs_size: int) -> ObsStats:
  return ObsStats(mean=jp.zeros(obs_size), var=jp.ones(obs_size), count=jp.zeros(()))


def obs_stats_update(stats: ObsStats, x: jax.Array) -> ObsStats:
  """Merges a batch ``x`` (..., obs_size) into the running moments (exact pooled moments)."""
  x = x.reshape(-1, x.shape[-1])
  n = x.shape[0]
  count = stats.count + n
  rate = n / count
  mean_x, var_x = jp.mean(x, 0), jp.var(x, 0)
  delta = mean_x - stats.mean
  mean = stats.mean + rate * delta
  var = stats.var + rate * (var_x - stats.var + delta * (mean_x - mean))
  return ObsStats(mean=mean, var=var, count=count)


def normalize(stats: ObsStats, obs: jax.Array, clip: float, eps: float = 1e-2) -> jax.Array:
  """(obs - mean) / sqrt(var + eps) clipped to ±clip (eps = 1e-2 as PFRL)."""
  return jp.clip((obs - stats.mean) * jax.lax.rsqrt(stats.var + eps), -clip, clip)
