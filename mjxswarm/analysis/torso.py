"""Torso attitude of recorded replays (numpy, host side): roll, pitch and heading as the
sensors define them, and a steadiness summary (docs/results/ch4.md's torso tables)."""

from __future__ import annotations

import numpy as np

from mjxswarm.sim import robot, sensors


def _torso_mat(qpos: np.ndarray, root: int) -> np.ndarray:
  """(T, 3, 3) rotation matrices of the free joint's quaternion whose qpos starts at ``root``."""
  w, x, y, z = np.moveaxis(np.asarray(qpos)[:, root + 3 : root + 7], -1, 0)
  return np.stack(
    [  # the rotation matrix of a unit quaternion, rows
      np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
      np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
      np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ],
    -2,
  )


def torso_roll_pitch(qpos: np.ndarray, root: int = 0) -> np.ndarray:
  """(T, 2) roll and pitch (degrees) of a robot's torso in a recorded qpos (T, nq), as the
  sensors define them (:func:`sensors.roll_pitch_of`: roll about the robot's front axis,
  pitch nose up), from the quaternion of the free joint whose qpos starts at ``root``
  (``scene.index.root_qpos[r]`` for robot r; 0 for the first robot of the flat and corridor
  scenes)."""
  return np.degrees(np.asarray(sensors.roll_pitch_of(_torso_mat(qpos, root))))


def torso_heading(qpos: np.ndarray, root: int = 0) -> np.ndarray:
  """(T,) heading (degrees, 0 = +x, counter-clockwise) of a robot's front in a recorded qpos,
  as the compass sensor defines it; ``root`` as :func:`torso_roll_pitch`."""
  return np.degrees(np.asarray(robot.heading_of(_torso_mat(qpos, root))))


def torso_stats(qpos: np.ndarray, root: int = 0, skip: int = 0) -> dict:
  """Path end and torso steadiness of a recorded replay (the robot whose free joint's qpos
  starts at ``root``), from step ``skip`` on: end x, y (m), roll and pitch SD, peak tilt
  hypot(roll, pitch) and mean |roll| + |pitch| (degrees)."""
  rp = torso_roll_pitch(qpos, root)[skip:]
  q = np.asarray(qpos)
  return dict(
    x_end=float(q[-1, root]),
    y_end=float(q[-1, root + 1]),
    roll_sd_deg=float(rp[:, 0].std()),
    pitch_sd_deg=float(rp[:, 1].std()),
    max_tilt_deg=float(np.max(np.hypot(rp[:, 0], rp[:, 1]))),
    mean_abs_tilt_deg=float(np.mean(np.abs(rp).sum(-1))),
  )
