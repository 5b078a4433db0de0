"""Jitted sensor kernels and the thesis's observation layouts (Ch3 §3.1.2, §3.4;
Ch5 §5.1.2; Ch7 §7.2.2; App. A).

:class:`Sensors` is built once per scene (names resolved to index arrays, the ray targets
grouped by geom type, the terrain's surface tabulated) and then only gathers: every kernel
is a pure function of ``mjx.Data`` (and the LED states), works on all N robots of a scene
as an array axis and is ``vmap``-ed over scenes by the caller.  Both MJX backends give
Data the kernels can read; the touch sensor reads the MuJoCo contact sensors that both
backends compute inside ``mjx.step``.

Kernels (shapes for one scene of N robots):

* :meth:`Sensors.camera` -> (N, radial, sectors, 2): front-coloured / rear-coloured LED
  seen per sector.
* :meth:`Sensors.ir` -> (N, 5, 2): per IR ray a robot channel and an other-object channel.
* :meth:`Sensors.touch` (N, 6), :meth:`Sensors.ground` (N,), :meth:`Sensors.joints`,
  :meth:`Sensors.roll_pitch` (N, 2), :meth:`Sensors.compass` (N, 2).
* :meth:`Sensors.observe` -> (N, obs_size) in one of the named :data:`LAYOUTS`.

Ablations (Ch3 §3.4) are a :class:`~mjxswarm.sim.masks.SensorMask` (``sim/masks.py``), applied
inside the kernels so that a switched-off sensor returns exactly what it returns when it
detects nothing (zeros); the shared geometry (bearings, roll/pitch, the terrain surface and
its rays) is ``sim/sensor_geometry.py``.  Both are re-exported here.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import TYPE_CHECKING, Dict, Optional, Tuple

import jax
import jax.numpy as jp
import mujoco
import numpy as np

from mjxswarm.config import check_choice, check_instance, check_int, check_numbers, check_range
from mjxswarm.sim import arenas, robot
from mjxswarm.sim.masks import ABLATIONS as ABLATIONS
from mjxswarm.sim.masks import IR_GROUPS as IR_GROUPS
from mjxswarm.sim.masks import IR_MODES as IR_MODES
from mjxswarm.sim.masks import MaskParams as MaskParams
from mjxswarm.sim.masks import SensorMask as SensorMask
from mjxswarm.sim.masks import ablation as ablation
from mjxswarm.sim.masks import mask_params as mask_params
from mjxswarm.sim.scene import Scene
from mjxswarm.sim.sensor_geometry import bearing_of as bearing_of
from mjxswarm.sim.sensor_geometry import hfield_surface as hfield_surface
from mjxswarm.sim.sensor_geometry import ray_surface as ray_surface
from mjxswarm.sim.sensor_geometry import roll_pitch_of as roll_pitch_of
from mjxswarm.sim.sensor_geometry import surface_height as surface_height

if TYPE_CHECKING:
  from mujoco import mjx

  from mjxswarm.sim.physics import EnvState

# ----------------------------------------------------------------------------- layouts

LAYOUTS: Dict[str, Tuple[Tuple[str, int], ...]] = {
  # Ch3 §3.2, Ch4 §4.2.2, Ch6: 12 + 10 + 6 + 12 + 12 + 2 + 2 = 56
  'ch3': (
    ('camera', 12),
    ('ir', 10),
    ('touch', 6),
    ('joint_angle', 12),
    ('joint_vel', 12),
    ('roll_pitch', 2),
    ('compass', 2),
  ),
  # Ch5 §5.2: omnidirectional camera, ground sensor, no compass: 12 + 10 + 1 + 6 + 24 + 2 = 55
  'ch5': (
    ('camera', 12),
    ('ir', 10),
    ('ground', 1),
    ('touch', 6),
    ('joint_angle', 12),
    ('joint_vel', 12),
    ('roll_pitch', 2),
  ),
  # Ch7 §7.2.2: camera 2 radial x 6 angular sectors: 24 + 10 + 6 + 24 + 2 + 2 = 68
  'ch7': (
    ('camera', 24),
    ('ir', 10),
    ('touch', 6),
    ('joint_angle', 12),
    ('joint_vel', 12),
    ('roll_pitch', 2),
    ('compass', 2),
  ),
}
LAYOUTS['ch4'] = LAYOUTS['ch3']
LAYOUTS['ch6'] = LAYOUTS['ch3']

PART_DOCS = {
  'camera': 'binary: (radial bin, sector, colour) flattened; colour 0 = front LED, 1 = rear LED;'
  ' sector 0 is the rightmost',
  'ir': 'per IR ray (front_l, front_r, bottom, shell_f, shell_r): robot channel, other-object channel, each in [0, 1]',
  'ground': '1 while the bottom IR sensor is over a target area (Ch5)',
  'touch': 'binary per foot (lf lm lr rf rm rr)',
  'joint_angle': 'joint angle mapped from its range [lo, hi] to [-1, 1], controller order',
  'joint_vel': 'joint velocity / max joint speed, clipped to [-1, 1]',
  'roll_pitch': 'torso roll and pitch (rad)',
  'compass': 'sin and cos of the heading (rad, 0 = +x)',
}


def layout_slices(layout: str) -> Dict[str, Tuple[int, int]]:
  """{part: (start, stop)} of each part of ``layout`` in the observation vector."""
  if layout not in LAYOUTS:
    raise ValueError(f'layout={layout!r}; allowed: {sorted(LAYOUTS)}')
  out, start = {}, 0
  for name, size in LAYOUTS[layout]:
    out[name] = (start, start + size)
    start += size
  return out


def ir_input(layout: str, site: str = 'ir_bottom', channel: str = 'other') -> int:
  """Index in the observation of one IR ray's channel (``PART_DOCS['ir']``): ``site`` one of
  ``robot.IR_SITES``, ``channel`` ``'robot'`` or ``'other'`` (any other object, e.g. the
  floor under the bottom ray)."""
  if site not in robot.IR_SITES:
    raise ValueError(f'ir_input site={site!r}; allowed: {list(robot.IR_SITES)}')
  if channel not in ('robot', 'other'):
    raise ValueError(f"ir_input channel={channel!r}; allowed: ['other', 'robot']")
  parts = layout_slices(layout)
  if 'ir' not in parts:
    raise ValueError(f'ir_input: layout={layout!r} has no ir part')
  return parts['ir'][0] + 2 * robot.IR_SITES.index(site) + (channel == 'other')


def obs_size(layout: str) -> int:
  return max(stop for _, stop in layout_slices(layout).values())


def layout_info(layout: str) -> dict:
  """JSON-able description of a layout (``mjxswarm info --layout``)."""
  cam = default_camera(layout)
  return dict(
    layout=layout,
    obs_size=obs_size(layout),
    parts={k: dict(start=a, stop=b, size=b - a, what=PART_DOCS[k]) for k, (a, b) in layout_slices(layout).items()},
    camera=dataclasses.asdict(cam),
  )


# ----------------------------------------------------------------------------- configs


@dataclasses.dataclass(frozen=True)
class CameraConfig:
  """The LED camera (Ch3 §3.1.2, Ch5 §5.1.2, Ch7 §7.2.2).  Field of view and range are ours.

  Attributes:
    fov_deg: horizontal field of view centred on the robot's front (360: omnidirectional).
    range: sight range (m) measured from the camera site to the LED.
    sectors: angular sectors over the field of view; sector 0 is the rightmost.
    radial_bins: equal-width rings over the range (Ch7: 2).
    landmark_channel: which colour channel(s) a landmark LED lights: ``'both'`` (ours, so a
      landmark is told from a robot), ``'front'`` or ``'rear'``.
    follow_bins: radial bins of the follow predicate's two front sectors (Ch7 A_follow):
      ``'inner'`` (ours: the section just ahead) or ``'all'``.
  """

  fov_deg: float = 120.0
  range: float = 2.0
  sectors: int = 6
  radial_bins: int = 1
  landmark_channel: str = 'both'
  follow_bins: str = 'inner'

  def __post_init__(self):
    check_range('CameraConfig', 'fov_deg', self.fov_deg, 0.0, 360.0, low_open=True, note=' (degrees)')
    check_range('CameraConfig', 'range', self.range, arenas.MIN_LENGTH, arenas.MAX_EXTENT, note=' (m)')
    if isinstance(self.sectors, bool) or not isinstance(self.sectors, int) or self.sectors < 2 or self.sectors % 2:
      raise ValueError(
        f'CameraConfig.sectors={self.sectors!r}; must be an even int >= 2'
        ' (the follow predicate uses the two central sectors)'
      )
    check_int('CameraConfig', 'radial_bins', self.radial_bins)
    check_choice('CameraConfig', 'landmark_channel', self.landmark_channel, ['both', 'front', 'rear'])
    check_choice('CameraConfig', 'follow_bins', self.follow_bins, ['all', 'inner'])

  @property
  def size(self) -> int:
    return 2 * self.sectors * self.radial_bins


def default_camera(layout: str) -> CameraConfig:
  """The thesis camera of a layout: 120° 2 m (Ch3/4/6), 360° 4 m (Ch5), 120° 4 m 2 x 6 (Ch7)."""
  if layout not in LAYOUTS:
    raise ValueError(f'layout={layout!r}; allowed: {sorted(LAYOUTS)}')
  if layout == 'ch5':
    return CameraConfig(fov_deg=360.0, range=4.0)
  if layout == 'ch7':
    return CameraConfig(fov_deg=120.0, range=4.0, radial_bins=2)
  return CameraConfig()


B_IRB = 0.5224
"""App. A: the bottom IR's standard value, read at 0.1 m body-floor distance."""
MAX_TERRAIN_SAMPLES = 4096
"""Most march points of an IR ray over the terrain (every ray of every robot evaluates
them at every step; the default 32 already resolves a 0.5 m block along a 1 m ray)."""
MAX_BISECTIONS = 60
"""Most bisections of a terrain hit: float32 distances stop changing after about 24."""


