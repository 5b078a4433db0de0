"""Robot controllers: one parameter set shared by a swarm, recurrent state per robot.

Four controllers share one interface (:class:`Controller`):

* ``'elman'`` -- the Elman recurrent network of Ch4 §4.2.1 (Fig 4.3) and Ch5 §5.2.1
  (Fig 5.4): one recurrent hidden layer plus direct input->output connections, no biases,
  ``h_t = act(W_in x_t + W_rec h_{t-1})``, ``y_t = act_out(W_out h_t + W_direct x_t)``.
  56-64-14 has 9360 weights (Ch4 §4.2.2), 55-32-14 has 4002 (Ch5 §5.2.1).
* ``'mlp'`` -- a plain feed-forward network with biases (carry unused); the shape of the
  Ch7 policy body (Fig 7.3), for evolution or as a baseline.
* ``'cpg'`` -- the Ch3 §3.2.1 controller (Fig 3.4): a 56->14 perceptron whose 12 joint
  outputs multiply a hand-tuned tripod-gait oscillator, inside a finite-state machine with
  a walking and a bridge state; Ch3 §3.2.4 settings A-D are :func:`ch3_setting`.
* ``'sine'`` -- an open-loop sine gait with an evolvable frequency and per-joint amplitude,
  phase and offset (ours; the built-in ``demo`` experiment's controller).

The robot axis is an array axis: ``apply(params, carry, obs (robots, n_in), t)`` runs the
network on every robot at once (flax ``Dense`` maps over leading axes) and returns
``(action (robots, n_out), carry)``.  An action is 12 joint target velocities in [-1, 1]
(controller order of ``robot.JOINTS``) and 2 raw LED values (the physics layer switches an
LED on when its value is > 0.5, Ch5 §5.2.1).

Genome <-> params is ``jax.flatten_util.ravel_pytree``: ``flatten(params) -> (n,)`` and
``unflatten(genome (n,)) -> params`` are pure, so ``jax.vmap(unflatten)`` turns a
``(pop, n)`` population into stacked params.  The genome order is ravel_pytree's (layer
names sorted alphabetically, each kernel row-major (in, out)).

Activations: the thesis names none for its networks (Ch2 §2.1 lists sigmoid, tanh, ReLU as
the usual choices).  We use tanh everywhere (ours): it keeps joint commands in [-1, 1]
without clipping and lets an LED output cross 0.5 both ways.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, NamedTuple, Tuple, Union

import flax.linen as nn
import jax
import jax.numpy as jp
import numpy as np
from flax import struct
from jax.flatten_util import ravel_pytree
from jax.typing import ArrayLike

from mjxswarm.config import (
  MAX_LAYER_WIDTH,
  check_bool,
  check_choice,
  check_instance,
  check_int,
  check_numbers,
  check_positive,
  check_range,
)
from mjxswarm.sim import robot
from mjxswarm.sim.robot import N_JOINTS  # joint outputs of an action; the 2 LED outputs follow

N_ACTION = N_JOINTS + 2
"""Controller outputs of one robot: 12 joint target velocities, LED front, LED rear."""

ACTIVATIONS = {
  'tanh': jp.tanh,
  'sigmoid': jax.nn.sigmoid,
  'relu': jax.nn.relu,
  'linear': lambda x: x,
}

# Observation layout of Ch3/4/6: camera 12, then IR 10 = 5 sensors (robot.IR_SITES
# order) x 2 channels (robot hit, other object hit).  Ch5's 55 inputs keep the IR block here.
IR_OFFSET = 12
IR_CHANNELS = ('robot', 'other')


def ir_index(site: str, channel: str) -> int:
  """Index of an IR channel in the observation vector (``ir_index('ir_shell_f', 'robot')``)."""
  if site not in robot.IR_SITES:
    raise ValueError(f'ir_index site={site!r}; allowed: {list(robot.IR_SITES)}')
  if channel not in IR_CHANNELS:
    raise ValueError(f'ir_index channel={channel!r}; allowed: {list(IR_CHANNELS)}')
  return IR_OFFSET + len(IR_CHANNELS) * robot.IR_SITES.index(site) + IR_CHANNELS.index(channel)


# ---------------------------------------------------------------------------- interface
class Controller(NamedTuple):
  """A controller as pure functions (no state lives here; build it once, jit its users).

  Attributes:
    name: registry name (:data:`CONTROLLERS`).
    config: the frozen config it was built from.
    n_in, n_out: observation and action sizes of one robot.
    genome_size: number of evolvable parameters.
    init: ``init(key) -> params``.
    init_carry: ``init_carry(robots) -> carry`` (per-robot state, leading axis robots).
    apply: ``apply(params, carry, obs (robots, n_in), t) -> (action (robots, n_out), carry)``;
      ``t`` is the control step (int, may be traced).
    flatten: ``flatten(params) -> genome (genome_size,)``.
    unflatten: ``unflatten(genome (genome_size,)) -> params``; jittable and vmappable.
  """

  name: str
  config: Any
  n_in: int
  n_out: int
  genome_size: int
  init: Callable[[jax.Array], Any]
  init_carry: Callable[[int], Any]
  apply: Callable[[Any, Any, jax.Array, jax.Array], Tuple[jax.Array, Any]]
  flatten: Callable[[Any], jax.Array]
  unflatten: Callable[[jax.Array], Any]


def _check_activation(owner: str, name: str, v):
  check_choice(owner, name, v, sorted(ACTIVATIONS))


def _check_obs(name: str, obs: jax.Array, n_in: int):
  if obs.ndim < 1 or obs.shape[-1] != n_in:
    raise ValueError(f'{name} controller: obs shape {obs.shape}; expected (robots, n_in={n_in})')


def _genome_codec(init: Callable[[jax.Array], Any]):
  """``(genome_size, flatten, unflatten)`` from the params' shapes (``eval_shape``: no init run)."""
  shapes = jax.eval_shape(init, jax.random.key(0))
  zeros = jax.tree.map(lambda s: jp.zeros(s.shape, s.dtype), shapes)
  flat, unflatten = ravel_pytree(zeros)
  flatten = lambda params: ravel_pytree(params)[0]
  return int(flat.size), flatten, unflatten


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
    _check_activation('ElmanConfig', 'activation', self.activation)
    _check_activation('ElmanConfig', 'output_activation', self.output_activation)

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
    _check_obs('elman', obs, config.n_in)
    hidden, y = net.apply(params, carry.hidden, obs)
    return y, carry.replace(hidden=hidden)

  size, flatten, unflatten = _genome_codec(init)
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
    _check_activation('MlpConfig', 'activation', self.activation)
    _check_activation('MlpConfig', 'output_activation', self.output_activation)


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
    _check_obs('mlp', obs, config.n_in)
    return net.apply(params, obs), carry

  size, flatten, unflatten = _genome_codec(init)
  return Controller('mlp', config, config.n_in, config.n_out, size, init, init_carry, apply, flatten, unflatten)


