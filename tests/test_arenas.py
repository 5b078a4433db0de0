"""A user's own field: box obstacles on the flat arena are world geometry that rays hit and
robots stand on (C MuJoCo on the scene's model, no compilation)."""
import mujoco
import numpy as np
import pytest

from mjxswarm.sim import arenas, robot, scene


def _scene(**kw):
  box = arenas.Box(center=(2.0, 0.0, 0.1), half=(0.5, 0.5, 0.1))  # a 0.2 m high block
  return scene.build_scene(scene.SceneConfig(arena=arenas.Flat(obstacles=(box,)), robots=1, **kw))


def test_box_obstacle_is_hit_by_rays_and_carries_a_robot():
  sc = _scene()
  m, d = sc.model, mujoco.MjData(sc.model)
  a = sc.index.root_qpos[0]
  d.qpos[a:a + 7] = [2.0, 0.0, 0.2 + robot.STAND_HEIGHT + 0.01, 1, 0, 0, 0]  # on the block
  mujoco.mj_forward(m, d)
  gid = np.array([-1], np.int32)
  for x, want in ((2.4, 0.2), (3.0, 0.0)):  # over the block, then beyond it
    dist = mujoco.mj_ray(m, d, np.array([x, 0.45, 3.0]), np.array([0, 0, -1.0]), None, 1, -1, gid)
    assert 3.0 - dist == pytest.approx(want, abs=1e-6)
  for _ in range(300):  # 1 s: the robot settles on the block, on its feet
    mujoco.mj_step(m, d)
  assert d.qpos[a + 2] == pytest.approx(0.2 + robot.STAND_HEIGHT, abs=0.03)


@pytest.mark.parametrize('kw, needle', [
    (dict(center=(0.0, 0.0), half=(1.0, 1.0, 1.0)), 'Box.center'),
    (dict(center=(0.0, 0.0, 0.0), half=(1.0, 0.0, 1.0)), 'Box.half'),
])
def test_bad_box_names_the_field(kw, needle):
  with pytest.raises(ValueError, match=needle):
    arenas.Box(**kw)
  with pytest.raises(ValueError, match='Flat.obstacles'):
    arenas.Flat(obstacles=[arenas.Box((0.0, 0.0, 0.1), (0.1, 0.1, 0.1))])