@dataclasses.dataclass(frozen=True)
class IRConfig:
  """IR / proximity rays (Ch3 §3.1.2).  A ray hitting at distance d < R reads 1 - d/R, else 0.

  The bottom ray's range follows from App. A's calibration (``bottom_at`` = (distance,
  value) = (0.1 m, 0.5224)): R = d / (1 - v) = 0.2094 m.  Front and shell ranges are ours.
  """

  front_range: float = 1.0
  shell_range: float = 0.5
  bottom_at: Tuple[float, float] = (0.1, B_IRB)
  terrain_samples: int = 32
  terrain_bisections: int = 10

  def __post_init__(self):
    for name in ('front_range', 'shell_range'):
      check_range('IRConfig', name, getattr(self, name), arenas.MIN_LENGTH, arenas.MAX_EXTENT, note=' (m)')
    check_numbers('IRConfig', 'bottom_at', self.bottom_at, 2, note=' (distance m, value)')
    d, v = self.bottom_at
    if not (d > 0 and 0 < v < 1):
      raise ValueError(f'IRConfig.bottom_at={self.bottom_at}; need distance > 0 and 0 < value < 1')
    check_int('IRConfig', 'terrain_samples', self.terrain_samples, 2, high=MAX_TERRAIN_SAMPLES)
    check_int('IRConfig', 'terrain_bisections', self.terrain_bisections, 0, high=MAX_BISECTIONS)

  @property
  def bottom_range(self) -> float:
    d, v = self.bottom_at
    return d / (1.0 - v)

  @property
  def ranges(self) -> np.ndarray:
    """(5,) ranges in robot.IR_SITES order."""
    return np.array([self.front_range, self.front_range, self.bottom_range, self.shell_range, self.shell_range])