# ---------------------------------------------------------------------------- CPG
@dataclasses.dataclass(frozen=True)
class OscillatorConfig:
  """Hand-tuned tripod-gait oscillator of Ch3 Fig 3.4 (every number ours: the thesis gives none).

  Joint j follows the angle trajectory ``q_j(t) = r(t) A_j sin(2π (f t dt + φ_j))`` with
  ``A_j`` = ``swing`` or ``lift``, ``φ_j`` = the leg's tripod phase (0 for ``robot.TRIPODS[0]``,
  ``tripod_phase`` for ``TRIPODS[1]``) plus ``lift_lead`` for a lift joint, and the amplitude
  ramp ``r(t) = min(t / ramp_steps, 1)``.  With the lift leading the swing by a quarter cycle
  a foot is up while it swings forward (+) and down while it pushes back: a forward tripod.

  Attributes:
    freq: gait frequency (Hz).
    swing, lift: angle amplitudes (rad); inside the ``narrow`` Ch3 joint ranges.
    lift_lead: cycles by which the lift leads the swing (0.25 walks forward, -0.25 back).
    tripod_phase: cycles between the two tripods (0.5 = antiphase, the tripod gait).
    ramp_steps: control steps over which the amplitude grows from 0; the servos start at
      0 rad, and starting the lift at full amplitude a quarter cycle out of phase would
      leave each tripod's lift oscillating about ±lift instead of 0 (0 = no ramp).
    max_joint_speed: joint speed (rad/s) of a command of 1 (``RobotConfig.max_joint_speed``).
    dt: control step (s), ``physics.CONTROL_DT``.
  """

  freq: float = 2.0
  swing: float = 0.35
  lift: float = 0.3
  lift_lead: float = 0.25
  tripod_phase: float = 0.5
  ramp_steps: int = 15
  max_joint_speed: float = 10.0
  dt: float = 1.0 / 30.0

  def __post_init__(self):
    check_positive('OscillatorConfig', 'dt', self.dt, ' (s)')
    check_range(
      'OscillatorConfig',
      'freq',
      self.freq,
      0.0,
      0.5 / self.dt,
      low_open=True,
      high_open=True,
      note=' (Hz, below the control Nyquist frequency 1/(2 dt))',
    )
    check_positive('OscillatorConfig', 'max_joint_speed', self.max_joint_speed, ' (rad/s)')
    for name in ('swing', 'lift'):
      check_range('OscillatorConfig', name, getattr(self, name), 0.0, math.pi, note=' (rad)')
    for name in ('lift_lead', 'tripod_phase'):
      check_range('OscillatorConfig', name, getattr(self, name), -1.0, 1.0, note=' (cycles)')
    check_int('OscillatorConfig', 'ramp_steps', self.ramp_steps, low=0)

  def tables(self) -> Tuple[np.ndarray, np.ndarray]:
    """``(amplitude (12,), phase (12,) in cycles)`` in controller order."""
    amp, phase = [], []
    for leg in robot.LEGS:
      base = 0.0 if leg in robot.TRIPODS[0] else self.tripod_phase
      amp += [self.swing, self.lift]
      phase += [base, base + self.lift_lead]
    return np.asarray(amp, np.float32), np.asarray(phase, np.float32)


