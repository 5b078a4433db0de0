"""Thesis arenas, composed into a ``mujoco.MjSpec``.

| name       | thesis                          | content |
|------------|---------------------------------|---------|
| `flat`     | Ch4 Env-0, Ch5 preliminary      | a plane |
| `corridor` | Ch3 Env-1, Ch4 Env-1, Ch7       | closed by four 1 m walls: sides along x from x = -5 to x = 45 m, ends across the width |
| `step`     | Ch3 Env-2, Ch6                  | the corridor with a step (0.36/0.45/0.54 m; vertical, acute or obtuse face, Ch3 Fig 3.10); walls >= step + 0.6 m |
| `rough`    | Ch5 Env-2, Ch7 §7.5             | cuboid blocks on a sine surface (height field), Δh and ω |
| `arena`    | Ch5                             | square field closed by 1 m walls, two target areas with LED landmarks |

Wall heights are ours.  Robots climb onto each other (in the step arena, Ch3 Env-2 and
Ch6, and in the Ch5 field), and a robot standing on another reaches
0.21 m (its own shell top) + 0.21 m (the lower shell) + ~0.1 m (a raised foot) above the
surface the lower one stands on.  So every wall rises at least ``CLIMB_CLEARANCE`` = 0.6 m
above the highest surface a robot can stand on (floor, step top, terrain top); the default
is ``DEFAULT_WALL_HEIGHT`` = 1.0 m, and the step's default is
``max(1.0, height + 0.6)`` (1.0/1.05/1.14 m for the thesis's 0.36/0.45/0.54 m).  A lower
explicit ``wall_height`` is refused at construction.

Every static collision geom is in contype bit 1 ("world", see xml/README.md).  Decorative
geoms (target discs, landmark poles) have contype 0 and live in geom group 3, which rays
skip.  Dimensions the thesis gives only in figures are ours and are config fields.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Optional, Tuple, Union

import mujoco
import numpy as np

from mjxswarm.config import check_choice, check_instance, check_int, check_numbers, check_range

WORLD_BITS = dict(contype=1, conaffinity=0)
DECOR_GROUP = 3
CLIMB_CLEARANCE = 0.6
"""Least wall height above the highest standing surface (m): two stacked robots and a foot."""
DEFAULT_WALL_HEIGHT = 1.0
"""Default wall height of the corridor and the target arena (m)."""


MAX_EXTENT = 1.0e4
"""Largest length or |coordinate| of an arena or a start layout (m): MJX steps in float32,
whose resolution at 10 km is about 1 mm, the scale of a foot's contact."""
MAX_TERRAIN_SAMPLES = 1 << 22
"""Most height-field samples of a :class:`Terrain` (16 MiB of float32): the field sits in
the model on every device and is tabulated again for the IR rays.  Ch7's 60 × 160 m
region at the default 0.5 m blocks and 4 samples per block is 614 400."""


MIN_LENGTH = 1.0e-3
"""Smallest size of an arena part (m): what float32 resolves at ``MAX_EXTENT``."""


def _length(owner: str, field: str, value, strict: bool = True, note: str = '') -> None:
  """A finite length in [MIN_LENGTH, MAX_EXTENT] (``strict``) or [0, MAX_EXTENT]."""
  check_range(owner, field, value, MIN_LENGTH if strict else 0.0, MAX_EXTENT, note=note or ' (m)')


def _coordinate(owner: str, field: str, value) -> None:
  check_range(owner, field, value, -MAX_EXTENT, MAX_EXTENT, note=' (m)')


def _check_name(cfg):
  default = type(cfg).name  # the class attribute holds the field's default
  if cfg.name != default:
    raise ValueError(
      f'{type(cfg).__name__}.name={cfg.name!r}; must be {default!r} '
      '(the name selects the arena\'s kernels and start layout)'
    )


