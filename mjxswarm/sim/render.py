"""Pictures of a swarm: one ``EnvState`` to a PNG with MuJoCo's OpenGL renderer.

``render_state(env, state, 'swarm.png')`` draws one scene (the first of a batch unless
``scene=`` says otherwise) with its LEDs lit or dark as ``state.leds`` says.  The default
camera, ``'swarm'``, looks at the centre of the torsos from the distance that fits the
swarm's extent, 30° from above; ``'overview'`` also fits the arena's features (target
areas and landmarks, the step); ``'track:<i>'`` looks at robot i from its front side.
:class:`SwarmRenderer` keeps one GL context for many frames (videos); :func:`render_strip`
puts frames side by side.

The GL backend is chosen when ``mujoco`` is imported (``MUJOCO_GL``).  The CLI sets it
(:func:`choose_gl_backend`) before importing anything; a library user without a display who
left it unset gets EGL or OSMesa here at the first render, never at import.
"""

from __future__ import annotations

import copy
import ctypes.util
import math
import os
import platform
from typing import TYPE_CHECKING, Any, NamedTuple, Optional, Sequence, Union

import numpy as np

if TYPE_CHECKING:  # mujoco is imported where it is used, after choose_gl_backend
  import mujoco
  from numpy.typing import ArrayLike

  from mjxswarm.sim.physics import Env, EnvState

CAMERAS = ('swarm', 'overview', 'track:<i>')
_DEFAULT_SIZE = (960, 540)
_LED_OFF_SCALE = 0.2  # an unlit LED keeps a trace of its hue so front and rear stay apparent
_DECOR_GROUP = 3  # arenas.DECOR_GROUP: target discs and landmark poles


def choose_gl_backend() -> Optional[str]:
  """Sets ``MUJOCO_GL`` (if unset, on headless Linux) to ``egl`` or else ``osmesa``.

  Call before ``import mujoco`` (mujoco reads the variable at import).  Returns the
  value in effect; an explicit ``MUJOCO_GL`` is never changed.
  """
  if os.environ.get('MUJOCO_GL'):
    return os.environ['MUJOCO_GL']
  if platform.system() != 'Linux' or os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'):
    return None  # mujoco's default (GLFW) works with a display
  for backend, lib in (('egl', 'EGL'), ('osmesa', 'OSMesa')):
    if ctypes.util.find_library(lib):
      os.environ['MUJOCO_GL'] = backend
      if backend == 'osmesa':
        os.environ.setdefault('PYOPENGL_PLATFORM', 'osmesa')
      return backend
  return None


def _ensure_gl_context():
  """Headless fallback when mujoco was imported with ``MUJOCO_GL`` unset (GLFW, no display)."""
  from mujoco.rendering.classic import gl_context  # mujoco 4.x layout

  if getattr(gl_context, '_MUJOCO_GL', None) != '' or platform.system() != 'Linux':
    return
  if os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'):
    return
  errors = []
  for backend in ('egl', 'osmesa'):
    try:
      if backend == 'egl':
        from mujoco.egl import GLContext
      else:
        os.environ.setdefault('PYOPENGL_PLATFORM', 'osmesa')
        from mujoco.osmesa import GLContext
    except Exception as e:  # pylint: disable=broad-except
      errors.append(f'{backend}: {e}')
      continue
    gl_context.GLContext = GLContext
    gl_context._MUJOCO_GL = backend  # pylint: disable=protected-access
    return
  raise RuntimeError(
    'no headless OpenGL backend; set MUJOCO_GL=egl or MUJOCO_GL=osmesa before '
    'importing mujoco (' + '; '.join(errors) + ')'
  )