def _ramp(config: OscillatorConfig, t):
  return 1.0 if config.ramp_steps == 0 else jp.minimum(t / config.ramp_steps, 1.0)


def _cycles(config: OscillatorConfig, t, phase):
  # wrapped to [0, 1) so sin's argument stays small; what is left is float32 f*dt*t,
  # a phase drift of ~1e-4 rad over a 5000-step episode
  c = config.freq * config.dt * t + phase
  return c - jp.floor(c)


def oscillator_angles(config: OscillatorConfig, t: ArrayLike) -> jax.Array:
  """Angle trajectory ``q(t)`` (12,) rad at control step ``t`` (int or float, may be traced)."""
  amp, phase = config.tables()
  t = jp.asarray(t, jp.float32)
  return _ramp(config, t) * amp * jp.sin(2.0 * jp.pi * _cycles(config, t, phase))


def oscillator(config: OscillatorConfig, t: ArrayLike) -> jax.Array:
  """Oscillator signal (12,) in [-1, 1]: the velocity command of ``q(t)`` at step ``t``.

  The derivative is the one-step difference ``(q(t+1) - q(t)) / dt`` (the exact discrete
  derivative: integrated by the velocity servos, unclipped commands put the set-point on
  ``q`` at every step), divided by ``max_joint_speed`` and clipped to [-1, 1].  It is
  evaluated as ``r1 (sin(θ+δ) - sin θ) + (r1 - r0) sin θ`` with the difference of sines
  written as ``2 cos(θ + δ/2) sin(δ/2)``, which avoids float32 cancellation.
  """
  amp, phase = config.tables()
  t = jp.asarray(t, jp.float32)
  theta = 2.0 * jp.pi * _cycles(config, t, phase)
  half = jp.pi * config.freq * config.dt  # δ/2
  r0, r1 = _ramp(config, t), _ramp(config, t + 1.0)
  dq = amp * (r1 * 2.0 * jp.cos(theta + half) * jp.sin(half) + (r1 - r0) * jp.sin(theta))
  return jp.clip(dq / (config.dt * config.max_joint_speed), -1.0, 1.0)


