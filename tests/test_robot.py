"""The robot's frame conventions (mjxswarm.sim.robot): the heading of its front (+y)."""
import mujoco
import numpy as np
import pytest

from mjxswarm.sim import robot


def test_heading_of_quaternions_and_matrices_agree_with_yaw_quat():
  """``heading_of`` reads back the heading ``yaw_quat`` was built from, from a quaternion and
  from its rotation matrix alike, also for a robot tilted about its front axis."""
  rng = np.random.default_rng(0)
  heading = rng.uniform(-3.1, 3.1, 20)
  quat = np.asarray(robot.yaw_quat(heading), np.float64)
  tilt = np.array([np.cos(0.2), 0.0, np.sin(0.2), 0.0])  # 0.4 rad about the body's +y (front)
  for q in (quat, np.stack([_mul(a, tilt) for a in quat])):
    mats = np.empty((len(q), 9))
    for i, a in enumerate(q):
      mujoco.mju_quat2Mat(mats[i], a)
    np.testing.assert_allclose(robot.heading_of(q), heading, atol=1e-5)
    np.testing.assert_allclose(robot.heading_of(mats.reshape(-1, 3, 3)), heading, atol=1e-5)
  with pytest.raises(ValueError, match='quaternions'):
    robot.heading_of(np.zeros((3, 5)))


def _mul(a, b):
  out = np.empty(4)
  mujoco.mju_mulQuat(out, a, b)
  return out
