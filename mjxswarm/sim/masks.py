"""Sensor ablations (Ch3 §3.4) as masks: which sensors see what.

A :class:`SensorMask` is applied inside the kernels of :class:`mjxswarm.sim.sensors.Sensors`
so that a switched-off sensor returns exactly what it returns when it detects nothing
(zeros); :class:`MaskParams` is the same mask as arrays, which may be traced so that one
compiled program evaluates several ablations of one scene.  :func:`ablation` names the
thesis's settings I-IX, alpha and beta.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np
from jax.typing import ArrayLike

from mjxswarm.config import check_bool, check_choice, check_numbers

IR_MODES = ('all', 'robots', 'objects', 'off')
IR_GROUPS = {'front': (0, 1), 'bottom': (2,), 'shell': (3, 4)}


@dataclasses.dataclass(frozen=True)
class SensorMask:
  """Which sensors see what (Ch3 §3.4).  A switched-off input reads 0, as when nothing is seen.

  Attributes:
    camera: False deactivates the camera (setting II).
    camera_off_x: (x_lo, x_hi): the camera reads nothing while the robot's x is inside
      (settings α and β).
    ir_front, ir_bottom, ir_shell: ``'all'``; ``'robots'`` (the sensor detects only robots:
      its other-object channel reads 0); ``'objects'`` (it cannot detect robots: its robot
      channel reads 0); ``'off'``.
    ground: False deactivates the ground sensor (Ch5).
  """

  camera: bool = True
  camera_off_x: Optional[Tuple[float, float]] = None
  ir_front: str = 'all'
  ir_bottom: str = 'all'
  ir_shell: str = 'all'
  ground: bool = True

  def __post_init__(self):
    check_bool('SensorMask', 'camera', self.camera)
    check_bool('SensorMask', 'ground', self.ground)
    for name in ('ir_front', 'ir_bottom', 'ir_shell'):
      check_choice('SensorMask', name, getattr(self, name), list(IR_MODES))
    if self.camera_off_x is not None:
      check_numbers('SensorMask', 'camera_off_x', self.camera_off_x, 2, allow_inf=True, note=' (x_lo, x_hi) or None')
      lo, hi = self.camera_off_x
      if not lo < hi:
        raise ValueError(f'SensorMask.camera_off_x={self.camera_off_x}; need x_lo < x_hi')

  def ir_channels(self) -> np.ndarray:
    """(5, 2) float: 1 where a (ray, channel) is active; channels (robot, other object)."""
    keep = {'all': (1, 1), 'robots': (1, 0), 'objects': (0, 1), 'off': (0, 0)}
    out = np.ones((5, 2), np.float32)
    for group, rays in IR_GROUPS.items():
      out[list(rays)] = keep[getattr(self, f'ir_{group}')]
    return out


class MaskParams(NamedTuple):
  """A :class:`SensorMask` as arrays, what the kernels read: numpy constants when a
  :class:`Sensors` is built, or traced values (:meth:`Sensors.with_mask`) so that one compiled
  program evaluates several ablations (Ch3 §3.4) of one scene."""

  camera: ArrayLike  # () 1 camera on, 0 off
  camera_off_x: ArrayLike  # (2,) x_lo, x_hi of the camera-off region; (inf, inf): none
  ir: ArrayLike  # (5, 2) 1 where an IR (ray, channel) is active (SensorMask.ir_channels)
  ground: ArrayLike  # () 1 ground sensor on, 0 off


def mask_params(mask: SensorMask) -> MaskParams:
  """The arrays of ``mask`` (float32 numpy)."""
  off = (math.inf, math.inf) if mask.camera_off_x is None else mask.camera_off_x
  return MaskParams(
    camera=np.float32(mask.camera),
    camera_off_x=np.asarray(off, np.float32),
    ir=mask.ir_channels(),
    ground=np.float32(mask.ground),
  )


ABLATIONS = ('I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX', 'alpha', 'beta')


def ablation(setting: str, split_x: float = 12.0) -> SensorMask:
  """The sensor settings of Ch3 §3.4 as masks.

  I: all on.  II: camera off.  III/IV: front IR only robots / never robots.  V/VI: bottom
  IR, VII/VIII: shell IRs likewise.  IX: camera and every IR off.  ``alpha`` / ``beta``:
  camera off in region α (x < ``split_x``) / β (x >= ``split_x``) of the step corridor
  (Fig 3.12; the thesis draws β as the short stretch before the step; ``split_x`` = 12 m,
  3 m before the face at 15 m, is ours).
  """
  table = {
    'I': {},
    'II': dict(camera=False),
    'III': dict(ir_front='robots'),
    'IV': dict(ir_front='objects'),
    'V': dict(ir_bottom='robots'),
    'VI': dict(ir_bottom='objects'),
    'VII': dict(ir_shell='robots'),
    'VIII': dict(ir_shell='objects'),
    'IX': dict(camera=False, ir_front='off', ir_bottom='off', ir_shell='off'),
    'alpha': dict(camera_off_x=(-math.inf, split_x)),
    'beta': dict(camera_off_x=(split_x, math.inf)),
  }
  if setting not in table:
    raise ValueError(f'ablation setting={setting!r}; allowed: {list(ABLATIONS)}')
  return SensorMask(**table[setting])
