"""The hexapod robot (thesis Ch3 §3.1.2, Ch4 Fig 4.2, Ch6 Fig 6.2) and its variants.

The MJCF lives in ``xml/hexapod.xml`` and holds the ``wide`` joint ranges (Ch4+) with the
normal shell.  :func:`robot_spec` loads it as a ``mujoco.MjSpec`` and applies a
:class:`RobotConfig` (joint-range variant, shell thickness, servo limits), so a scene
attaches an already-configured robot N times.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jp
import mujoco
import numpy as np
from jax.typing import ArrayLike

from mjxswarm.config import check_choice, check_positive, is_number
from mjxswarm.sim import assets

LEGS = ('lf', 'lm', 'lr', 'rf', 'rm', 'rr')
"""Leg names: left (-x) front/middle/rear, right (+x) front/middle/rear."""
JOINTS = tuple(f'{leg}_{j}' for leg in LEGS for j in ('swing', 'lift'))
"""The 12 joints in controller order: for each leg its swing then its lift joint."""
N_JOINTS = len(JOINTS)
"""N_J of Eq A.1/A.4: 6 legs × 2 hinge joints."""
FEET = tuple(f'{leg}_foot' for leg in LEGS)
TOUCH_SITES = tuple(f'{leg}_touch' for leg in LEGS)
CONTACT_SENSORS = tuple(f'{leg}_contact' for leg in LEGS)
"""Per-foot MuJoCo contact sensors (data="found"): the number of the foot's contacts."""
BODY_GEOMS = ('shell_l', 'shell_r', 'tail')
LED_SITES = ('led_front', 'led_rear')
IR_SITES = ('ir_front_l', 'ir_front_r', 'ir_bottom', 'ir_shell_f', 'ir_shell_r')
TRIPODS = (('lf', 'rm', 'lr'), ('rf', 'lm', 'rr'))

# Joint ranges in radians: (swing_lo, swing_hi, lift_lo, lift_hi).  The thesis shows the
# ranges only in figures (Ch3 Fig 3.3 narrow, Ch4 Fig 4.2 wider); these values are ours.
JOINT_RANGES = {
  'narrow': (-0.524, 0.524, -0.436, 1.309),  # +-30 deg swing, -25..75 deg lift
  'wide': (-0.785, 0.785, -0.611, 1.396),  # +-45 deg swing, -35..80 deg lift
}
# Shell capsules: (radius, centre height).  `thick` keeps the underside where it is and
# raises the top by 3 cm (Ch6: "a thicker shell ... for more stable simulation").
SHELLS = {'normal': (0.055, 0.0), 'thick': (0.07, 0.015)}

CARAPACE_CLIMB = 0.3
"""A carapace half-width wider than the stance (feet 0.26-0.28 m to each side): for climbing."""
CARAPACE_THICKNESS = 0.04
CARAPACE_MASS = 0.4
RAMP_ANGLE = math.pi / 6
"""A ramp's slope below the horizontal (30°): a 0.3 m ramp ends 0.06 m above the floor (normal shell)."""
RAMP_MASS = 0.1

STAND_HEIGHT = 0.155
"""Torso-centre height above the floor when standing with all joints at 0 (m)."""
BODY_CLEARANCE = 0.10
"""Underside-to-floor distance when standing (m); App. A's b_IRb = 0.5224 refers to it."""


@dataclasses.dataclass(frozen=True)
class RobotConfig:
  """Robot variant.

  Attributes:
    joint_range: ``'narrow'`` (Ch3) or ``'wide'`` (Ch4 onwards).
    shell: ``'normal'`` or ``'thick'`` (Ch6).
    max_joint_speed: joint speed (rad/s) that a controller output of +-1 commands (ours).
    servo_kp: stiffness (N m/rad) of the servo that tracks the integrated target angle.
    max_torque: actuator torque limit (N m).
    carapace: half-width (m) of a flat plate laid on the shell top (ours), 0 for none.  A
      carapace wider than a climber's stance (``CARAPACE_CLIMB`` = 0.3 m) turns robots
      standing side by side into one flat platform that another robot stands on with its
      feet (docs/climbing.md); the plate spans the shell's length, its top is the shell top,
      and it takes 0.4 kg of the shell's mass (the total stays 2.68 kg).
    ramp: length (m) of a plate as wide as the carapace that slopes down from the carapace's
      rear edge at ``RAMP_ANGLE`` (ours), 0 for none; needs a carapace.  A robot behind walks up
      it onto the carapace, where a heap or row of carapace robots otherwise stands before it
      as a shell-high wall (docs/climbing.md).  It takes 0.1 kg of the shell's mass.
  """

  joint_range: str = 'wide'
  shell: str = 'normal'
  max_joint_speed: float = 10.0
  servo_kp: float = 40.0
  max_torque: float = 8.0
  carapace: float = 0.0
  ramp: float = 0.0

  def __post_init__(self):
    check_choice('RobotConfig', 'joint_range', self.joint_range, sorted(JOINT_RANGES))
    check_choice('RobotConfig', 'shell', self.shell, sorted(SHELLS))
    check_positive('RobotConfig', 'max_joint_speed', self.max_joint_speed, ' (rad/s)')
    check_positive('RobotConfig', 'servo_kp', self.servo_kp, ' (N m/rad)')
    check_positive('RobotConfig', 'max_torque', self.max_torque, ' (N m)')
    c = self.carapace
    if not is_number(c) or not (c == 0 or 0.1 <= c <= 0.4):
      raise ValueError(f'RobotConfig.carapace={c!r}; allowed: 0 (none) or a half-width in 0.1 .. 0.4 m')
    r = self.ramp
    if not is_number(r) or not (r == 0 or 0.1 <= r <= 0.4):
      raise ValueError(f'RobotConfig.ramp={r!r}; allowed: 0 (none) or a length in 0.1 .. 0.4 m')
    if r and not c:
      raise ValueError(f'RobotConfig.ramp={r!r} needs a carapace (RobotConfig.carapace in 0.1 .. 0.4 m); it is 0')

  @property
  def body_geoms(self) -> tuple:
    """Names of the robot's colliding body geoms (``BODY_GEOMS`` plus the carapace and ramp)."""
    return BODY_GEOMS + (('carapace',) if self.carapace else ()) + (('ramp',) if self.ramp else ())

  @property
  def ranges(self) -> np.ndarray:
    """(12, 2) joint ranges in controller order."""
    s_lo, s_hi, l_lo, l_hi = JOINT_RANGES[self.joint_range]
    return np.array([[s_lo, s_hi], [l_lo, l_hi]] * len(LEGS))


