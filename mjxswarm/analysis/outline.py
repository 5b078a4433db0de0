"""Top-down footprints of an arena's static geometry, read from the compiled MuJoCo model:
walls, the step, obstacles, terrain and target areas as rectangles, circles, polygons and
extents, and their drawing under robot paths and heat maps (``maps.trajectories``,
``maps.heat_map``).  Computed from the model, never from the arena config, so a figure
shows what the robots met (Ch3 Env-1/2, Ch4, Ch5 Fig 5.1, Ch7 Fig 7.9)."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, List, Optional, Sequence, Tuple, Union

import mujoco
import numpy as np

from mjxswarm.sim import arenas

if TYPE_CHECKING:
  from matplotlib.axes import Axes

Bounds = Tuple[float, float, float, float]


@dataclasses.dataclass(frozen=True)
class Rect:
  """Top-down footprint of a box whose own z-axis is vertical: centre (x, y), half sizes
  along the box's own x and y, rotated by ``angle`` (rad, counter-clockwise from +x)."""

  name: str
  center: Tuple[float, float]
  half: Tuple[float, float]
  angle: float
  top: float  # height of the highest point (m)
  rgba: Tuple[float, float, float, float]
  decor: bool = False  # in arenas.DECOR_GROUP (no collisions, rays skip it)

  def corners(self) -> np.ndarray:
    """(4, 2) corners, counter-clockwise."""
    c, s = math.cos(self.angle), math.sin(self.angle)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.asarray(self.half)
    return np.asarray(self.center) + local @ np.array([[c, s], [-s, c]])

  def bounds(self) -> Bounds:
    p = self.corners()
    return float(p[:, 0].min()), float(p[:, 0].max()), float(p[:, 1].min()), float(p[:, 1].max())


@dataclasses.dataclass(frozen=True)
class Circle:
  """Top-down footprint of a sphere, or of a cylinder or capsule standing upright (target
  discs, landmark poles)."""

  name: str
  center: Tuple[float, float]
  radius: float
  top: float
  rgba: Tuple[float, float, float, float]
  decor: bool = False

  def bounds(self) -> Bounds:
    (x, y), r = self.center, self.radius
    return x - r, x + r, y - r, y + r


@dataclasses.dataclass(frozen=True)
class Polygon:
  """Top-down footprint of any other geom: the convex hull of its projected outline (a
  slanted step's prism mesh, a tilted box or cylinder), counter-clockwise."""

  name: str
  points: Tuple[Tuple[float, float], ...]
  top: float
  rgba: Tuple[float, float, float, float]
  decor: bool = False

  def bounds(self) -> Bounds:
    p = np.asarray(self.points)
    return float(p[:, 0].min()), float(p[:, 0].max()), float(p[:, 1].min()), float(p[:, 1].max())


@dataclasses.dataclass(frozen=True)
class Extent:
  """The region a floor plane (``kind='plane'``; infinite bounds for an infinite plane) or a
  height field (``kind='hfield'``, e.g. the Ch5/Ch7 block terrain) covers."""

  name: str
  kind: str
  bounds_xy: Bounds  # x0, x1, y0, y1
  top: float
  rgba: Tuple[float, float, float, float]
  decor: bool = False

  def bounds(self) -> Bounds:
    return self.bounds_xy


Shape = Union[Rect, Circle, Polygon, Extent]


def _hull(points: np.ndarray) -> np.ndarray:
  """Convex hull (counter-clockwise, Andrew's monotone chain) of (k, 2) points."""
  p = np.unique(np.round(points, 9), axis=0)
  if len(p) < 3:
    return p

  def chain(seq):
    out = []
    for q in seq:
      while len(out) >= 2:
        (ax, ay), (bx, by) = out[-1] - out[-2], q - out[-2]
        if ax * by - ay * bx > 0:
          break
        out.pop()
      out.append(q)
    return out[:-1]

  return np.asarray(chain(p) + chain(p[::-1]))


def _circle(n: int = 32) -> np.ndarray:
  a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
  return np.stack([np.cos(a), np.sin(a)], -1)