class SwarmRenderer:
  """One GL context and a render copy of ``env.mj_model`` for many frames of one scene.

  Args:
    env: a ``physics.Env`` (its ``mj_model`` and ``scene.index`` are used).
    width, height: image size in pixels.
    fovy: vertical field of view in degrees (None: the model's, 45°); a narrow one
      (telephoto) flattens depth, e.g. a swarm and a step 15 m beyond it.
  """

  def __init__(
    self, env: Env, width: int = _DEFAULT_SIZE[0], height: int = _DEFAULT_SIZE[1], fovy: Optional[float] = None
  ):
    import mujoco

    if width < 1 or height < 1:
      raise ValueError(f'width={width}, height={height}; must be >= 1')
    _ensure_gl_context()
    self.env = env
    self.width, self.height = int(width), int(height)
    m = copy.copy(env.mj_model)
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, self.width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, self.height)
    if fovy is not None:
      if not 1.0 <= fovy <= 120.0:
        raise ValueError(f'fovy={fovy}; allowed: 1 .. 120 degrees')
      m.vis.global_.fovy = float(fovy)
    self.model = m
    ix = env.scene.index
    self._led_site = np.asarray(ix.led_site)  # (N, 2)
    self._led_rgba = m.site_rgba[self._led_site].copy()  # (N, 2, 4) lit colours
    off = self._led_rgba.copy()
    off[..., :3] = _LED_OFF_SCALE * off[..., :3] + 0.05
    self._led_off_rgba = off
    self._torso = np.asarray(ix.torso_body)
    self.data = mujoco.MjData(m)
    self.option = mujoco.MjvOption()
    self.option.sitegroup[2] = 1  # LEDs and landmarks
    self.option.geomgroup[_DECOR_GROUP] = 1  # target discs, landmark poles
    self._renderer = mujoco.Renderer(m, height=self.height, width=self.width)

  def close(self) -> None:
    if self._renderer is not None:
      self._renderer.close()
      self._renderer = None

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    self.close()

  def set_state(self, state: Union[EnvState, Pose], scene: int = 0) -> None:
    """Copies one scene of ``state`` (batched or not) into the C ``MjData`` and LED colours."""
    import mujoco

    m, d = self.model, self.data
    qpos = np.asarray(state.data.qpos)
    if qpos.ndim not in (1, 2):
      raise ValueError(
        f'state.data.qpos has shape {qpos.shape}; expected (nq,) or (scenes, nq): index the extra batch axes first'
      )
    batched = qpos.ndim == 2
    pick = (lambda a: np.asarray(a)[scene]) if batched else np.asarray
    d.qpos[:] = pick(state.data.qpos)
    d.qvel[:] = pick(state.data.qvel)
    if m.na:
      d.act[:] = pick(state.data.act)
    d.ctrl[:] = pick(state.data.ctrl)
    mujoco.mj_forward(m, d)
    leds = pick(state.leds).astype(bool)  # (N, 2)
    m.site_rgba[self._led_site] = np.where(leds[..., None], self._led_rgba, self._led_off_rgba)

  def camera(
    self,
    camera: str = 'swarm',
    *,
    lookat: Optional[ArrayLike] = None,
    distance: Optional[float] = None,
    azimuth: Optional[float] = None,
    elevation: Optional[float] = None,
    torsos: Optional[ArrayLike] = None,
  ) -> mujoco.MjvCamera:
    """An ``MjvCamera`` for the state last set; keyword values override the camera's.

    ``'swarm'``: the torsos' bounding box, seen from azimuth 135° and 30° above, at the
    distance that fits every robot in the frame.  ``'overview'``: the same fit over the
    robots and the arena's features (both target areas and landmarks of ``arena``, seen
    across the field; the step face of ``step``, seen from behind the swarm along +x).
    ``'track:<i>'``: robot i from its front-right, 1 m away.  ``torsos`` (k, 3): more torso
    positions that the ``'swarm'``/``'overview'`` fit keeps in frame along with the robots'
    own (e.g. every step of a trajectory, for a camera that stays put over a video).
    """
    import mujoco

    d = self.data
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    if camera in ('swarm', 'overview'):
      points = self._robot_points(torsos)
      az, el = 135.0, -30.0
      if camera == 'overview':
        extra, view = self._arena_points()
        if extra is not None:
          points = np.concatenate([points, extra])
        if view is not None:
          az, el = view
      az = az if azimuth is None else float(azimuth)
      el = el if elevation is None else float(elevation)
      centre = 0.5 * (points.min(0) + points.max(0)) if lookat is None else np.asarray(lookat, float)
      cam.lookat[:] = centre
      cam.azimuth, cam.elevation = az, el
      cam.distance = self._fit_distance(points, centre, az, el)
    elif camera.startswith('track:'):
      try:
        i = int(camera.split(':', 1)[1])
      except ValueError:
        raise ValueError(f'camera={camera!r}; allowed: {list(CAMERAS)}') from None
      n = len(self._torso)
      if not 0 <= i < n:
        raise ValueError(f'camera={camera!r}; robot index must be in 0..{n - 1}')
      w, x, y, z = d.xquat[self._torso[i]]
      heading = math.atan2(1 - 2 * (x * x + z * z), 2 * (x * y - w * z))  # front = local +y
      # aim between the shell and the feet, from the robot's front-right
      cam.lookat[:] = d.xpos[self._torso[i]] - np.array([0.0, 0.0, 0.05])
      cam.distance = 1.0
      cam.azimuth = math.degrees(heading) + 180.0 + 60.0
      cam.elevation = -25.0
    else:
      raise ValueError(f'camera={camera!r}; allowed: {list(CAMERAS)}')
    if lookat is not None:
      cam.lookat[:] = np.asarray(lookat, dtype=float)
    if distance is not None:
      cam.distance = float(distance)
    if azimuth is not None:
      cam.azimuth = float(azimuth)
    if elevation is not None:
      cam.elevation = float(elevation)
    return cam

  def _robot_points(self, torsos=None) -> np.ndarray:
    """(8N, 3) corners of a 0.9 x 0.9 x 0.3 m box around each torso (legs included), and
    around each of ``torsos`` (k, 3) if given."""
    xyz = self.data.xpos[self._torso]
    if torsos is not None:
      xyz = np.concatenate([xyz, np.asarray(torsos, float).reshape(-1, 3)])
    corners = np.array([[sx, sy, sz] for sx in (-0.45, 0.45) for sy in (-0.45, 0.45) for sz in (-0.16, 0.12)])
    return (xyz[:, None, :] + corners[None]).reshape(-1, 3)

  def _arena_points(self):
    """Points the overview must show, and its (azimuth, elevation), for the scene's arena."""
    info = self.env.scene.info
    if 'targets' in info:  # target arena: discs and landmarks, seen across the field
      r = info['target_radius']
      pts = [(x + dx, y + dy, 0.0) for x, y in info['targets'] for dx, dy in ((-r, 0), (r, 0), (0, -r), (0, r))]
      pts += [tuple(self.data.site_xpos[k]) for k in self.env.scene.index.landmark_site]
      return np.asarray(pts, float), (90.0, -40.0)
    if 'x_face' in info:  # step: the face and a strip of the top, from behind the swarm
      hw, h, x0 = info['half_width'], info['step_height'], info['x_face']
      pts = [(x, y, z) for x in (x0, x0 + 1.0) for y in (-hw, hw) for z in (0.0, h)]
      return np.asarray(pts, float), (0.0, -25.0)
    return None, None

  def _fit_distance(self, points, lookat, azimuth, elevation, margin: float = 0.92) -> float:
    """Smallest camera distance that keeps every point inside ``margin`` of the frame."""
    fovy = math.radians(self.model.vis.global_.fovy)
    tan_v = math.tan(fovy / 2) * margin
    tan_h = math.tan(fovy / 2) * self.width / self.height * margin
    a, e = math.radians(azimuth), math.radians(elevation)
    fwd = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([math.sin(a), -math.cos(a), 0.0])
    up = np.cross(right, fwd)
    v = np.asarray(points, float) - np.asarray(lookat, float)
    depth = v @ fwd
    need = np.maximum(np.abs(v @ right) / tan_h, np.abs(v @ up) / tan_v) - depth
    return float(max(0.8, need.max()))

  def frame(
    self, state: Union[EnvState, Pose], camera: str = 'swarm', scene: int = 0, **camera_overrides: Any
  ) -> np.ndarray:
    """(height, width, 3) uint8 image of one scene of ``state``."""
    if self._renderer is None:
      raise RuntimeError('SwarmRenderer is closed')
    self.set_state(state, scene)
    cam = self.camera(camera, **camera_overrides)
    self._renderer.update_scene(self.data, camera=cam, scene_option=self.option)
    return self._renderer.render().copy()

  def pose_frame(
    self, qpos: np.ndarray, leds: np.ndarray, camera: str = 'swarm', **camera_overrides: Any
  ) -> np.ndarray:
    """(height, width, 3) uint8 image of a recorded pose: ``qpos`` (nq,) and ``leds`` (N, 2)
    of one step (e.g. of ``evo.program.Replay``'s trajectory), at rest (velocities, servo
    set-points and controls 0: they do not change the picture)."""
    m = self.model
    pose = Pose(
      data=PoseData(qpos=np.asarray(qpos), qvel=np.zeros(m.nv), act=np.zeros(m.na), ctrl=np.zeros(m.nu)),
      leds=np.asarray(leds),
    )
    return self.frame(pose, camera, **camera_overrides)


