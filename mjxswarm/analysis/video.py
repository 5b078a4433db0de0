"""Videos of a controller's swarm: a recorded rollout drawn step by step, written as mp4 or GIF.

``record_video(config, genome, 'walk.mp4')`` replays ``genome`` in the config's last stage
(:class:`mjxswarm.evo.program.Replay`: the stage's scene, sensors, controller and fitness)
and writes every recorded control step as a frame, in real time: one control step is
``physics.CONTROL_DT`` = 1/30 s, so ``every=k`` (a frame every k steps) plays at 30/k fps
unless ``fps`` says otherwise.  :func:`rollout_frames` draws frames from any recorded
``qpos`` (T, nq) with C MuJoCo's OpenGL renderer (:class:`mjxswarm.sim.render.SwarmRenderer`,
EGL or OSMesa without a display); :func:`write_video` / :class:`VideoWriter` encode them,
and :func:`write_rollout` draws a recording once into several videos and image strips:

* ``.mp4``: H.264 (libx264, yuv420p, CRF 23) through imageio's FFMPEG plugin, whose
  imageio-ffmpeg package ships the ffmpeg binary.  yuv420p needs even sides: an odd width
  or height gets one edge column or row repeated.
* ``.gif``: palette-quantised (an adaptive palette per frame, no dithering), frame delays in
  whole centiseconds spread so that the total duration stays honest.  A GIF compresses
  far worse than H.264: about 10 kB a 320 x 180 frame of a robot on the flat field (5 s at
  15 fps: 0.75 MB, where the 640 x 360 mp4 at 30 fps takes 0.17 MB); ``stride`` and
  ``max_width`` keep it small.
"""

from __future__ import annotations

import math
import os
import pathlib
import warnings
from typing import Any, Callable, Dict, Iterable, Iterator, List, NamedTuple, Optional, Sequence, Tuple, Union

import jax
import numpy as np
from jax.typing import ArrayLike

from mjxswarm.evo import configs, program
from mjxswarm.sim import physics, render
from mjxswarm.sim.scene import Scene

FORMATS = ('.mp4', '.gif')
GIF_MAX_FPS = 50.0
"""GIF delays are whole centiseconds, and viewers play delays under 2 cs at 10 cs: 50 fps at most."""
DEFAULT_SIZE = (640, 360)
_CRF = 23  # libx264's default quality: a robot walking at 640 x 360 takes about 33 kB/s


def _suffix(path: Union[str, os.PathLike]) -> str:
  suffix = pathlib.Path(path).suffix.lower()
  if suffix not in FORMATS:
    raise ValueError(f'path={str(path)!r}: suffix {suffix!r}; allowed: {list(FORMATS)}')
  return suffix


def _check_positive(name: str, value: Any, integer: bool = False) -> None:
  ok = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float, np.number))
  if isinstance(value, bool) or not ok or not math.isfinite(value) or value <= 0:
    kind = 'an int >= 1' if integer else 'a number > 0'
    raise ValueError(f'{name}={value!r}; must be {kind}')


