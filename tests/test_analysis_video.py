"""Videos of a rollout: the files read back with the frames, size and timing written; the
follow camera keeps a walking robot in the middle while the overview stays put; LEDs show as
recorded; bad arguments are named."""
import warnings

import numpy as np
import pytest
from PIL import Image

from mjxswarm.analysis import video
from mjxswarm.sim import arenas, physics, render, scene

W, H = 64, 48
STEPS = 6  # recorded poses of the hand-made walk
WALK_M = 2.3  # the torso moves this far along +x over the walk (steps off the floor's checker period)


@pytest.fixture(scope='module')
def env():
  render.choose_gl_backend()
  return physics.Env(scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1)),
                     physics.PhysicsConfig(impl='jax'))


@pytest.fixture(scope='module')
def walk(env):
  """(STEPS, nq): the scene's initial pose (robot standing) with the torso slid along +x."""
  qpos = np.tile(env.mj_model.qpos0, (STEPS, 1))
  qpos[:, env.scene.index.root_qpos[0]] += np.linspace(0.0, WALK_M, STEPS)
  return qpos


@pytest.fixture(scope='module')
def frames(env, walk):
  """{camera: (STEPS, H, W, 3)} frames of the walk."""
  try:
    return {cam: np.stack(list(video.rollout_frames(env, walk, camera=cam, size=(W, H))))
            for cam in ('swarm', 'overview', 'track:0')}
  except Exception as e:  # no EGL/OSMesa on this machine: say so, do not pass silently
    pytest.skip(f'no offscreen OpenGL here ({type(e).__name__}: {e})')


def _shell(img):
  """Mask of the shell's orange (lit by the scene's lights)."""
  r, g, b = (img[..., k].astype(int) for k in range(3))
  return (r > 150) & (g > 80) & (g < 210) & (b < 100) & (r > g + 30)


def _centre_x(img):
  """Column of the shell's centroid as a fraction of the width."""
  ys, xs = np.nonzero(_shell(img))
  assert len(xs) > 0, 'no robot in the frame'
  return xs.mean() / img.shape[1]


def _read_mp4(path):
  import imageio.v2 as imageio
  with warnings.catch_warnings():  # ffmpeg is a subprocess (fork + exec): not JAX's fork hazard
    warnings.filterwarnings('ignore', message='os.fork', category=RuntimeWarning)
    reader = imageio.get_reader(str(path), format='FFMPEG')
  try:
    return np.stack([f for f in reader]), reader.get_meta_data()['fps']
  finally:
    reader.close()


def test_frames_have_the_size_and_show_the_robot(frames):
  for cam, f in frames.items():
    assert f.shape == (STEPS, H, W, 3) and f.dtype == np.uint8, cam
    assert all(_shell(img).sum() >= 3 for img in f), cam


def test_mp4_reads_back_with_every_frame_in_order(frames, tmp_path):
  f = frames['overview']
  path = video.write_video(f, tmp_path / 'sub' / 'walk.mp4', fps=30)
  back, fps = _read_mp4(path)
  assert back.shape == f.shape and fps == pytest.approx(30)
  err = np.abs(back.astype(int)[:, None] - f.astype(int)[None]).mean(axis=(2, 3, 4))  # (decoded, written)
  assert (err.argmin(axis=1) == np.arange(STEPS)).all()  # each decoded frame is its own written one
  assert err.diagonal().max() < 8  # H.264 at CRF 23: a few grey levels


def test_mp4_of_odd_sides_gets_one_repeated_edge(frames, tmp_path):
  f = frames['swarm'][:, : H - 1, : W - 1]
  back, _ = _read_mp4(video.write_video(f, tmp_path / 'odd.mp4', fps=10))
  assert back.shape == (STEPS, H, W, 3)


def test_gif_reads_back_with_frames_size_and_real_time(frames, tmp_path):
  import imageio.v3 as iio
  f = frames['swarm']
  path = video.write_video(f, tmp_path / 'walk.gif', fps=30)
  assert iio.imread(path, index=None).shape[:3] == (STEPS, H, W)
  gif = Image.open(path)
  durations = []
  for k in range(gif.n_frames):
    gif.seek(k)
    durations.append(gif.info['duration'])
  assert sum(durations) == round(1000 * STEPS / 30)  # 6 frames at 30 fps: 0.2 s
  assert set(durations) <= {30, 40}  # whole centiseconds around 33.3 ms