# ---------------------------------------------------------------------------- sine gait
@dataclasses.dataclass(frozen=True)
class SineConfig:
  """An open-loop sine gait whose every number evolves (ours: the built-in demo's controller).

  Joint j follows ``q_j(t) = o_j + A_j sin(2π f t dt + φ_j)``.  The genome (37,) is raw and
  unbounded, ``[f, A (12), φ (12), o (12)]`` in ``robot.JOINTS`` order, and
  :func:`sine_gait` maps it into safe ranges (f in ``freq_range`` through a sigmoid, A_j in
  (0, ``amplitude_max`` of a swing / lift joint) through a sigmoid, φ_j in radians as is,
  o_j in (-``offset_max``, ``offset_max``) through tanh), so every genome is a valid gait
  and the ES needs no bounds.  The all-zero genome moves every joint in phase at half the
  largest amplitude and the middle frequency.

  Each control step commands the velocity that moves the servo's set-point onto the
  sine's next angle (clipped to the joint range), normalised by ``max_joint_speed`` and
  clipped to [-1, 1].  The set-point is the controller's own integral of its commands
  (the carry; it starts at 0, where ``Env.reset`` puts the servos), so the gait reads no
  sensor; the observation only has to have ``n_in`` columns.  LEDs are off.

  Attributes:
    n_in: observation size of the layout it runs with (not read).
    freq_range: (lo, hi) gait frequency (Hz); slower barely moves, faster outruns the servos.
    amplitude_max: largest amplitude (rad) of a (swing, lift) joint.
    offset_max: largest sine centre (rad), either sign.
    joint_range: ``robot.JOINT_RANGES`` name the targets are clipped to.
    max_joint_speed: joint speed (rad/s) of a command of 1 (``RobotConfig.max_joint_speed``).
    dt: control step (s), ``physics.CONTROL_DT``.
  """

  n_in: int = 56
  freq_range: Tuple[float, float] = (0.5, 3.0)
  amplitude_max: Tuple[float, float] = (0.6, 0.5)
  offset_max: float = 0.25
  joint_range: str = 'wide'
  max_joint_speed: float = 10.0
  dt: float = 1.0 / 30.0

  def __post_init__(self):
    check_int('SineConfig', 'n_in', self.n_in, high=MAX_LAYER_WIDTH)
    check_positive('SineConfig', 'dt', self.dt, ' (s)')
    check_numbers('SineConfig', 'freq_range', self.freq_range, 2, 0.0, low_open=True, note=' (lo, hi) Hz')
    lo, hi = self.freq_range
    if not 0 < lo < hi < 0.5 / self.dt:
      raise ValueError(
        f'SineConfig.freq_range={self.freq_range!r}; must be 0 < lo < hi < 1/(2 dt) = {0.5 / self.dt:g} Hz'
      )
    check_numbers(
      'SineConfig', 'amplitude_max', self.amplitude_max, 2, 0.0, math.pi, low_open=True, note=' (swing, lift) rad'
    )
    check_range('SineConfig', 'offset_max', self.offset_max, 0.0, math.pi, note=' (rad)')
    check_choice('SineConfig', 'joint_range', self.joint_range, sorted(robot.JOINT_RANGES))
    check_positive('SineConfig', 'max_joint_speed', self.max_joint_speed, ' (rad/s)')

  @property
  def genome_size(self) -> int:
    return 1 + 3 * N_JOINTS