class VideoWriter:
  """Frames appended one at a time to an mp4 or GIF file (the format from ``path``'s suffix).

  Args:
    path: ``*.mp4`` or ``*.gif``; parent folders are made.
    fps: frames per second of the frames appended.
    stride: keep every ``stride``-th frame (the first one, then every stride-th), each shown
      ``stride / fps`` s, so the video keeps its duration (mainly to keep GIFs small).
    max_width: frames wider than this are scaled down (aspect kept; Lanczos).
    colors: GIF palette size, 2..256.

  The file is opened at the first frame (its size fixes the video's) and finished by
  :meth:`close`; a frame whose shape differs from the first raises ``ValueError`` and
  removes the partial file.  Use as a context manager.
  """

  def __init__(
    self,
    path: Union[str, os.PathLike],
    fps: float = 30.0,
    *,
    stride: int = 1,
    max_width: Optional[int] = None,
    colors: int = 256,
  ):
    self.format = _suffix(path)
    _check_positive('fps', fps)
    _check_positive('stride', stride, integer=True)
    if max_width is not None:
      _check_positive('max_width', max_width, integer=True)
    if isinstance(colors, bool) or not isinstance(colors, (int, np.integer)) or not 2 <= colors <= 256:
      raise ValueError(f'colors={colors!r}; must be an int in 2..256')
    self.fps = float(fps) / stride
    if self.format == '.gif' and self.fps > GIF_MAX_FPS:
      raise ValueError(
        f'fps={fps!r} with stride={stride}: {self.fps:g} GIF frames a second; allowed: at most '
        f'{GIF_MAX_FPS:g} (delays are whole centiseconds, shorter ones play slow): raise stride'
      )
    self.path = pathlib.Path(path)
    self.stride, self.max_width, self.colors = int(stride), max_width, int(colors)
    self.seen = 0  # frames appended
    self.written = 0  # frames kept (every stride-th)
    self.shape: Optional[Tuple[int, ...]] = None  # of the frames appended
    self.size: Optional[Tuple[int, int]] = None  # (width, height) of the video
    self.closed = False
    self._mp4 = None
    self._gif: list = []

  def __enter__(self) -> 'VideoWriter':
    return self

  def __exit__(self, exc_type, *exc) -> None:
    if exc_type is None:
      self.close()
    else:
      self.discard()

  def append(self, frame: ArrayLike) -> None:
    """Adds one (height, width, 3) uint8 RGB frame."""
    if self.closed:
      raise RuntimeError(f'VideoWriter for {str(self.path)!r} is closed')
    frame = np.asarray(frame)
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
      self.discard()
      raise ValueError(
        f'frames[{self.seen}] has shape {frame.shape} and dtype {frame.dtype}; expected (height, width, 3) uint8'
      )
    if self.shape is None:
      self.shape = frame.shape
    elif frame.shape != self.shape:
      self.discard()
      raise ValueError(
        f'frames[{self.seen}] has shape {frame.shape}; frames[0] had {self.shape}: all frames must share one shape'
      )
    k, self.seen = self.seen, self.seen + 1
    if k % self.stride:
      return
    frame = self._scaled(frame)
    if self.format == '.mp4':
      self._append_mp4(frame)
    else:
      self._append_gif(frame)
    self.written += 1

  def close(self) -> pathlib.Path:
    """Finishes the file; returns its path.  ``ValueError`` if no frame was appended."""
    if self.closed:
      return self.path
    if self.written == 0:
      self.discard()
      raise ValueError(f'frames is empty: nothing to write to {str(self.path)!r}')
    if self._mp4 is not None:
      self._mp4.close()
      self._mp4 = None
    if self._gif:
      self._write_gif()
      self._gif = []
    self.closed = True
    return self.path

  def _scaled(self, frame: np.ndarray) -> np.ndarray:
    h, w = frame.shape[:2]
    if self.max_width is None or w <= self.max_width:
      return frame
    from PIL import Image

    size = (int(self.max_width), max(1, round(h * self.max_width / w)))
    return np.asarray(Image.fromarray(frame).resize(size, Image.Resampling.LANCZOS))

  def _append_mp4(self, frame: np.ndarray) -> None:
    h, w = frame.shape[:2]
    frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode='edge')  # yuv420p: even sides
    with warnings.catch_warnings():
      # ffmpeg starts (fork + exec, at the first frame) as a subprocess: JAX's warning
      # about forking a multithreaded process is for forks that go on running Python
      warnings.filterwarnings('ignore', message='os.fork', category=RuntimeWarning)
      if self._mp4 is None:
        import imageio.v2 as imageio

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.size = (frame.shape[1], frame.shape[0])
        self._mp4 = imageio.get_writer(
          str(self.path),
          format='FFMPEG',
          mode='I',
          fps=self.fps,
          codec='libx264',
          pixelformat='yuv420p',
          quality=None,
          ffmpeg_params=['-crf', str(_CRF)],
          macro_block_size=1,
          ffmpeg_log_level='error',
        )
      self._mp4.append_data(frame)

  def _append_gif(self, frame: np.ndarray) -> None:
    from PIL import Image

    if not self._gif:
      self.size = (frame.shape[1], frame.shape[0])
    image = Image.fromarray(frame).quantize(self.colors, Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    self._gif.append(image)

  def _write_gif(self) -> None:
    # delays in whole centiseconds, each the rounding of a running clock, so that n frames
    # last n / fps seconds whatever fps is (30 fps: 3, 3, 4 cs, ...)
    clock = np.round(np.arange(len(self._gif) + 1) * 100.0 / self.fps)
    durations = [int(10 * max(1, d)) for d in np.diff(clock)]  # ms
    self.path.parent.mkdir(parents=True, exist_ok=True)
    first, *rest = self._gif
    first.save(str(self.path), save_all=True, append_images=rest, duration=durations, loop=0, optimize=False)

  def discard(self) -> None:
    """Drops what was written so far and removes the file (a partial one would look like a
    video); the writer takes no more frames."""
    if self._mp4 is not None:
      self._mp4.close()
      self._mp4 = None
      self.path.unlink(missing_ok=True)
    self._gif = []
    self.closed = True


def write_video(
  frames: Iterable[ArrayLike],
  path: Union[str, os.PathLike],
  fps: float = 30.0,
  *,
  stride: int = 1,
  max_width: Optional[int] = None,
  colors: int = 256,
) -> pathlib.Path:
  """Writes ``frames`` ((height, width, 3) uint8 each; an array (T, h, w, 3) or any iterable,
  e.g. :func:`rollout_frames`, consumed as it goes) to ``path``: ``*.mp4`` (H.264) or
  ``*.gif`` (palette-quantised) by its suffix.  ``fps`` is the rate of ``frames``;
  ``stride``, ``max_width`` and ``colors`` as :class:`VideoWriter`.  Returns the path.
  ``ValueError`` names the argument for an unknown suffix, no frames, frames of different
  shapes or a GIF faster than ``GIF_MAX_FPS``."""
  with VideoWriter(path, fps, stride=stride, max_width=max_width, colors=colors) as writer:
    for frame in frames:
      writer.append(frame)
  return writer.path


def _as_env(scene_or_env: Union[Scene, physics.Env]) -> physics.Env:
  if isinstance(scene_or_env, physics.Env):
    return scene_or_env
  if isinstance(scene_or_env, Scene):  # rendering reads only the C model and index table
    return physics.Env(scene_or_env, physics.PhysicsConfig(impl='jax'))
  raise ValueError(f'scene_or_env={type(scene_or_env).__name__}; must be a scene.Scene or a physics.Env')


def _check_camera(camera: str, robots: int) -> None:
  if camera in ('swarm', 'overview'):
    return
  if isinstance(camera, str) and camera.startswith('track:'):
    i = camera.split(':', 1)[1]
    if i.isdigit() and int(i) < robots:
      return
    raise ValueError(f'camera={camera!r}; the robot index must be in 0..{robots - 1}')
  raise ValueError(f'camera={camera!r}; allowed: {list(render.CAMERAS)}')


def _check_frame_args(camera: str, every: int, size: Tuple[int, int], overrides: dict, robots: int) -> None:
  _check_positive('every', every, integer=True)
  if not isinstance(size, (tuple, list)) or len(size) != 2:
    raise ValueError(f'size={size!r}; must be (width, height)')
  for v in size:
    _check_positive('size', v, integer=True)
  _check_camera(camera, robots)
  unknown = set(overrides) - {'lookat', 'distance', 'azimuth', 'elevation'}
  if unknown:
    raise ValueError(f'camera_overrides {sorted(unknown)}; allowed: lookat, distance, azimuth, elevation')


def rollout_frames(
  scene_or_env: Union[Scene, physics.Env],
  qpos: ArrayLike,
  leds: Optional[ArrayLike] = None,
  camera: str = 'swarm',
  every: int = 1,
  size: Tuple[int, int] = DEFAULT_SIZE,
  **camera_overrides: Any,
) -> Iterator[np.ndarray]:
  """Frames of a recorded rollout: one (height, width, 3) uint8 image every ``every`` steps
  from step 0, drawn lazily with one GL context (``np.stack(list(...))`` for an array).

  Args:
    scene_or_env: the ``scene.Scene`` or ``physics.Env`` the rollout ran in.
    qpos: (T, nq) recorded positions (``Replay``'s ``qpos``).
    leds: (T, N, 2) recorded LED states (front, rear), lit where true; None: all dark.
    camera: ``'swarm'`` (re-aimed every frame at the swarm's centre, at the distance that
      fits it), ``'overview'`` (one fixed camera fitted to every recorded torso position and
      the arena's features) or ``'track:<i>'`` (follows robot i from its front-right).
    every: control steps between frames.
    size: (width, height) in pixels.
    camera_overrides: ``lookat``, ``distance``, ``azimuth``, ``elevation`` fixed for every
      frame (:meth:`SwarmRenderer.camera`).
  Bad arguments raise ``ValueError`` here, before anything is drawn.
  """
  env = _as_env(scene_or_env)
  qpos = np.asarray(qpos)
  nq, n = env.mj_model.nq, env.robots
  if qpos.ndim != 2 or qpos.shape[1] != nq or len(qpos) == 0:
    raise ValueError(f'qpos has shape {qpos.shape}; expected (T >= 1, {nq}) for this scene')
  if leds is None:
    leds = np.zeros((len(qpos), n, 2), bool)
  leds = np.asarray(leds)
  if leds.shape != (len(qpos), n, 2):
    raise ValueError(f'leds has shape {leds.shape}; expected {(len(qpos), n, 2)} (steps, robots, front/rear)')
  _check_frame_args(camera, every, size, camera_overrides, n)
  return _frames(env, qpos, leds, camera, int(every), (int(size[0]), int(size[1])), camera_overrides)


def _frames(env, qpos, leds, camera, every, size, overrides) -> Iterator[np.ndarray]:
  with render.SwarmRenderer(env, *size) as r:
    if camera == 'overview':  # fitted once to the whole path, then left in place
      root = np.asarray(env.scene.index.root_qpos)
      torsos = qpos[:, root[:, None] + np.arange(3)]  # (T, N, 3): a free joint's qpos is its body's position
      r.set_state(_pose(r.model, qpos[0], leds[0]))
      cam = r.camera('overview', torsos=torsos, **overrides)
      overrides = dict(lookat=np.array(cam.lookat), distance=cam.distance, azimuth=cam.azimuth, elevation=cam.elevation)
    for k in range(0, len(qpos), every):
      yield r.pose_frame(qpos[k], leds[k], camera, **overrides)


def _pose(model, qpos, leds) -> render.Pose:
  zeros = np.zeros
  return render.Pose(render.PoseData(qpos, zeros(model.nv), zeros(model.na), zeros(model.nu)), np.asarray(leds))


class Recording(NamedTuple):
  """What :func:`record_video` wrote and measured."""

  paths: Tuple[pathlib.Path, ...]  # the videos, in the order asked
  terms: Dict[str, float]  # the replay's fitness terms
  flags: int  # physics.describe_flags names the bits (0: a clean run)
  frames: int  # frames drawn (before a GIF's stride)
  fps: float  # frames per second of the drawn frames


def record_video(
  config: configs.EvolveConfig,
  genome: ArrayLike,
  path: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
  key: Optional[jax.Array] = None,
  steps: Optional[int] = None,
  camera: str = 'swarm',
  every: int = 1,
  fps: Optional[float] = None,
  size: Tuple[int, int] = DEFAULT_SIZE,
  *,
  gif_stride: int = 2,
  gif_max_width: Optional[int] = 320,
  **camera_overrides: Any,
) -> Recording:
  """Replays ``genome`` once in ``config``'s last stage and writes its video.

  Args:
    config: an ``EvolveConfig`` without a sweep (``program.trial_config`` narrows one).
    genome: (genome_size,) flat controller parameters (e.g. a row of ``best_genomes.npy``).
    path: one path or several (``*.mp4``, ``*.gif``): each frame is drawn once and written to all.
    key: PRNG key of the replay (start jitter and headings; None: ``jax.random.key(config.seed)``).
    steps: control steps to replay (None: the stage's).
    camera: as :func:`rollout_frames`.
    every: control steps between frames.
    fps: playback rate (None: real time, ``1 / (every * physics.CONTROL_DT)``, 30 / every).
    size: (width, height) of the frames.
    gif_stride, gif_max_width: a GIF keeps every ``gif_stride``-th frame (at the same
      real-time pace) and is scaled down to ``gif_max_width`` (None: as drawn).
  Returns:
    :class:`Recording`: the paths, fitness terms, physics flags, frame count and fps.
  """
  paths = _paths(path)
  _check_frame_args(camera, every, size, camera_overrides, config.stages[-1].scene.robots)
  replay = program.Replay(config, steps=steps)
  key = jax.random.key(config.seed) if key is None else key
  qpos, leds, terms, flags = replay(genome, key)
  written, frames, fps = write_rollout(
    replay.env,
    qpos,
    leds,
    paths,
    camera,
    every,
    fps,
    size,
    gif_stride=gif_stride,
    gif_max_width=gif_max_width,
    **camera_overrides,
  )
  return Recording(written, terms, flags, frames, fps)


def _paths(path: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]], strips: bool = False) -> List[str]:
  """``path`` as a list of outputs, each a video (``FORMATS``) or, with ``strips``, a .png."""
  paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
  if not paths:
    raise ValueError('path is empty; give one or more *.mp4 / *.gif paths')
  for p in paths:
    if not (strips and pathlib.Path(p).suffix.lower() == '.png'):
      _suffix(p)
  return paths


