"""Torso paths and attitude of recorded replays (numpy, host side): every robot's torso x, y
over time, roll, pitch and heading as the sensors define them, and a steadiness summary
(docs/results/ch4.md's torso tables)."""

from __future__ import annotations

from typing import Sequence, Union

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


def torso_xy(qpos: np.ndarray, roots: Union[int, Sequence[int], np.ndarray] = 0) -> np.ndarray:
  """(robots, T, 2) torso x, y of the robots whose free joints' qpos start at ``roots``
  (``scene.index.root_qpos``; one int for one robot) in a recorded qpos (T, nq) -- a
  :class:`mjxswarm.evo.program.Replay`'s (T+1, nq) -- for path figures
  (``maps.trajectories``); leading axes are kept: (E, T, nq) gives (E, robots, T, 2)."""
  q = np.asarray(qpos)
  r = np.atleast_1d(np.asarray(roots))
  if q.ndim < 2:
    raise ValueError(f'torso_xy: qpos has shape {q.shape}; allowed (T, nq) or (..., T, nq)')
  if r.ndim != 1 or r.dtype.kind not in 'iu' or not len(r) or r.min() < 0 or r.max() + 7 > q.shape[-1]:
    raise ValueError(
      f'torso_xy: roots={np.asarray(roots).tolist()}; need qpos addresses of free joints, 0 .. {q.shape[-1] - 7} '
      f'for qpos of shape {q.shape}'
    )
  return np.swapaxes(np.stack([q[..., r], q[..., r + 1]], -1), -2, -3)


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
  starts at ``root``), from step ``skip`` on: end x, y (m), roll and pitch SD, median |roll|
  and median |pitch| (a gait heeled over to one side, or nose up), peak tilt
  hypot(roll, pitch) and mean |roll| + |pitch| (degrees)."""
  rp = torso_roll_pitch(qpos, root)[skip:]
  q = np.asarray(qpos)
  return dict(
    x_end=float(q[-1, root]),
    y_end=float(q[-1, root + 1]),
    roll_sd_deg=float(rp[:, 0].std()),
    pitch_sd_deg=float(rp[:, 1].std()),
    median_abs_roll_deg=float(np.median(np.abs(rp[:, 0]))),
    median_abs_pitch_deg=float(np.median(np.abs(rp[:, 1]))),
    max_tilt_deg=float(np.max(np.hypot(rp[:, 0], rp[:, 1]))),
    mean_abs_tilt_deg=float(np.mean(np.abs(rp).sum(-1))),
  )