@struct.dataclass
class SineGait:
  """A decoded sine genome: ``q_j(t) = offset_j + amplitude_j sin(2π freq t + phase_j)``, t in s."""

  freq: jax.Array  # () Hz
  amplitude: jax.Array  # (12,) rad
  phase: jax.Array  # (12,) rad
  offset: jax.Array  # (12,) rad


def sine_gait(config: SineConfig, genome: jax.Array) -> SineGait:
  """Raw genome (37,) -> :class:`SineGait` inside the config's bounds."""
  n, (lo, hi) = N_JOINTS, config.freq_range
  amp_max = jp.tile(jp.asarray(config.amplitude_max, jp.float32), len(robot.LEGS))
  return SineGait(
    freq=lo + (hi - lo) * jax.nn.sigmoid(genome[0]),
    amplitude=amp_max * jax.nn.sigmoid(genome[1 : 1 + n]),
    phase=genome[1 + n : 1 + 2 * n],
    offset=config.offset_max * jp.tanh(genome[1 + 2 * n : 1 + 3 * n]),
  )


def sine_genome(config: SineConfig, gait: SineGait) -> np.ndarray:
  """Inverse of :func:`sine_gait` (numpy); every value must lie strictly inside its bounds."""
  lo, hi = config.freq_range
  amp_max = np.tile(np.asarray(config.amplitude_max, np.float64), len(robot.LEGS))
  logit = lambda p: np.log(p) - np.log1p(-p)
  with np.errstate(divide='ignore', invalid='ignore'):  # a value on a bound: caught below
    parts = [
      [logit((float(gait.freq) - lo) / (hi - lo))],
      logit(np.asarray(gait.amplitude, np.float64) / amp_max),
      np.asarray(gait.phase, np.float64),
      np.arctanh(np.asarray(gait.offset, np.float64) / config.offset_max if config.offset_max else np.zeros(N_JOINTS)),
    ]
  out = np.concatenate(parts).astype(np.float32)
  if not np.isfinite(out).all():
    raise ValueError('sine_genome: a frequency, amplitude or offset lies on or outside its bound')
  return out


def tripod_sine(config: SineConfig, gait: OscillatorConfig) -> SineGait:
  """The alternating tripod of ``gait`` (:meth:`OscillatorConfig.tables`: amplitudes and
  phases) as a :class:`SineGait` (no offsets, no amplitude ramp)."""
  amp, phase = gait.tables()
  return SineGait(
    freq=np.float32(gait.freq),
    amplitude=amp,
    phase=(2.0 * np.pi * phase).astype(np.float32),
    offset=np.zeros(N_JOINTS, np.float32),
  )


@struct.dataclass
class SineCarry:
  setpoint: jax.Array  # (robots, 12) servo set-points (rad) implied by the commands so far