def write_rollout(
  scene_or_env: Union[Scene, physics.Env],
  qpos: ArrayLike,
  leds: Optional[ArrayLike],
  path: Union[str, os.PathLike, Sequence[Union[str, os.PathLike]]],
  camera: str = 'swarm',
  every: int = 1,
  fps: Optional[float] = None,
  size: Tuple[int, int] = DEFAULT_SIZE,
  *,
  gif_stride: int = 2,
  gif_max_width: Optional[int] = 320,
  per_row: int = 4,
  **camera_overrides: Any,
) -> Tuple[Tuple[pathlib.Path, ...], int, float]:
  """Draws a recorded rollout (:func:`rollout_frames`' arguments) into each of ``path``'s
  files, every frame drawn once: ``*.mp4``, ``*.gif`` (as :func:`record_video`) or ``*.png``
  (an image strip, ``per_row`` frames a row, the last row padded white).  ``fps`` None: real
  time, ``1 / (every * physics.CONTROL_DT)``.  Returns (paths, frames drawn, fps)."""
  paths = _paths(path, strips=True)
  if isinstance(per_row, bool) or not isinstance(per_row, int) or per_row < 1:
    raise ValueError(f'per_row={per_row!r}; must be an int >= 1')
  fps = 1.0 / (every * physics.CONTROL_DT) if fps is None else fps
  is_png = [pathlib.Path(p).suffix.lower() == '.png' for p in paths]
  frames_of = rollout_frames(scene_or_env, qpos, leds, camera, every, size, **camera_overrides)
  writers = {
    i: VideoWriter(p, fps, stride=gif_stride, max_width=gif_max_width) if _suffix(p) == '.gif' else VideoWriter(p, fps)
    for i, (p, png) in enumerate(zip(paths, is_png))
    if not png
  }
  strip: Optional[List[np.ndarray]] = [] if any(is_png) else None
  frames = write_frames(frames_of, list(writers.values()), None if strip is None else strip.append)
  written = {i: w.close() for i, w in writers.items()}
  if strip is not None:
    strip += [np.full_like(strip[0], 255)] * (-len(strip) % per_row)
    rows = [render.render_strip(strip[i : i + per_row], axis=1) for i in range(0, len(strip), per_row)]
    for i, p in enumerate(paths):
      if is_png[i]:
        pathlib.Path(p).parent.mkdir(parents=True, exist_ok=True)
        render.render_strip(rows, p, axis=0)
        written[i] = pathlib.Path(p)
  return tuple(written[i] for i in range(len(paths))), frames, float(fps)


def write_frames(
  frames: Iterable[np.ndarray], writers: Sequence['VideoWriter'], each: Optional[Callable[[np.ndarray], Any]] = None
) -> int:
  """Appends every frame to every writer (and passes it to ``each``, e.g. a list's append);
  returns the count.  On any error (a bad frame, Ctrl-C) every writer's partial file is
  discarded and the error raised; the caller closes the writers."""
  n = 0
  try:
    for frame in frames:
      for w in writers:
        w.append(frame)
      if each is not None:
        each(frame)
      n += 1
  except BaseException:
    for w in writers:
      w.discard()
    raise
  return n