@dataclasses.dataclass(frozen=True)
class SensorConfig:
  """Sensors of one experiment: the observation layout, camera, IR rays and ablation mask.

  ``camera=None`` takes the layout's thesis camera (:func:`default_camera`).
  """

  layout: str = 'ch4'
  camera: Optional[CameraConfig] = None
  ir: IRConfig = IRConfig()
  mask: SensorMask = SensorMask()

  def __post_init__(self):
    check_choice('SensorConfig', 'layout', self.layout, sorted(LAYOUTS))
    check_instance('SensorConfig', 'camera', self.camera, CameraConfig, optional=True)
    check_instance('SensorConfig', 'ir', self.ir, IRConfig)
    check_instance('SensorConfig', 'mask', self.mask, SensorMask)
    if self.camera is None:
      object.__setattr__(self, 'camera', default_camera(self.layout))
    want = dict(LAYOUTS[self.layout])['camera']
    if self.camera.size != want:
      raise ValueError(
        f'SensorConfig.camera gives {self.camera.size} inputs (2 x sectors x radial_bins);'
        f' layout {self.layout!r} needs {want}'
      )

  @property
  def obs_size(self) -> int:
    return obs_size(self.layout)


# ----------------------------------------------------------------------------- geometry helpers
# ----------------------------------------------------------------------------- sensors
_PRIMITIVES = (
  mujoco.mjtGeom.mjGEOM_PLANE,
  mujoco.mjtGeom.mjGEOM_SPHERE,
  mujoco.mjtGeom.mjGEOM_CAPSULE,
  mujoco.mjtGeom.mjGEOM_ELLIPSOID,
  mujoco.mjtGeom.mjGEOM_BOX,
)
"""Geom types the IR rays test with MJX's ray functions (meshes by triangle, hfields by the
terrain's surface)."""