def _check_wall(owner: str, wall_height, floor_top: float, what: str):
  need = floor_top + CLIMB_CLEARANCE
  _length(owner, 'wall_height', wall_height)
  if wall_height < need - 1e-9:
    raise ValueError(
      f'{owner}.wall_height={wall_height!r}; must be >= {need:.3g} m '
      f'({what} {floor_top:.3g} m + CLIMB_CLEARANCE {CLIMB_CLEARANCE} m: robots '
      'climb onto each other)'
    )


@dataclasses.dataclass(frozen=True)
class Terrain:
  """Cuboid blocks whose tops follow a sine surface (Ch5 Fig 5.2, Ch7 Fig 7.9).

  Block (i, j) with centre (x, y) has top height
  ``h = Δh/4 · (2 + sin(ω x) + sin(ω y))`` (ours: the thesis gives Δh as the highest minus
  lowest point and ω as the frequency), so heights span [0, Δh].  The blocks are a MuJoCo
  height field sampled ``samples_per_block`` times per block side: the tops are flat and
  neighbouring blocks meet in a ramp one sample wide (an exact cuboid field would need one
  geom per block, which MJX cannot afford over a 60 × 160 m region).
  """

  delta_h: float = 0.2
  omega: float = 1.0
  region: Tuple[float, float, float, float] = (-10.0, 10.0, -10.0, 10.0)  # x0, x1, y0, y1
  block: float = 0.5
  samples_per_block: int = 4

  def __post_init__(self):
    check_numbers('Terrain', 'region', self.region, 4, -MAX_EXTENT, MAX_EXTENT, note=' (x0, x1, y0, y1 in m)')
    x0, x1, y0, y1 = self.region
    if not (x1 > x0 and y1 > y0):
      raise ValueError(f'Terrain.region={self.region}; need x0 < x1 and y0 < y1')
    _length('Terrain', 'delta_h', self.delta_h, strict=False)
    # |ω| up to 1 / MIN_LENGTH: a 6 mm period, finer than any block can show
    check_range('Terrain', 'omega', self.omega, -1.0 / MIN_LENGTH, 1.0 / MIN_LENGTH, note=' (rad/m)')
    _length('Terrain', 'block', self.block)
    check_int('Terrain', 'samples_per_block', self.samples_per_block, 2)
    # in floats: a tiny block or a huge samples_per_block must not build a huge int first
    samples = math.ceil((x1 - x0) / self.block) * math.ceil((y1 - y0) / self.block) * float(self.samples_per_block) ** 2
    if samples > MAX_TERRAIN_SAMPLES:
      raise ValueError(
        f'Terrain.block={self.block!r}, Terrain.samples_per_block={self.samples_per_block!r}: the '
        f'region {self.region} would hold {samples:.3g} height-field samples; at most '
        f'{MAX_TERRAIN_SAMPLES} (MAX_TERRAIN_SAMPLES): use larger blocks, fewer samples per block or '
        'a smaller region'
      )

  @property
  def shape(self) -> Tuple[int, int]:
    """(nrow, ncol) of the height field: rows run along y, columns along x."""
    x0, x1, y0, y1 = self.region
    nbx = int(math.ceil((x1 - x0) / self.block))
    nby = int(math.ceil((y1 - y0) / self.block))
    return nby * self.samples_per_block, nbx * self.samples_per_block

  def block_heights(self) -> np.ndarray:
    """(blocks_y, blocks_x) top heights of the blocks."""
    x0, _, y0, _ = self.region
    nrow, ncol = self.shape
    k = self.samples_per_block
    xc = x0 + (np.arange(ncol // k) + 0.5) * self.block
    yc = y0 + (np.arange(nrow // k) + 0.5) * self.block
    sx, sy = np.sin(self.omega * xc), np.sin(self.omega * yc)
    return self.delta_h / 4.0 * (2.0 + sy[:, None] + sx[None, :])

  def samples(self) -> np.ndarray:
    """(nrow, ncol) height-field samples in metres."""
    k = self.samples_per_block
    return np.repeat(np.repeat(self.block_heights(), k, axis=0), k, axis=1)

  def extent(self) -> Tuple[float, float, float, float]:
    """(x0, x1, y0, y1) covered by the sample grid (a whole number of blocks)."""
    x0, _, y0, _ = self.region
    nrow, ncol = self.shape
    k = self.samples_per_block
    return x0, x0 + ncol // k * self.block, y0, y0 + nrow // k * self.block


@dataclasses.dataclass(frozen=True)
class Box:
  """A static box obstacle (world geometry: robots collide with it, IR rays and the camera's
  occlusion see it): centre (x, y, z) and half sizes (hx, hy, hz) in m, axis-aligned."""

  center: Tuple[float, float, float]
  half: Tuple[float, float, float]

  def __post_init__(self):
    check_numbers('Box', 'center', self.center, 3, -MAX_EXTENT, MAX_EXTENT, note=' (m)')
    check_numbers('Box', 'half', self.half, 3, MIN_LENGTH, MAX_EXTENT, note=' (m)')


@dataclasses.dataclass(frozen=True)
class Flat:
  """Plane z = 0 (Ch4 Env-0), optionally with static box ``obstacles`` (ours: a user's own
  field -- blocks, low walls, platforms -- without a new arena type)."""

  name: str = 'flat'
  size: float = 100.0
  obstacles: Tuple[Box, ...] = ()

  def __post_init__(self):
    _check_name(self)
    _length('Flat', 'size', self.size)
    if not (isinstance(self.obstacles, tuple) and all(isinstance(b, Box) for b in self.obstacles)):
      raise ValueError(f'Flat.obstacles={self.obstacles!r}; must be a tuple of arenas.Box')


@dataclasses.dataclass(frozen=True)
class Corridor:
  """A closed corridor along x (Ch3/Ch4 Env-1, Ch7).  Sizes are ours (thesis: figures only).

  Inner faces: the side walls ``wall_left``/``wall_right`` at y = ±``width``/2, the end walls
  ``wall_back`` at x = ``x_start`` (behind the start) and ``wall_front`` at x = ``x_end``.
  The end walls span the width and both side walls' thickness, the side walls run on to the
  end walls' outer faces, so the corners are closed.  ``wall_height``: at least
  ``CLIMB_CLEARANCE`` (0.6 m) above the floor, since robots climb onto each other (module
  docstring).
  """

  name: str = 'corridor'
  width: float = 4.0
  x_start: float = -5.0
  x_end: float = 45.0
  wall_height: float = DEFAULT_WALL_HEIGHT
  wall_thickness: float = 0.2

  def __post_init__(self):
    self._check_corridor()

  def _check_corridor(self):
    owner = type(self).__name__
    _check_name(self)
    _length(owner, 'width', self.width)
    _coordinate(owner, 'x_start', self.x_start)
    _coordinate(owner, 'x_end', self.x_end)
    if not self.x_start < self.x_end:
      raise ValueError(f'{owner}.x_start={self.x_start!r}, {owner}.x_end={self.x_end!r}; need x_start < x_end')
    _length(owner, 'wall_thickness', self.wall_thickness)
    _check_wall(owner, self.wall_top, self.floor_top, 'step top' if hasattr(self, 'height') else 'floor')

  @property
  def floor_top(self) -> float:
    """Height of the highest surface a robot can stand on (m)."""
    return 0.0

  @property
  def wall_top(self) -> float:
    """Height of the walls' tops (m): ``wall_height``."""
    return self.wall_height


@dataclasses.dataclass(frozen=True)
class Step(Corridor):
  """The corridor with a step whose face is at ``x_face`` (Ch3 Env-2, Ch6).

  ``face``: ``'vertical'``; ``'acute'`` (the top edge overhangs the face: the angle between
  the top surface and the face is ``face_angle`` < 90°); ``'obtuse'`` (the face leans back
  like a ramp: angle 180° - ``face_angle``).  Robots past ``x_step`` count as climbed
  (Ch3 Table 3.2) and are re-placed ``replace_back`` metres before the face.  The step runs
  from the face to the front wall.  ``wall_height`` None (the default) gives
  ``max(DEFAULT_WALL_HEIGHT, height + CLIMB_CLEARANCE)`` = 1.0/1.05/1.14 m for the thesis's
  0.36/0.45/0.54 m steps; an explicit value must be >= ``height + CLIMB_CLEARANCE`` (a robot
  on a robot on the step top must not get over the walls).
  """

  name: str = 'step'
  wall_height: Optional[float] = None
  height: float = 0.36
  x_face: float = 15.0
  x_step: float = 16.5
  face: str = 'vertical'
  face_angle: float = 60.0
  replace_back: float = 5.0

  def __post_init__(self):
    # the thesis studies 0.36, 0.45 and 0.54 m; any other positive height is allowed
    _length('Step', 'height', self.height, note=' (m; thesis: 0.36, 0.45, 0.54)')
    check_choice('Step', 'face', self.face, ['acute', 'obtuse', 'vertical'])
    check_range('Step', 'face_angle', self.face_angle, 10.0, 90.0, high_open=True, note=' (degrees)')
    for field in ('x_face', 'x_step'):
      _coordinate('Step', field, getattr(self, field))
    _length('Step', 'replace_back', self.replace_back)
    if self.wall_height is not None:
      _length('Step', 'wall_height', self.wall_height, note=' (m) or None')
    self._check_corridor()
    if not self.x_face < self.x_step < self.x_end:
      raise ValueError(
        f'Step.x_face={self.x_face}, Step.x_step={self.x_step}, '
        f'Step.x_end={self.x_end}; Step needs x_face < x_step < x_end'
      )
    if not self.x_start < self.face_foot:
      raise ValueError(
        f'Step.x_face={self.x_face} (face foot at x = {self.face_foot:.3g} for face={self.face!r}, '
        f'face_angle={self.face_angle}, height={self.height}); the face must stand inside the '
        f'corridor, past Step.x_start={self.x_start}'
      )
    if not self.x_start < self.x_face - self.replace_back:
      raise ValueError(
        f'Step.replace_back={self.replace_back}; robots are re-placed at x_face - replace_back '
        f'= {self.x_face - self.replace_back:.3g} (Step.x_face={self.x_face}), which must be past '
        f'Step.x_start={self.x_start}'
      )

  @property
  def floor_top(self) -> float:
    return self.height

  @property
  def wall_top(self) -> float:
    """Height of the walls' tops (m): ``wall_height``, or if None the rule above."""
    if self.wall_height is not None:
      return self.wall_height
    return max(DEFAULT_WALL_HEIGHT, round(self.height + CLIMB_CLEARANCE, 9))

  @property
  def face_run(self) -> float:
    """Horizontal run of a slanted face (m); 0 for a vertical one."""
    if self.face == 'vertical':
      return 0.0
    return self.height / math.tan(math.radians(self.face_angle))

  @property
  def face_foot(self) -> float:
    """x where the face meets the floor."""
    return self.x_face + {'vertical': 0.0, 'acute': 1.0, 'obtuse': -1.0}[self.face] * self.face_run

  @property
  def face_front(self) -> float:
    """Smallest x of the step at any height (robots start before it)."""
    return min(self.x_face, self.face_foot)


@dataclasses.dataclass(frozen=True)
class Rough:
  """A plane with the block terrain on it (Ch7 §7.5; Ch5 uses it inside `arena`)."""

  name: str = 'rough'
  terrain: Terrain = Terrain()
  size: float = 200.0

  def __post_init__(self):
    _check_name(self)
    check_instance('Rough', 'terrain', self.terrain, Terrain)
    _length('Rough', 'size', self.size)


@dataclasses.dataclass(frozen=True)
class TargetArena:
  """Square field closed by four walls, two target areas with LED landmarks (Ch5).

  Sizes are ours (the thesis shows them in Fig 5.1 only).  ``terrain`` makes it Ch5 Env-2.
  ``wall_height``: at least ``CLIMB_CLEARANCE`` (0.6 m) above the floor or the terrain's
  highest block, since robots climb onto each other (module docstring).
  """

  name: str = 'arena'
  side: float = 20.0
  targets: Tuple[Tuple[float, float], ...] = ((-6.0, 0.0), (6.0, 0.0))
  target_radius: float = 1.5
  landmark_height: float = 0.3
  wall_height: float = DEFAULT_WALL_HEIGHT
  wall_thickness: float = 0.2
  terrain: Optional[Terrain] = None

  def __post_init__(self):
    _check_name(self)
    _length('TargetArena', 'side', self.side)
    _length('TargetArena', 'target_radius', self.target_radius)
    _length('TargetArena', 'landmark_height', self.landmark_height)
    _length('TargetArena', 'wall_thickness', self.wall_thickness)
    check_instance('TargetArena', 'terrain', self.terrain, Terrain, optional=True)
    if not isinstance(self.targets, tuple):
      raise ValueError(f'TargetArena.targets={self.targets!r}; must be a tuple of (x, y) pairs')
    for t in self.targets:
      if not (
        isinstance(t, tuple)
        and len(t) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in t)
        and max(abs(t[0]), abs(t[1])) + self.target_radius <= 0.5 * self.side
      ):
        raise ValueError(
          f'TargetArena.targets={self.targets}; each must be a finite (x, y) whose disc '
          f'(TargetArena.target_radius={self.target_radius}) lies inside the field '
          f'|x|, |y| <= TargetArena.side/2 = {0.5 * self.side}'
        )
    _check_wall('TargetArena', self.wall_height, self.floor_top, 'highest floor')

  @property
  def floor_top(self) -> float:
    """Height of the highest surface a robot can stand on (m): the terrain's top or 0."""
    return 0.0 if self.terrain is None else self.terrain.delta_h

  @property
  def wall_top(self) -> float:
    return self.wall_height


ArenaConfig = Union[Flat, Corridor, Step, Rough, TargetArena]
ARENAS = {'flat': Flat, 'corridor': Corridor, 'step': Step, 'rough': Rough, 'arena': TargetArena}

ROUGH_REGIONS = {
  # Ch7 §7.5: blocks in {-30 <= x <= 30, -10 <= y <= 150}, (Δh, ω) = (0.3, 1.0) for learning.
  'ch7': Terrain(delta_h=0.3, omega=1.0, region=(-30.0, 30.0, -10.0, 150.0)),
  # Ch5 Env-2: the square arena's floor, (Δh, ω) = (0.2, 1.0) (Setting 2).
  'ch5': Terrain(delta_h=0.2, omega=1.0, region=(-10.0, 10.0, -10.0, 10.0)),
}


def arena_config(name: str, **overrides: Any) -> ArenaConfig:
  """An arena config by name (``flat``, ``corridor``, ``step``, ``rough``, ``arena``)."""
  if name not in ARENAS:
    raise ValueError(f'arena={name!r}; allowed: {sorted(ARENAS)}')
  fields = {f.name for f in dataclasses.fields(ARENAS[name])} - {'name'}
  unknown = sorted(set(overrides) - fields)
  if unknown:
    raise ValueError(f'{ARENAS[name].__name__} has no field(s) {unknown}; allowed: {sorted(fields)}')
  return ARENAS[name](**overrides)


def _add_assets(spec: mujoco.MjSpec):
  # mjx.ray needs at least one material; these also colour the scene.
  spec.add_texture(
    name='grid',
    type=mujoco.mjtTexture.mjTEXTURE_2D,
    builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
    width=256,
    height=256,
    rgb1=[0.42, 0.45, 0.48],
    rgb2=[0.36, 0.39, 0.42],
  )
  spec.add_material(name='floor', textures=['', 'grid'], texrepeat=[1, 1], texuniform=True)
  spec.add_material(name='wall', rgba=[0.6, 0.62, 0.66, 1])
  spec.add_material(name='step', rgba=[0.55, 0.6, 0.7, 1])
  spec.worldbody.add_light(
    name='sun',
    pos=[0, 0, 30],
    dir=[0.2, 0.3, -1],
    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    diffuse=[0.8, 0.8, 0.8],
    castshadow=False,
  )
  spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
  spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]


def _floor(spec, size):
  spec.worldbody.add_geom(
    name='floor', type=mujoco.mjtGeom.mjGEOM_PLANE, size=[size, size, 0.1], material='floor', **WORLD_BITS
  )


def _box(spec, name, center, half, material='wall'):
  spec.worldbody.add_geom(
    name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(center), size=list(half), material=material, **WORLD_BITS
  )


def _walls(spec, cfg: Corridor):
  """Four walls of height ``cfg.wall_top`` whose inner faces bound the corridor.

  The side walls run from the back wall's outer face to the front wall's; the end walls span
  the width plus both side walls, so the four overlap at the corners and leave no gap.
  """
  t, h = cfg.wall_thickness, cfg.wall_top
  x0, x1, hw = cfg.x_start - t, cfg.x_end + t, 0.5 * cfg.width
  for side, name in ((+1, 'wall_left'), (-1, 'wall_right')):
    _box(spec, name, (0.5 * (x0 + x1), side * (hw + 0.5 * t), 0.5 * h), (0.5 * (x1 - x0), 0.5 * t, 0.5 * h))
  for x, name in ((cfg.x_start - 0.5 * t, 'wall_back'), (cfg.x_end + 0.5 * t, 'wall_front')):
    _box(spec, name, (x, 0.0, 0.5 * h), (0.5 * t, hw + t, 0.5 * h))


def _step(spec, cfg: Step):
  """The step: a box for a vertical face, a convex prism mesh for a slanted one."""
  h, w = cfg.height, cfg.width
  x0, x1 = cfg.x_face, cfg.x_end
  if cfg.face == 'vertical':
    _box(spec, 'step', (0.5 * (x0 + x1), 0.0, 0.5 * h), (0.5 * (x1 - x0), 0.5 * w, 0.5 * h), 'step')
    return
  # Cross-section in x-z: top edge at (x0, h); the foot of the face is at x0 + run (acute,
  # the top overhangs) or x0 - run (obtuse, a ramp-like face).
  xb = cfg.face_foot
  section = [(xb, 0.0), (x1, 0.0), (x1, h), (x0, h)]
  verts = [(x, y, z) for (x, z) in section for y in (-0.5 * w, 0.5 * w)]
  spec.add_mesh(name='step_mesh', uservert=np.asarray(verts, dtype=float).ravel().tolist())
  spec.worldbody.add_geom(
    name='step', type=mujoco.mjtGeom.mjGEOM_MESH, meshname='step_mesh', material='step', **WORLD_BITS
  )


def _terrain(spec, terrain: Terrain):
  nrow, ncol = terrain.shape
  x0, x1, y0, y1 = terrain.extent()
  # a checker with one check per block makes the blocks visible in pictures
  spec.add_texture(
    name='blocks',
    type=mujoco.mjtTexture.mjTEXTURE_2D,
    builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
    width=64,
    height=64,
    rgb1=[0.62, 0.55, 0.43],
    rgb2=[0.5, 0.44, 0.34],
  )
  rep = 1.0 / terrain.block
  spec.add_material(name='terrain', textures=['', 'blocks'], texrepeat=[rep, rep], texuniform=True)
  samples = terrain.samples()
  # MuJoCo rescales height-field data to [0, 1] (minimum at 0), so normalise it ourselves
  # and lift the geom to the lowest block: compiled heights then equal `samples` exactly.
  lo, hi = float(samples.min()), float(samples.max())
  span = max(hi - lo, 1e-3)
  spec.add_hfield(
    name='terrain',
    nrow=nrow,
    ncol=ncol,
    size=[0.5 * (x1 - x0), 0.5 * (y1 - y0), span, 0.05],
    userdata=((samples - lo) / span).astype(np.float32).ravel().tolist(),
  )
  spec.worldbody.add_geom(
    name='terrain',
    type=mujoco.mjtGeom.mjGEOM_HFIELD,
    hfieldname='terrain',
    pos=[0.5 * (x0 + x1), 0.5 * (y0 + y1), lo],
    material='terrain',
    **WORLD_BITS,
  )


def _target_arena(spec, cfg: TargetArena):
  s, t, h = 0.5 * cfg.side, cfg.wall_thickness, cfg.wall_top
  for name, c, half in (
    ('wall_north', (0, s + t / 2, h / 2), (s + t, t / 2, h / 2)),
    ('wall_south', (0, -s - t / 2, h / 2), (s + t, t / 2, h / 2)),
    ('wall_east', (s + t / 2, 0, h / 2), (t / 2, s, h / 2)),
    ('wall_west', (-s - t / 2, 0, h / 2), (t / 2, s, h / 2)),
  ):
    _box(spec, name, c, half)
  z0 = 0.0 if cfg.terrain is None else cfg.terrain.delta_h
  for k, (x, y) in enumerate(cfg.targets):
    spec.worldbody.add_geom(
      name=f'target_{k}',
      type=mujoco.mjtGeom.mjGEOM_CYLINDER,
      pos=[x, y, z0 + 0.002],
      size=[cfg.target_radius, 0.002, 0],
      rgba=[0.95, 0.85, 0.2, 0.5],
      contype=0,
      conaffinity=0,
      group=DECOR_GROUP,
    )
    spec.worldbody.add_geom(
      name=f'landmark_pole_{k}',
      type=mujoco.mjtGeom.mjGEOM_CAPSULE,
      fromto=[x, y, z0, x, y, z0 + cfg.landmark_height],
      size=[0.03, 0, 0],
      rgba=[0.3, 0.3, 0.3, 1],
      contype=0,
      conaffinity=0,
      group=DECOR_GROUP,
    )
    spec.worldbody.add_site(
      name=f'landmark_{k}',
      type=mujoco.mjtGeom.mjGEOM_SPHERE,
      pos=[x, y, z0 + cfg.landmark_height],
      size=[0.06, 0, 0],
      rgba=[0.2, 0.4, 1.0, 1],
      group=2,
    )


def add_arena(spec: mujoco.MjSpec, cfg: ArenaConfig) -> dict:
  """Adds the arena's geometry to ``spec``; returns facts the kernels need (numbers only)."""
  _add_assets(spec)
  info = {'arena': cfg.name}
  if isinstance(cfg, Flat):
    _floor(spec, cfg.size)
    for i, box in enumerate(cfg.obstacles):
      _box(spec, f'obstacle_{i}', box.center, box.half)
    if cfg.obstacles:
      info['obstacles'] = len(cfg.obstacles)
  elif isinstance(cfg, Step):
    _floor(spec, 100.0)
    _walls(spec, cfg)
    _step(spec, cfg)
    info.update(
      step_height=cfg.height,
      x_face=cfg.x_face,
      x_step=cfg.x_step,
      replace_x=cfg.x_face - cfg.replace_back,
      half_width=0.5 * cfg.width,
      x_start=cfg.x_start,
      x_end=cfg.x_end,
      wall_height=cfg.wall_top,
    )
  elif isinstance(cfg, Corridor):
    _floor(spec, 100.0)
    _walls(spec, cfg)
    info.update(half_width=0.5 * cfg.width, x_start=cfg.x_start, x_end=cfg.x_end, wall_height=cfg.wall_top)
  elif isinstance(cfg, Rough):
    _floor(spec, cfg.size)
    _terrain(spec, cfg.terrain)
    info.update(delta_h=cfg.terrain.delta_h, omega=cfg.terrain.omega)
  elif isinstance(cfg, TargetArena):
    _floor(spec, cfg.side)
    if cfg.terrain is not None:
      _terrain(spec, cfg.terrain)
      info.update(delta_h=cfg.terrain.delta_h, omega=cfg.terrain.omega)
    _target_arena(spec, cfg)
    info.update(
      targets=[list(t) for t in cfg.targets],
      target_radius=cfg.target_radius,
      half_side=0.5 * cfg.side,
      wall_height=cfg.wall_top,
    )
  else:
    raise TypeError(f'unknown arena config {type(cfg).__name__}; allowed: {sorted(ARENAS)}')
  return info