def robot_spec(config: RobotConfig = RobotConfig()) -> mujoco.MjSpec:
  """The hexapod as an MjSpec with ``config`` applied (ready to attach into a scene)."""
  spec = mujoco.MjSpec.from_file(str(assets.xml_path('hexapod.xml')))
  for name, rng in zip(JOINTS, config.ranges):
    spec.joint(name).range = rng
    act = spec.actuator(name)
    act.actrange = rng
    act.ctrlrange = [-config.max_joint_speed, config.max_joint_speed]
    act.forcerange = [-config.max_torque, config.max_torque]
    act.gainprm[0] = config.servo_kp
    act.biasprm[1] = -config.servo_kp
  radius, z = SHELLS[config.shell]
  for name in ('shell_l', 'shell_r'):
    geom = spec.geom(name)
    x = geom.fromto[0]
    geom.fromto = [x, -0.2, z, x, 0.2, z]
    geom.size[0] = radius
  if config.carapace:
    half_len = 0.2 + radius
    _add_plate(
      spec,
      'carapace',
      [0.0, 0.0, z + radius - CARAPACE_THICKNESS / 2],
      [1.0, 0.0, 0.0, 0.0],
      [config.carapace, half_len, CARAPACE_THICKNESS / 2],
      CARAPACE_MASS,
    )
  if config.ramp:
    # the plate's top edge on the carapace's rear top edge (local -y is the rear), sloping down
    a, t = RAMP_ANGLE, CARAPACE_THICKNESS
    up_slope = np.array([0.0, math.cos(a), math.sin(a)])  # the plate's local y, towards the front
    normal = np.array([0.0, -math.sin(a), math.cos(a)])  # its local z
    edge = np.array([0.0, -(0.2 + radius), z + radius])
    _add_plate(
      spec,
      'ramp',
      (edge - 0.5 * config.ramp * up_slope - 0.5 * t * normal).tolist(),
      [math.cos(a / 2), math.sin(a / 2), 0.0, 0.0],
      [config.carapace, config.ramp / 2, t / 2],
      RAMP_MASS,
    )
  return spec


def _add_plate(spec: mujoco.MjSpec, name: str, pos, quat, size, mass: float) -> None:
  """A box on the torso that collides as the shell does, its mass taken from the two shell
  capsules (the robot's total mass stays the same)."""
  shell = spec.geom('shell_l')
  spec.body('torso').add_geom(
    name=name,
    type=mujoco.mjtGeom.mjGEOM_BOX,
    pos=pos,
    quat=quat,
    size=size,
    mass=mass,
    contype=shell.contype,
    conaffinity=shell.conaffinity,
    condim=shell.condim,
    friction=shell.friction,
    rgba=shell.rgba,
    group=shell.group,
  )
  for shell_name in ('shell_l', 'shell_r'):
    spec.geom(shell_name).mass -= mass / 2


# ----------------------------------------------------------------------------- heading
# The robot's front is its torso's +y axis; a heading is the world angle of that axis
# (rad, 0 = +x, counter-clockwise), the angle the compass reads (Ch3 §3.2, Ch7 §7.2.2).
def yaw_quat(heading: ArrayLike) -> jax.Array:
  """Torso quaternion (..., 4) that turns the robot's front (+y) to world ``heading``."""
  yaw = jp.asarray(heading) - 0.5 * jp.pi
  return jp.stack([jp.cos(0.5 * yaw), jp.zeros_like(yaw), jp.zeros_like(yaw), jp.sin(0.5 * yaw)], -1)


def heading_of(frame: ArrayLike) -> jax.Array:
  """World heading (rad, 0 = +x) of the robot's front from torso orientations: unit
  quaternions (..., 4) (w, x, y, z, as in ``qpos``) or rotation matrices (..., 3, 3) (as
  ``xmat``).  Tilted robots: the heading of the front axis's horizontal projection."""
  frame = jp.asarray(frame)
  if frame.shape[-2:] == (3, 3):
    fx, fy = frame[..., 0, 1], frame[..., 1, 1]  # second column: the front axis in world
  elif frame.shape[-1:] == (4,):
    w, x, y, z = frame[..., 0], frame[..., 1], frame[..., 2], frame[..., 3]
    fx, fy = 2 * (x * y - w * z), 1 - 2 * (x * x + z * z)
  else:
    raise ValueError(
      f'heading_of: frame shape {frame.shape}; expected (..., 4) quaternions or (..., 3, 3) rotation matrices'
    )
  return jp.arctan2(fy, fx)