def test_gif_stride_and_max_width_keep_duration_and_aspect(frames, tmp_path):
  path = video.write_video(frames['swarm'], tmp_path / 'small.gif', fps=30, stride=2, max_width=W // 2)
  gif = Image.open(path)
  assert (gif.n_frames, gif.size) == (STEPS // 2, (W // 2, H // 2))
  total = 0
  for k in range(gif.n_frames):
    gif.seek(k)
    total += gif.info['duration']
  assert total == round(1000 * STEPS / 30)


def test_follow_cameras_keep_the_walking_robot_centred(frames):
  for cam in ('swarm', 'track:0'):
    xs = [_centre_x(img) for img in frames[cam]]
    assert max(abs(x - 0.5) for x in xs) < 0.15, (cam, xs)


def test_overview_stays_put_while_the_robot_crosses_it(frames):
  f = frames['overview']
  assert abs(_centre_x(f[-1]) - _centre_x(f[0])) > 0.3  # the robot crossed the picture
  # the floor did not move: only the pixels of the robot's two silhouettes change ...
  assert (f[0] != f[-1]).any(-1).mean() < 0.05
  follow = frames['swarm']
  assert (follow[0] != follow[-1]).any(-1).mean() > 0.3  # ... while the follow camera's floor slides


def test_leds_are_lit_as_recorded(env, walk):
  green = lambda img: int(((img[..., 1] > 150) & (img[..., 0] < 120) & (img[..., 2] < 140)).sum())
  leds = np.zeros((2, 1, 2), bool)
  leds[0, 0, 0] = True  # front LED lit at step 0, dark at step 1
  on, off = video.rollout_frames(env, walk[:1].repeat(2, 0), leds, camera='track:0', size=(160, 120))
  assert green(on) > 5 and green(off) < green(on) / 5


def test_every_draws_every_kth_step_from_a_scene_as_from_its_env(env, walk, frames):
  f = np.stack(list(video.rollout_frames(env.scene, walk, camera='overview', every=4, size=(W, H))))
  np.testing.assert_array_equal(f, frames['overview'][::4])


def test_bad_arguments_are_named(env, walk, frames, tmp_path):
  f = frames['swarm']
  with pytest.raises(ValueError, match="path=.*'.avi'"):
    video.write_video(f, tmp_path / 'walk.avi')
  with pytest.raises(ValueError, match='frames is empty'):
    video.write_video([], tmp_path / 'empty.mp4')
  with pytest.raises(ValueError, match=r'frames\[2\] has shape \(24, 32, 3\)'):
    video.write_video([f[0], f[1], f[2, :24, :32]], tmp_path / 'mixed.mp4')
  assert not (tmp_path / 'mixed.mp4').exists()  # no partial video left behind
  with pytest.raises(ValueError, match='fps=60'):
    video.write_video(f, tmp_path / 'fast.gif', fps=60)
  with pytest.raises(ValueError, match='stride=0'):
    video.write_video(f, tmp_path / 'walk.gif', stride=0)
  with pytest.raises(ValueError, match="camera='track:1'"):
    video.rollout_frames(env, walk, camera='track:1')
  with pytest.raises(ValueError, match="camera='top'"):
    video.rollout_frames(env, walk, camera='top')
  with pytest.raises(ValueError, match=r'qpos has shape \(6, 3\)'):
    video.rollout_frames(env, walk[:, :3])
  with pytest.raises(ValueError, match='leds has shape'):
    video.rollout_frames(env, walk, np.zeros((STEPS, 2, 2), bool))
  with pytest.raises(ValueError, match='every=0'):
    video.rollout_frames(env, walk, every=0)
  with pytest.raises(ValueError, match="path=.*'.webm'"):  # before anything compiles
    video.record_video(None, np.zeros(3), tmp_path / 'walk.webm')
  from mjxswarm.experiments import presets
  with pytest.raises(ValueError, match="camera='track:1'"):  # the demo has one robot
    video.record_video(presets.demo(), np.zeros(3), tmp_path / 'walk.mp4', camera='track:1')


def test_record_video_replays_and_keeps_real_time(tmp_path):
  from mjxswarm.evo import configs
  from mjxswarm.experiments import demo, presets

  config = configs.apply_overrides(presets.demo(), ['steps=4'])
  rec = video.record_video(config, demo.tripod_genome(config), [tmp_path / 'w.mp4', tmp_path / 'w.gif'],
                           every=2, size=(W, H), gif_stride=1)
  assert rec.frames == 3 and rec.fps == pytest.approx(15)  # steps 0, 2, 4 of 1/30 s each
  assert rec.flags == 0 and rec.terms['forward'] > 0  # the tripod walks forwards
  back, fps = _read_mp4(rec.paths[0])
  assert back.shape == (3, H, W, 3) and fps == pytest.approx(15)
  assert Image.open(rec.paths[1]).n_frames == 3


def test_write_rollout_draws_once_into_a_video_and_a_strip(env, walk, frames, tmp_path):
  """One drawing feeds an mp4 and a PNG strip (2 frames a row, the last row padded white):
  the strip's cells are the video's frames, in the order asked for."""
  paths, n, fps = video.write_rollout(env, walk, None, [tmp_path / 's.png', tmp_path / 'w.mp4'], every=2,
                                      size=(W, H), per_row=2)
  assert paths == (tmp_path / 's.png', tmp_path / 'w.mp4') and n == 3 and fps == pytest.approx(15)
  strip = np.asarray(Image.open(paths[0]).convert('RGB'))
  assert strip.shape == (2 * H + 4, 2 * W + 4, 3)  # 4-pixel gaps
  np.testing.assert_array_equal(strip[H + 4:, :W], frames['swarm'][4])
  assert (strip[H + 4:, W + 4:] == 255).all()  # the padding cell
  assert _read_mp4(paths[1])[0].shape == (3, H, W, 3)
  with pytest.raises(ValueError, match='per_row=0'):
    video.write_rollout(env, walk, None, tmp_path / 'x.png', per_row=0)