def _geom_shape(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> Optional[Shape]:
  """The footprint of geom ``g`` (world frame after ``mj_kinematics``); None for a geom type
  without one (an SDF)."""
  t = mujoco.mjtGeom
  typ, size = int(m.geom_type[g]), m.geom_size[g]
  pos, mat = d.geom_xpos[g].copy(), d.geom_xmat[g].reshape(3, 3).copy()
  name = m.geom(g).name or f'geom_{g}'
  mat_id = int(m.geom_matid[g])
  rgba = tuple(float(v) for v in (m.mat_rgba[mat_id] if mat_id >= 0 else m.geom_rgba[g]))
  common = dict(name=name, rgba=rgba, decor=int(m.geom_group[g]) == arenas.DECOR_GROUP)
  upright = abs(mat[2, 2]) > 1.0 - 1e-9  # the geom's own z-axis is vertical
  if typ == t.mjGEOM_PLANE:
    if size[0] <= 0 or size[1] <= 0:  # an infinite plane
      b = (-math.inf, math.inf, -math.inf, math.inf)
    else:
      w = pos + np.array([[sx * size[0], sy * size[1], 0] for sx in (-1, 1) for sy in (-1, 1)]) @ mat.T
      b = (float(w[:, 0].min()), float(w[:, 0].max()), float(w[:, 1].min()), float(w[:, 1].max()))
    return Extent(kind='plane', bounds_xy=b, top=float(pos[2]), **common)
  if typ == t.mjGEOM_HFIELD:
    h = int(m.geom_dataid[g])
    rx, ry, sz, _ = m.hfield_size[h]
    adr, n = int(m.hfield_adr[h]), int(m.hfield_nrow[h] * m.hfield_ncol[h])
    top = float(pos[2] + sz * m.hfield_data[adr : adr + n].max())
    return Extent(kind='hfield', bounds_xy=(pos[0] - rx, pos[0] + rx, pos[1] - ry, pos[1] + ry), top=top, **common)
  if typ == t.mjGEOM_SPHERE:
    return Circle(center=(float(pos[0]), float(pos[1])), radius=float(size[0]), top=float(pos[2] + size[0]), **common)
  if typ in (t.mjGEOM_CYLINDER, t.mjGEOM_CAPSULE):
    r, hl = float(size[0]), float(size[1])
    cap = r if typ == t.mjGEOM_CAPSULE else 0.0
    if upright:
      return Circle(center=(float(pos[0]), float(pos[1])), radius=r, top=float(pos[2] + hl + cap), **common)
    ends = pos + np.array([[0, 0, -hl], [0, 0, hl]]) @ mat.T
    if cap:  # a capsule projects to the hull of two discs around its projected ends
      pts = np.concatenate([e[:2] + r * _circle() for e in ends])
      top = float(ends[:, 2].max() + r)
    else:
      rim = np.concatenate([[0, 0, z] + r * np.pad(_circle(), ((0, 0), (0, 1))) for z in (-hl, hl)])
      w = pos + rim @ mat.T
      pts, top = w[:, :2], float(w[:, 2].max())
    return Polygon(points=tuple(map(tuple, _hull(pts))), top=top, **common)
  if typ == t.mjGEOM_BOX:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size
    w = pos + corners @ mat.T
    top = float(w[:, 2].max())
    if upright:
      angle = math.atan2(mat[1, 0], mat[0, 0])
      return Rect(
        center=(float(pos[0]), float(pos[1])), half=(float(size[0]), float(size[1])), angle=angle, top=top, **common
      )
    return Polygon(points=tuple(map(tuple, _hull(w[:, :2]))), top=top, **common)
  if typ == t.mjGEOM_ELLIPSOID:
    u = np.linspace(0, math.pi, 9)[:, None]
    ring = _circle(24)[None]
    sphere = np.concatenate([np.sin(u)[..., None] * ring, np.broadcast_to(np.cos(u)[..., None], (9, 24, 1))], -1)
    w = pos + (sphere.reshape(-1, 3) * size) @ mat.T
    return Polygon(points=tuple(map(tuple, _hull(w[:, :2]))), top=float(w[:, 2].max()), **common)
  if typ == t.mjGEOM_MESH:
    k = int(m.geom_dataid[g])
    adr, n = int(m.mesh_vertadr[k]), int(m.mesh_vertnum[k])
    w = pos + m.mesh_vert[adr : adr + n] @ mat.T
    return Polygon(points=tuple(map(tuple, _hull(w[:, :2]))), top=float(w[:, 2].max()), **common)
  return None


def arena_outline(mj_model: mujoco.MjModel) -> List[Shape]:
  """Top-down footprints of every static geom of ``mj_model`` (a ``Scene.model``): the geoms
  of the world body and of bodies welded to it, robots (bodies under a joint) left out.

  Boxes give :class:`Rect` (rotated rectangles; a box tilted out of the horizontal gives the
  :class:`Polygon` of its projection), spheres and upright cylinders/capsules
  :class:`Circle`, meshes (a slanted step face) and other tilted geoms the :class:`Polygon`
  hull of their projection, the floor plane and a height field their :class:`Extent`.
  Target discs and landmark poles (``arenas.DECOR_GROUP``) come with ``decor=True``.  Each
  shape keeps the geom's name, the height of its top and its colour."""
  if not isinstance(mj_model, mujoco.MjModel):
    raise ValueError(f'arena_outline: mj_model is a {type(mj_model).__name__}; needs a mujoco.MjModel (Scene.model)')
  d = mujoco.MjData(mj_model)
  mujoco.mj_kinematics(mj_model, d)
  static = mj_model.body_weldid[mj_model.geom_bodyid] == 0
  shapes = [_geom_shape(mj_model, d, int(g)) for g in np.flatnonzero(static)]
  return [s for s in shapes if s is not None]


def outline_bounds(shapes: Sequence[Shape]) -> Optional[Bounds]:
  """(x0, x1, y0, y1) around every shape but floor planes (walls, step, targets, terrain);
  None if there is none: pass it as a figure's ``extent`` to show the whole arena."""
  b = np.array([s.bounds() for s in shapes if not (isinstance(s, Extent) and s.kind == 'plane')])
  b = b[np.isfinite(b).all(1)] if len(b) else b
  if not len(b):
    return None
  return float(b[:, 0].min()), float(b[:, 1].max()), float(b[:, 2].min()), float(b[:, 3].max())


def draw_outline(ax: 'Axes', shapes: Sequence[Shape], filled: bool = True, zorder: float = 0.5) -> List:
  """Draws ``shapes`` (:func:`arena_outline`) on ``ax`` in the geoms' colours without moving
  its limits: solids filled (``filled``) or as outlines, target discs as translucent discs,
  a height field as a dashed border; floor planes are not drawn.  Returns the patches."""
  from matplotlib import patches  # pylint: disable=import-outside-toplevel

  out = []
  for s in shapes:
    rgb = tuple(0.7 * c for c in s.rgba[:3])
    if isinstance(s, Extent):
      if s.kind == 'plane' or not all(map(math.isfinite, s.bounds_xy)):
        continue
      x0, x1, y0, y1 = s.bounds_xy
      p = patches.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls='--', lw=1.0, ec=(0.45, 0.35, 0.2))
    else:
      if isinstance(s, Circle):
        p = patches.Circle(s.center, s.radius)
      elif isinstance(s, Rect):
        p = patches.Polygon(s.corners(), closed=True)
      else:
        p = patches.Polygon(np.asarray(s.points), closed=True)
      if s.decor:
        p.set(fc=(*s.rgba[:3], 0.35), ec=rgb, lw=0.8)
      elif filled:
        p.set(fc=(*s.rgba[:3], 0.9), ec=rgb, lw=0.6)
      else:
        p.set(fill=False, ec=rgb, lw=1.2)
    p.set_zorder(zorder)
    p.set_gid(f'arena:{s.name}')
    ax.add_artist(p)  # add_artist, not add_patch: the arena never widens the view
    out.append(p)
  return out