class Sensors:
  """Sensor kernels of one scene.  Build once; every method is pure and jittable."""

  def __init__(self, scene: Scene, config: SensorConfig = SensorConfig()):
    self.scene = scene
    self.config = config
    m, ix = scene.model, scene.index
    self.robots = n = scene.robots
    self.layout = config.layout
    self.slices = layout_slices(config.layout)
    cam = config.camera
    # LED sources: every robot's front and rear LED, then the arena's landmark LEDs
    self._led_site = np.asarray(ix.led_site).reshape(-1)  # (2N,)
    self._led_owner = np.repeat(np.arange(n), 2)
    land = np.asarray(ix.landmark_site)
    self._land_site = land
    land_colour = {'both': (1.0, 1.0), 'front': (1.0, 0.0), 'rear': (0.0, 1.0)}[cam.landmark_channel]
    self._src_colour = np.concatenate(
      [np.tile(np.eye(2, dtype=np.float32), (n, 1)), np.tile(np.asarray(land_colour, np.float32), (len(land), 1))]
    )
    self._src_owner = np.concatenate([self._led_owner, np.full(len(land), -1)]).astype(np.int32)
    # IR rays hit what physically exists: the colliding geoms (robot shells, tails and
    # feet, floor, walls, step).  Leg capsules and decor do not collide, so rays pass
    # them, as robots do.  Height fields are handled through the terrain's surface.
    collide = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    self._geom_robot = np.asarray(ix.geom_robot)
    self._ray_groups = []
    from mujoco.mjx._src import ray as mjx_ray  # pinned mujoco-mjx==3.17.0
    from mujoco.mjx._src.types import GeomType

    self._mjx_ray = mjx_ray
    for gtype in _PRIMITIVES:
      ids = np.nonzero(collide & (m.geom_type == gtype))[0]
      if ids.size:  # MJX's own ray-primitive test of this geom type
        fn = mjx_ray._RAY_FUNC[GeomType(int(gtype))]  # pylint: disable=protected-access
        size = m.geom_size[ids].astype(np.float32)
        if gtype == mujoco.mjtGeom.mjGEOM_PLANE:
          # a plane collides everywhere, but MuJoCo's ray test stops at its drawn rectangle
          # (size); robots walk past it (Ch7: 120 m in an episode, the field drawn to 100 m),
          # so the rays see the plane as the feet feel it: size 0 is unbounded
          size = np.zeros_like(size)
        self._ray_groups.append((fn, ids.astype(np.int32), size))
    self._meshes = []
    for g in np.nonzero(collide & (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH))[0]:
      mid = m.geom_dataid[g]
      face = m.mesh_face[m.mesh_faceadr[mid] : m.mesh_faceadr[mid] + m.mesh_facenum[mid]]
      vert = m.mesh_vert[m.mesh_vertadr[mid] : m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
      self._meshes.append((int(g), vert[face].astype(np.float32)))
    unsupported = collide & ~np.isin(
      m.geom_type, _PRIMITIVES + (mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_HFIELD)
    )
    if unsupported.any():
      names = [m.geom(int(g)).name for g in np.nonzero(unsupported)[0]]
      raise ValueError(f'IR rays cannot hit colliding geoms {names} (cylinders): use capsules or boxes')
    terrain = getattr(scene.config.arena, 'terrain', None)
    self._surface = None if terrain is None else hfield_surface(terrain)
    self._ir_range = config.ir.ranges.astype(np.float32)
    self.mask_params = mask_params(config.mask)
    targets = scene.info.get('targets')
    self._targets = None if targets is None else (np.asarray(targets, np.float32), float(scene.info['target_radius']))
    rng = np.asarray(ix.joint_range[0], np.float32)
    self._jlo, self._jspan = rng[:, 0], rng[:, 1] - rng[:, 0]
    self._max_speed = float(scene.config.robot.max_joint_speed)

  # ------------------------------------------------------------------ camera
  def camera(self, data: mjx.Data, leds: jax.Array) -> jax.Array:
    """(N, radial_bins, sectors, 2) float 0/1: an LED of colour c seen in (ring, sector).

    Geometric, without occlusion: an LED is seen when it is switched on, belongs to
    another robot (or is a landmark), lies within ``range`` of the camera site (3-D
    distance) and its bearing in the torso's own (tilted) frame falls in the field of view
    (the camera is fixed to the torso, Ch7 §7.2.2; docs/sensors.md).
    Other robots do not occlude (the thesis's camera reports only whether LEDs are in a
    region, and robots are low next to a 2-4 m range; occlusion would cost a ray per
    robot pair and LED per step).  There is no vertical limit to the view.
    """
    cam_cfg = self.config.camera
    ix = self.scene.index
    cpos = data.site_xpos[ix.camera_site]  # (N, 3)
    cmat = data.site_xmat[ix.camera_site]  # (N, 3, 3)
    src = jp.concatenate([data.site_xpos[self._led_site], data.site_xpos[self._land_site]])
    on = jp.concatenate([leds.reshape(-1), jp.ones(len(self._land_site), bool)])
    rel = src[None, :, :] - cpos[:, None, :]  # (N, M, 3)
    local = jp.einsum('nji,nmj->nmi', cmat, rel)  # R^T rel
    dist = jp.linalg.norm(rel, axis=-1)
    bearing = bearing_of(local)
    half = math.radians(cam_cfg.fov_deg) / 2
    width = 2 * half / cam_cfg.sectors
    sector = jp.clip(jp.floor((bearing + half) / width), 0, cam_cfg.sectors - 1).astype(jp.int32)
    ring = jp.clip(jp.floor(dist / (cam_cfg.range / cam_cfg.radial_bins)), 0, cam_cfg.radial_bins - 1).astype(jp.int32)
    in_fov = jp.abs(bearing) <= half + 1e-6 if cam_cfg.fov_deg < 360 else jp.ones_like(bearing, bool)
    not_own = jp.asarray(self._src_owner)[None, :] != jp.arange(self.robots)[:, None]
    seen = on[None, :] & not_own & in_fov & (dist <= cam_cfg.range)
    hit = (
      seen[..., None, None].astype(jp.float32)
      * jax.nn.one_hot(ring, cam_cfg.radial_bins)[..., :, None]
      * jax.nn.one_hot(sector, cam_cfg.sectors)[..., None, :]
    )  # (N, M, R, S)
    out = jp.einsum('nmrs,mc->nrsc', hit, jp.asarray(self._src_colour))
    out = (out > 0).astype(jp.float32)
    return out * self._camera_on(data)[:, None, None, None]

  def with_mask(self, params: MaskParams) -> 'Sensors':
    """These sensors under another mask (``params`` may be traced: the scene, rays and layout
    stay, so masks of one scene share one compiled program)."""
    out = copy.copy(self)
    out.mask_params = params
    return out

  def _camera_on(self, data) -> jax.Array:
    p = self.mask_params
    x = data.xpos[self.scene.index.torso_body][:, 0]
    lo, hi = p.camera_off_x[0], p.camera_off_x[1]
    return p.camera * jp.where((x >= lo) & (x < hi), 0.0, 1.0)

  def follow(self, camera: jax.Array) -> jax.Array:
    """(N,) bool: an LED (either colour) in the two front sectors (Ch3 Eq 3.3, Ch4 Eq 4.6,
    Ch7 A_follow); with radial bins, the inner ring only unless ``follow_bins='all'``."""
    s = self.config.camera.sectors // 2
    front = camera[:, :, s - 1 : s + 1, :]
    if self.config.camera.follow_bins == 'inner':
      front = front[:, :1]
    return front.reshape(self.robots, -1).max(axis=-1) > 0

  # ------------------------------------------------------------------ IR
  def ir_rays(self, data: mjx.Data) -> Tuple[jax.Array, jax.Array]:
    """(N, 5, 3) origins and unit directions of the IR rays (site +z axes)."""
    site = self.scene.index.ir_site
    return data.site_xpos[site], data.site_xmat[site][..., :, 2]

  def ir_hits(self, data: mjx.Data) -> Tuple[jax.Array, jax.Array]:
    """(N, 5) distance of each ray's nearest hit (inf: none) and whether it is a robot.

    The robot's own geoms are skipped; the hit is the nearest colliding geom of the world,
    of another robot, or the terrain surface.
    """
    pnt, vec = self.ir_rays(data)
    n = self.robots
    owner = jp.repeat(jp.arange(n), 5)
    pnt, vec = pnt.reshape(-1, 3), vec.reshape(-1, 3)
    dists, robot_hit = [], []
    r = self._mjx_ray
    for fn, ids, size in self._ray_groups:
      gpos, gmat = data.geom_xpos[ids], data.geom_xmat[ids]  # (G, 3), (G, 3, 3)
      lp = jp.einsum('gji,rgj->rgi', gmat, pnt[:, None, :] - gpos[None])  # (R, G, 3)
      lv = jp.einsum('gji,rj->rgi', gmat, vec)
      d = jax.vmap(jax.vmap(fn, in_axes=(0, 0, 0)), in_axes=(None, 0, 0))(jp.asarray(size), lp, lv)
      own = jp.asarray(self._geom_robot[ids])[None, :] == owner[:, None]
      d = jp.where(own, jp.inf, d)
      dists.append(d)
      robot_hit.append(jp.broadcast_to(jp.asarray(self._geom_robot[ids] >= 0)[None], d.shape))
    for g, tri in self._meshes:
      gpos, gmat = data.geom_xpos[g], data.geom_xmat[g]
      lp = (pnt - gpos) @ gmat
      lv = vec @ gmat
      basis = jax.vmap(lambda v: jp.array(r.math.orthogonals(r.math.normalize(v))).T)(lv)
      d = jax.vmap(
        lambda p, v, b: jax.vmap(r._ray_triangle, in_axes=(0, None, None, None))(  # pylint: disable=protected-access
          jp.asarray(tri), p, v, b
        ).min()
      )(lp, lv, basis)
      dists.append(d[:, None])
      robot_hit.append(jp.zeros((d.shape[0], 1), bool))
    if self._surface is not None:
      ir = self.config.ir
      rng = jp.asarray(np.tile(self._ir_range, n))
      d = jax.vmap(lambda p, v, mx: ray_surface(self._surface, p, v, mx, ir.terrain_samples, ir.terrain_bisections))(
        pnt, vec, rng
      )
      dists.append(d[:, None])
      robot_hit.append(jp.zeros((d.shape[0], 1), bool))
    dist = jp.concatenate(dists, axis=1)
    is_robot = jp.concatenate(robot_hit, axis=1)
    k = jp.argmin(dist, axis=1)
    best = jp.take_along_axis(dist, k[:, None], axis=1)[:, 0]
    best_robot = jp.take_along_axis(is_robot, k[:, None], axis=1)[:, 0]
    return best.reshape(n, 5), best_robot.reshape(n, 5)

  def ir(self, data: mjx.Data) -> jax.Array:
    """(N, 5, 2) IR values: channel 0 robot, channel 1 other object; 1 - d/R within range R."""
    dist, is_robot = self.ir_hits(data)
    value = jp.clip(1.0 - dist / jp.asarray(self._ir_range), 0.0, 1.0)
    value = jp.where(jp.isfinite(dist), value, 0.0)
    out = jp.stack([jp.where(is_robot, value, 0.0), jp.where(is_robot, 0.0, value)], axis=-1)
    return out * jp.asarray(self.mask_params.ir)

  # ------------------------------------------------------------------ the rest
  def touch(self, data: mjx.Data) -> jax.Array:
    """(N, 6) float 0/1: the foot has at least one penetrating contact."""
    return (data.sensordata[self.scene.index.touch_sensor] > 0).astype(jp.float32)

  def target(self, data: mjx.Data) -> jax.Array:
    """(N,) int32: index of the target area under the bottom IR sensor, -1 if none (Ch5)."""
    if self._targets is None:
      return jp.full(self.robots, -1, jp.int32)
    centres, radius = self._targets
    xy = data.site_xpos[self.scene.index.ir_site[:, 2]][:, :2]
    inside = jp.linalg.norm(xy[:, None, :] - jp.asarray(centres)[None], axis=-1) <= radius
    return jp.where(inside.any(axis=1), jp.argmax(inside, axis=1), -1).astype(jp.int32)

  def ground(self, data: mjx.Data) -> jax.Array:
    """(N,) float: 1 while over a target area (Ch5 ground sensor)."""
    return (self.target(data) >= 0).astype(jp.float32) * self.mask_params.ground

  def joints(self, data: mjx.Data) -> Tuple[jax.Array, jax.Array]:
    """(N, 12) joint angles mapped to [-1, 1] over their range, velocities / max speed."""
    ix = self.scene.index
    angle = 2.0 * (data.qpos[ix.joint_qpos] - self._jlo) / self._jspan - 1.0
    vel = jp.clip(data.qvel[ix.joint_dof] / self._max_speed, -1.0, 1.0)
    return angle, vel

  def roll_pitch(self, data: mjx.Data) -> jax.Array:
    return roll_pitch_of(data.xmat[self.scene.index.torso_body])

  def compass(self, data: mjx.Data) -> jax.Array:
    """(N, 2) sin, cos of the heading of the robot's front (0 = +x)."""
    heading = robot.heading_of(data.xmat[self.scene.index.torso_body])
    return jp.stack([jp.sin(heading), jp.cos(heading)], axis=-1)

  # ------------------------------------------------------------------ assembly
  def readings(self, data: mjx.Data, leds: jax.Array) -> Dict[str, jax.Array]:
    """Every part the layout needs (masked), plus ``follow`` (N,) and ``ir_bottom`` (N,)
    (the bottom IR value, either channel, for Ch4 δ4) and ``target`` (N,) for fitness."""
    parts = {}
    need = set(self.slices)
    cam = self.camera(data, leds)
    parts['camera'] = cam.reshape(self.robots, -1)
    parts['follow'] = self.follow(cam)
    ir = self.ir(data)
    parts['ir'] = ir.reshape(self.robots, -1)
    parts['ir_bottom'] = ir[:, 2].max(axis=-1)
    parts['touch'] = self.touch(data)
    parts['target'] = self.target(data)
    if 'ground' in need:
      parts['ground'] = self.ground(data)[:, None]
    parts['joint_angle'], parts['joint_vel'] = self.joints(data)
    parts['roll_pitch'] = self.roll_pitch(data)
    parts['compass'] = self.compass(data)
    return parts

  def assemble(self, parts: Dict[str, jax.Array]) -> jax.Array:
    """(N, obs_size) observation in the layout's order."""
    return jp.concatenate(
      [parts[name].astype(jp.float32).reshape(self.robots, size) for name, size in LAYOUTS[self.layout]], axis=-1
    )

  def observe(self, state: EnvState) -> Tuple[jax.Array, Dict[str, jax.Array]]:
    """Observation (N, obs_size) and the readings of an ``EnvState``."""
    parts = self.readings(state.data, state.leds)
    return self.assemble(parts), parts