class PoseData(NamedTuple):
  """The ``MjData`` fields :meth:`SwarmRenderer.set_state` reads, for a recorded pose."""

  qpos: np.ndarray
  qvel: np.ndarray
  act: np.ndarray
  ctrl: np.ndarray


class Pose(NamedTuple):
  """A recorded pose in the shape of an ``EnvState`` for the renderer (``data``, ``leds``)."""

  data: PoseData
  leds: np.ndarray


def trajectory_strip(
  env: Env,
  qpos: np.ndarray,
  leds: np.ndarray,
  path: Optional[Union[str, os.PathLike]] = None,
  *,
  every: int = 15,
  per_row: int = 4,
  camera: str = 'swarm',
  width: int = 400,
  height: int = 300,
  **camera_overrides: Any,
) -> np.ndarray:
  """A grid of frames of a recorded trajectory (``qpos`` (T, nq), ``leds`` (T, N, 2)): one
  every ``every`` steps from step 0, ``per_row`` frames a row (a last partial row dropped
  when there is a full one); saves a PNG if ``path``."""
  qpos, leds = np.asarray(qpos), np.asarray(leds)
  if qpos.ndim != 2 or leds.shape[:1] != qpos.shape[:1]:
    raise ValueError(f'trajectory_strip: qpos {qpos.shape}, leds {leds.shape}; expected (T, nq), (T, N, 2)')
  if every < 1 or per_row < 1:
    raise ValueError(f'trajectory_strip every={every}, per_row={per_row}; both must be >= 1')
  with SwarmRenderer(env, width, height) as r:
    frames = [r.pose_frame(qpos[k], leds[k], camera, **camera_overrides) for k in range(0, len(qpos), every)]
  if len(frames) >= per_row:
    frames = frames[: len(frames) - len(frames) % per_row]
  rows = [np.concatenate(frames[i : i + per_row], axis=1) for i in range(0, len(frames), per_row)]
  return render_strip(rows, path, axis=0)


