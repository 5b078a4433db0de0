"""The Ch3 §3.2.1 controller (Fig 3.4): a perceptron times the tripod oscillator inside the
walking/bridge state machine, and the Ch3 §3.2.4 settings A-D."""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple, Tuple

import flax.linen as nn
import jax
import jax.numpy as jp
import numpy as np
from flax import struct

from mjxswarm.config import (
  MAX_LAYER_WIDTH,
  check_bool,
  check_instance,
  check_int,
  check_range,
)
from mjxswarm.sim.robot import N_JOINTS  # joint outputs of an action; the 2 LED outputs follow
from mjxswarm.evo.controllers.base import (
  ACTIVATIONS,
  N_ACTION,
  Controller,
  check_activation,
  check_obs,
  genome_codec,
  ir_index,
  build_config,
)
from mjxswarm.evo.controllers.gaits import OscillatorConfig, oscillator


_SHELL_ROBOT = (ir_index('ir_shell_f', 'robot'), ir_index('ir_shell_r', 'robot'))


@dataclasses.dataclass(frozen=True)
class BridgeConfig:
  """Transition rule of the walking/bridge state machine (Ch3 §3.2.1; the rule is ours).

  The thesis bases the bridge state on ant bridges ([92]) and says only that a robot in it
  "stops walking to act as a stepping stone with keeping the body posture".  Like army ants
  that freeze while nest-mates walk over them, a robot enters the bridge state when another
  robot is on its back -- ``max(obs[trigger_inputs]) > threshold``, by default the "robot"
  channels of the two shell IR sensors -- and walks again on the ``exit_steps``-th
  consecutive step without the trigger (the hysteresis keeps it still while a climber's
  legs briefly leave the shell rays).  In the bridge state every joint command is 0, so
  the integrated-velocity servos hold the current posture; the LED outputs stay the
  network's.

  Attributes:
    trigger_inputs: observation indices whose maximum triggers the bridge state.
    threshold: trigger level (IR values are in [0, 1]).
    exit_steps: trigger-free steps that end the bridge state (>= 1; 30 = 1 s).
  """

  trigger_inputs: Tuple[int, ...] = _SHELL_ROBOT
  threshold: float = 0.5
  exit_steps: int = 30

  def __post_init__(self):
    if (
      not isinstance(self.trigger_inputs, tuple)
      or not self.trigger_inputs
      or not all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in self.trigger_inputs)
    ):
      raise ValueError(
        f'BridgeConfig.trigger_inputs={self.trigger_inputs!r}; must be a '
        'non-empty tuple of observation indices (ints >= 0)'
      )
    check_range('BridgeConfig', 'threshold', self.threshold, note=' (IR values are in [0, 1])')
    check_int('BridgeConfig', 'exit_steps', self.exit_steps)


@dataclasses.dataclass(frozen=True)
class CpgConfig:
  """CPG x perceptron + FSM of Ch3 §3.2.1 (Fig 3.4).

  The perceptron ("the perceptron", Ch8) maps the 56 inputs straight to 14 outputs,
  ``y = act(W x [+ b])``; without bias by default (ours, like the Elman nets of Ch4/5).  In
  the walking state joint command j is ``y_j * oscillator_j(t)`` ("the outputs of the
  neural network are multiplied by the oscillator signal"), or ``y_j`` alone without the
  oscillator (setting B); joint commands are clipped to [-1, 1].  Outputs 12, 13 are the
  LEDs.

  Attributes:
    n_in: inputs (56).
    use_oscillator: multiply joint outputs by the oscillator (False = setting B).
    use_bridge: the bridge state exists (False = setting C: walking state only).
    use_bias: perceptron bias (ours: False).
    activation: perceptron activation (tanh, ours).
    oscillator: :class:`OscillatorConfig`.
    bridge: :class:`BridgeConfig`.
  """

  n_in: int = 56
  use_oscillator: bool = True
  use_bridge: bool = True
  use_bias: bool = False
  activation: str = 'tanh'
  oscillator: OscillatorConfig = OscillatorConfig()
  bridge: BridgeConfig = BridgeConfig()

  def __post_init__(self):
    check_int('CpgConfig', 'n_in', self.n_in, high=MAX_LAYER_WIDTH)
    for name in ('use_oscillator', 'use_bridge', 'use_bias'):
      check_bool('CpgConfig', name, getattr(self, name))
    check_activation('CpgConfig', 'activation', self.activation)
    check_instance('CpgConfig', 'oscillator', self.oscillator, OscillatorConfig)
    check_instance('CpgConfig', 'bridge', self.bridge, BridgeConfig)
    bad = [i for i in self.bridge.trigger_inputs if i >= self.n_in]
    if bad:
      raise ValueError(
        f'CpgConfig.bridge.trigger_inputs={self.bridge.trigger_inputs!r}; '
        f'indices {bad} are outside the n_in={self.n_in} inputs'
      )


