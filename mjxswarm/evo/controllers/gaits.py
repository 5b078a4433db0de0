"""Open-loop gaits: the tripod oscillator of Ch3 Fig 3.4 and the evolvable sine gait (ours,
the demo's controller)."""

from __future__ import annotations

import dataclasses
import math
from typing import Tuple

import jax
import jax.numpy as jp
import numpy as np
from flax import struct
from jax.typing import ArrayLike

from mjxswarm.config import (
  MAX_LAYER_WIDTH,
  check_choice,
  check_int,
  check_numbers,
  check_positive,
  check_range,
)
from mjxswarm.sim import robot
from mjxswarm.sim.robot import N_JOINTS  # joint outputs of an action; the 2 LED outputs follow
from mjxswarm.evo.controllers.base import N_ACTION, Controller, check_obs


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
    check_obs('sine', obs, config.n_in)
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