def make_sine(config: SineConfig = SineConfig()) -> Controller:
  """The sine-gait controller; params are the raw genome (37,) itself."""
  lo, hi = (np.asarray(robot.JOINT_RANGES[config.joint_range], np.float32).reshape(2, 2).T[k] for k in (0, 1))
  lo, hi = np.tile(lo, len(robot.LEGS)), np.tile(hi, len(robot.LEGS))  # (12,) swing, lift, ...
  per_step = config.max_joint_speed * config.dt  # set-point change of a command of 1

  def init(key):
    del key  # the search starts from the all-zero genome
    return jp.zeros(config.genome_size, jp.float32)

  def init_carry(robots: int) -> SineCarry:
    return SineCarry(setpoint=jp.zeros((robots, N_JOINTS), jp.float32))

  def apply(params, carry: SineCarry, obs, t=0):
    _check_obs('sine', obs, config.n_in)
    gait = sine_gait(config, params)
    t_next = (jp.asarray(t, jp.float32) + 1.0) * config.dt
    target = jp.clip(gait.offset + gait.amplitude * jp.sin(2.0 * jp.pi * gait.freq * t_next + gait.phase), lo, hi)
    command = jp.clip((target - carry.setpoint) / per_step, -1.0, 1.0)
    setpoint = carry.setpoint + command * per_step
    leds = jp.zeros(command.shape[:-1] + (N_ACTION - N_JOINTS,), command.dtype)
    return jp.concatenate([command, leds], axis=-1), SineCarry(setpoint=setpoint)

  flatten = lambda params: jp.asarray(params, jp.float32).reshape(-1)
  unflatten = lambda genome: genome
  return Controller(
    'sine', config, config.n_in, N_ACTION, config.genome_size, init, init_carry, apply, flatten, unflatten
  )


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
    _check_activation('CpgConfig', 'activation', self.activation)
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

  def apply(params, carry: CpgCarry, obs, t=0):
    _check_obs('cpg', obs, config.n_in)
    y = net.apply(params, obs)
    joints = y[..., :N_JOINTS]
    if config.use_oscillator:
      joints = joints * oscillator(config.oscillator, t)
    joints = jp.clip(joints, -1.0, 1.0)
    if config.use_bridge:
      carry = fsm_step(config.bridge, carry, bridge_trigger(config.bridge, obs))
      joints = jp.where((carry.state == BRIDGE)[..., None], 0.0, joints)
    return jp.concatenate([joints, y[..., N_JOINTS:]], axis=-1), carry

  size, flatten, unflatten = _genome_codec(init)
  return Controller('cpg', config, config.n_in, N_ACTION, size, init, init_carry, apply, flatten, unflatten)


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
  return Ch3Setting(_build_config(CpgConfig, {**fields, **overrides}), robots, description)


# ---------------------------------------------------------------------------- registry
_REGISTRY = {
  'elman': (ElmanConfig, make_elman),
  'mlp': (MlpConfig, make_mlp),
  'cpg': (CpgConfig, make_cpg),
  'sine': (SineConfig, make_sine),
}
CONTROLLERS = tuple(_REGISTRY)
"""Controller names :func:`make_controller` builds."""


def _build_config(cls, kwargs: dict):
  allowed = [f.name for f in dataclasses.fields(cls)]
  unknown = sorted(set(kwargs) - set(allowed))
  if unknown:
    raise ValueError(f'{cls.__name__}: unknown field(s) {unknown}; allowed: {allowed}')
  return cls(**kwargs)


ControllerConfig = Union[ElmanConfig, MlpConfig, CpgConfig, SineConfig]


def make_controller(spec: Union[str, ControllerConfig], **fields: Any) -> Controller:
  """The one controller constructor: a registry name and config fields
  (``make_controller('elman', n_in=55, n_hidden=32)``, Ch5's 55-32-14), or a config object
  (``make_controller(ch3_setting('B').controller)``, no fields then)."""
  if isinstance(spec, str):
    if spec not in _REGISTRY:
      raise ValueError(f'make_controller name={spec!r}; allowed: {sorted(_REGISTRY)}')
    cls, factory = _REGISTRY[spec]
    return factory(_build_config(cls, fields))
  for cls, factory in _REGISTRY.values():
    if type(spec) is cls:  # pylint: disable=unidiomatic-typecheck
      if fields:
        raise ValueError(
          f'make_controller: fields {sorted(fields)} given with a config object; use dataclasses.replace on the config'
        )
      return factory(spec)
  raise ValueError(
    f'make_controller spec={spec!r}; allowed: a name in {sorted(_REGISTRY)} or a config of type '
    f'{[cls.__name__ for cls, _ in _REGISTRY.values()]}'
  )