def save_png(image: np.ndarray, path: Union[str, os.PathLike]) -> None:
  from PIL import Image

  os.makedirs(os.path.dirname(os.path.abspath(str(path))), exist_ok=True)
  Image.fromarray(np.asarray(image, dtype=np.uint8)).save(str(path), optimize=True)


def render_state(
  env: Env,
  state: EnvState,
  path: Optional[Union[str, os.PathLike]] = None,
  *,
  width: int = _DEFAULT_SIZE[0],
  height: int = _DEFAULT_SIZE[1],
  camera: str = 'swarm',
  scene: int = 0,
  lookat: Optional[ArrayLike] = None,
  distance: Optional[float] = None,
  azimuth: Optional[float] = None,
  elevation: Optional[float] = None,
  fovy: Optional[float] = None,
) -> np.ndarray:
  """Renders one scene of ``state`` (an ``EnvState``, batched or not); saves a PNG if ``path``.

  Args:
    env: the ``physics.Env`` that made ``state``.
    camera: ``'swarm'`` (the torsos' centre, distance from the swarm's extent, 30° from
      above), ``'overview'`` (the swarm and the arena's features: target areas and
      landmarks, or the step) or ``'track:<i>'`` (robot i, close, from its front-right).
    scene: which scene of a batched state.
    lookat, distance, azimuth, elevation: override the camera's (m, m, degrees, degrees).
    fovy: vertical field of view (degrees; None: the model's 45°).
  Returns:
    (height, width, 3) uint8 image.
  """
  with SwarmRenderer(env, width, height, fovy) as r:
    image = r.frame(state, camera, scene, lookat=lookat, distance=distance, azimuth=azimuth, elevation=elevation)
  if path is not None:
    save_png(image, path)
  return image


def render_strip(
  frames: Sequence[np.ndarray], path: Optional[Union[str, os.PathLike]] = None, *, axis: int = 1, gap: int = 4
) -> np.ndarray:
  """Frames of equal height (axis=1: side by side) or width (axis=0: stacked), white gaps."""
  frames = [np.asarray(f, dtype=np.uint8) for f in frames]
  if not frames:
    raise ValueError('render_strip needs at least one frame')
  other = 1 - axis if axis in (0, 1) else None
  if other is None:
    raise ValueError(f'axis={axis}; allowed: 0 (stacked), 1 (side by side)')
  sizes = {f.shape[other] for f in frames}
  if len(sizes) != 1:
    raise ValueError(f'frames differ in {"height" if axis == 1 else "width"}: {sorted(sizes)}')
  parts = []
  for k, f in enumerate(frames):
    if k and gap:
      shape = list(f.shape)
      shape[axis] = gap
      parts.append(np.full(shape, 255, np.uint8))
    parts.append(f)
  strip = np.concatenate(parts, axis=axis)
  if path is not None:
    save_png(strip, path)
  return strip
