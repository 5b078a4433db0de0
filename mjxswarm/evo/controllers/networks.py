"""The Elman network (Ch4 §4.2.1, Ch5 §5.2.1) and the plain MLP."""

from __future__ import annotations

import dataclasses
from typing import Tuple

import flax.linen as nn
import jax
import jax.numpy as jp
from flax import struct

from mjxswarm.config import (
  MAX_LAYER_WIDTH,
  check_int,
)
from mjxswarm.evo.controllers.base import ACTIVATIONS, N_ACTION, Controller, check_activation, check_obs, genome_codec


# ---------------------------------------------------------------------------- Elman
@dataclasses.dataclass(frozen=True)
class ElmanConfig:
  """Elman network (Ch4 Fig 4.3: 56-64-14; Ch5 Fig 5.4: 55-32-14).  No biases.

  Attributes:
    n_in, n_hidden, n_out: layer sizes.
    activation: hidden-layer activation (tanh, ours; the thesis names none).
    output_activation: output activation (tanh, ours).
  """

  n_in: int = 56
  n_hidden: int = 64
  n_out: int = N_ACTION
  activation: str = 'tanh'
  output_activation: str = 'tanh'

  def __post_init__(self):
    for name in ('n_in', 'n_hidden', 'n_out'):
      check_int('ElmanConfig', name, getattr(self, name), high=MAX_LAYER_WIDTH)
    check_activation('ElmanConfig', 'activation', self.activation)
    check_activation('ElmanConfig', 'output_activation', self.output_activation)

  @property
  def weight_count(self) -> int:
    """in->hidden + hidden->hidden + hidden->out + in->out (Ch4 §4.2.2: 9360 for 56-64-14)."""
    i, h, o = self.n_in, self.n_hidden, self.n_out
    return i * h + h * h + h * o + i * o


class ElmanNet(nn.Module):
  """One Elman step: ``(h_{t-1} (..., H), x_t (..., I)) -> (h_t, y_t (..., O))``."""

  n_hidden: int
  n_out: int
  activation: str = 'tanh'
  output_activation: str = 'tanh'

  @nn.compact
  def __call__(self, h, x):
    act, act_out = ACTIVATIONS[self.activation], ACTIVATIONS[self.output_activation]
    dense = lambda n, name: nn.Dense(n, use_bias=False, name=name)
    h = act(dense(self.n_hidden, 'input')(x) + dense(self.n_hidden, 'recurrent')(h))
    y = act_out(dense(self.n_out, 'output')(h) + dense(self.n_out, 'direct')(x))
    return h, y


@struct.dataclass
class ElmanCarry:
  hidden: jax.Array  # (robots, n_hidden) h_{t-1}; zeros at reset (ours)


def make_elman(config: ElmanConfig = ElmanConfig()) -> Controller:
  """Elman controller; params ``{'params': {direct, input, output, recurrent}: {'kernel'}}``."""
  net = ElmanNet(config.n_hidden, config.n_out, config.activation, config.output_activation)

  def init(key):
    return net.init(key, jp.zeros((1, config.n_hidden)), jp.zeros((1, config.n_in)))

  def init_carry(robots: int) -> ElmanCarry:
    return ElmanCarry(hidden=jp.zeros((robots, config.n_hidden), jp.float32))

  def apply(params, carry: ElmanCarry, obs, t=0):
    del t  # the network keeps time in its hidden state
    check_obs('elman', obs, config.n_in)
    hidden, y = net.apply(params, carry.hidden, obs)
    return y, carry.replace(hidden=hidden)

  size, flatten, unflatten = genome_codec(init)
  assert size == config.weight_count, (size, config.weight_count)
  return Controller('elman', config, config.n_in, config.n_out, size, init, init_carry, apply, flatten, unflatten)


# ---------------------------------------------------------------------------- MLP
@dataclasses.dataclass(frozen=True)
class MlpConfig:
  """Feed-forward network with biases (hidden sizes ours; Ch7 Fig 7.3 has two hidden layers).

  Attributes:
    n_in, n_out: input and output sizes.
    hidden: hidden-layer sizes (a tuple of ints >= 1; empty = a linear layer).
    activation, output_activation: tanh, ours.
  """

  n_in: int = 56
  hidden: Tuple[int, ...] = (64, 64)
  n_out: int = N_ACTION
  activation: str = 'tanh'
  output_activation: str = 'tanh'

  def __post_init__(self):
    check_int('MlpConfig', 'n_in', self.n_in, high=MAX_LAYER_WIDTH)
    check_int('MlpConfig', 'n_out', self.n_out, high=MAX_LAYER_WIDTH)
    if not isinstance(self.hidden, tuple):
      raise ValueError(f'MlpConfig.hidden={self.hidden!r}; must be a tuple of ints >= 1')
    for n in self.hidden:
      check_int('MlpConfig', 'hidden', n, high=MAX_LAYER_WIDTH, note=f' (hidden={self.hidden!r})')
    check_activation('MlpConfig', 'activation', self.activation)
    check_activation('MlpConfig', 'output_activation', self.output_activation)


class MlpNet(nn.Module):
  """``x (..., I) -> y (..., O)`` through ``hidden`` Dense+activation layers."""

  hidden: Tuple[int, ...]
  n_out: int
  activation: str = 'tanh'
  output_activation: str = 'tanh'

  @nn.compact
  def __call__(self, x):
    for i, n in enumerate(self.hidden):
      x = ACTIVATIONS[self.activation](nn.Dense(n, name=f'hidden_{i}')(x))
    return ACTIVATIONS[self.output_activation](nn.Dense(self.n_out, name='output')(x))


@struct.dataclass
class NoCarry:
  """The carry of a stateless controller (a pytree with no leaves)."""


def make_mlp(config: MlpConfig = MlpConfig()) -> Controller:
  """MLP controller; the carry is :class:`NoCarry` and passes through unchanged."""
  net = MlpNet(config.hidden, config.n_out, config.activation, config.output_activation)

  def init(key):
    return net.init(key, jp.zeros((1, config.n_in)))

  def init_carry(robots: int) -> NoCarry:
    del robots
    return NoCarry()

  def apply(params, carry, obs, t=0):
    del t
    check_obs('mlp', obs, config.n_in)
    return net.apply(params, obs), carry

  size, flatten, unflatten = genome_codec(init)
  return Controller('mlp', config, config.n_in, config.n_out, size, init, init_carry, apply, flatten, unflatten)