class Perceptron(nn.Module):
  """``x (..., I) -> act(W x [+ b]) (..., 14)``; no hidden layer."""

  use_bias: bool = False
  activation: str = 'tanh'

  @nn.compact
  def __call__(self, x):
    return ACTIVATIONS[self.activation](nn.Dense(N_ACTION, use_bias=self.use_bias, name='perceptron')(x))


WALKING, BRIDGE = 0, 1
"""FSM states (values of ``CpgCarry.state``)."""


@struct.dataclass
class CpgCarry:
  state: jax.Array  # (robots,) int32 WALKING or BRIDGE
  quiet: jax.Array  # (robots,) int32 consecutive steps without the bridge trigger


def bridge_trigger(config: BridgeConfig, obs: jax.Array) -> jax.Array:
  """(robots,) bool: the bridge condition on ``obs`` (robots, n_in)."""
  idx = np.asarray(config.trigger_inputs)
  return obs[..., idx].max(axis=-1) > config.threshold


def fsm_step(config: BridgeConfig, carry: CpgCarry, trigger: jax.Array) -> CpgCarry:
  """Next FSM state: walking -> bridge on a trigger; bridge -> walking after ``exit_steps``
  trigger-free steps.  The new state governs this step's action."""
  quiet = jp.where(trigger, 0, carry.quiet + 1)
  stay = quiet < config.exit_steps
  state = jp.where(trigger | ((carry.state == BRIDGE) & stay), BRIDGE, WALKING)
  return CpgCarry(state=state.astype(jp.int32), quiet=quiet.astype(jp.int32))


def make_cpg(config: CpgConfig = CpgConfig()) -> Controller:
  """The Ch3 controller; params ``{'params': {'perceptron': {'kernel' (56, 14)[, 'bias']}}}``."""
  net = Perceptron(config.use_bias, config.activation)

  def init(key):
    return net.init(key, jp.zeros((1, config.n_in)))

  def init_carry(robots: int) -> CpgCarry:
    return CpgCarry(
      state=jp.full((robots,), WALKING, jp.int32), quiet=jp.full((robots,), config.bridge.exit_steps, jp.int32)
    )

  def apply(params, carry: CpgCarry, obs, t=0, switches=None):
    check_obs('cpg', obs, config.n_in)
    y = net.apply(params, obs)
    joints = y[..., :N_JOINTS]
    if config.use_oscillator:
      joints = joints * oscillator(config.oscillator, t)
    joints = jp.clip(joints, -1.0, 1.0)
    if switches is not None or config.use_bridge:  # traced use_bridge: the FSM runs, freezing only when on
      carry = fsm_step(config.bridge, carry, bridge_trigger(config.bridge, obs))
      frozen = carry.state == BRIDGE
      if switches is not None:
        frozen = frozen & (switches['use_bridge'] > 0.5)
      joints = jp.where(frozen[..., None], 0.0, joints)
    return jp.concatenate([joints, y[..., N_JOINTS:]], axis=-1), carry

  size, flatten, unflatten = genome_codec(init)
  return Controller(
    'cpg', config, config.n_in, N_ACTION, size, init, init_carry, apply, flatten, unflatten, switches=('use_bridge',)
  )


class Ch3Setting(NamedTuple):
  """One Ch3 §3.2.4 setting: the controller and the swarm size it runs with."""

  controller: CpgConfig
  robots: int
  description: str


def ch3_setting(name: str, **overrides: Any) -> Ch3Setting:
  """Ch3 §3.2.4 controller settings (Env-2; N_r = 10 from Table 3.2).

  A: all parts (oscillator, walking and bridge states).  B: without the oscillator.
  C: walking state only (no bridge).  D: setting A's controller with one robot (the task's
  difficulty for a lone robot).  A, C, D start from oscillator controllers evolved in Env-1,
  B from oscillator-free ones; all four share the perceptron, so genomes are interchangeable.
  ``overrides`` go to :class:`CpgConfig`.
  """
  table = {
    'A': (dict(use_oscillator=True, use_bridge=True), 10, 'standard: oscillator + bridge'),
    'B': (dict(use_oscillator=False, use_bridge=True), 10, 'without the oscillator'),
    'C': (dict(use_oscillator=True, use_bridge=False), 10, 'walking state only'),
    'D': (dict(use_oscillator=True, use_bridge=True), 1, 'setting A with one robot'),
  }
  if name not in table:
    raise ValueError(f'ch3_setting name={name!r}; allowed: {sorted(table)}')
  fields, robots, description = table[name]
  return Ch3Setting(build_config(CpgConfig, {**fields, **overrides}), robots, description)
