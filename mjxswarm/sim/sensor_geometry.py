"""Geometry the sensor kernels share: bearings and roll/pitch in a robot's frame, and the
exact surface of a block terrain (heights MuJoCo builds its height field from) with rays
against it."""

from __future__ import annotations

from typing import Tuple

import jax
import jax.numpy as jp
import numpy as np
from jax.typing import ArrayLike

from mjxswarm.sim import arenas


def bearing_of(local: jax.Array) -> jax.Array:
  """Bearing (rad) of points in a robot's frame: 0 straight ahead (+y), + to the left (-x)."""
  return jp.arctan2(-local[..., 0], local[..., 1])


def roll_pitch_of(xmat: jax.Array) -> jax.Array:
  """(..., 2) roll and pitch (rad) of torso rotation matrices (..., 3, 3).

  Pitch is the front axis's elevation (nose up > 0); roll is the rotation about the front
  axis (right side down > 0): for a rotation by φ about the robot's +y, roll = φ.
  """
  right_z, front_z, up_z = xmat[..., 2, 0], xmat[..., 2, 1], xmat[..., 2, 2]
  pitch = jp.arcsin(jp.clip(front_z, -1.0, 1.0))
  roll = jp.arctan2(-right_z, up_z)
  return jp.stack([roll, pitch], axis=-1)


_Surface = Tuple[np.ndarray, float, float, float, float]
"""An :func:`hfield_surface`: (heights (nrow, ncol), x0, y0, dx, dy)."""


def hfield_surface(terrain: arenas.Terrain) -> _Surface:
  """The terrain's exact surface as MuJoCo builds it: (heights (nrow, ncol), x0, y0, dx, dy).

  MuJoCo places sample (r, c) at x = x0 + c·dx, y = y0 + r·dy and splits every cell into two
  triangles along the (r, c)-(r+1, c+1) diagonal (checked against ``mj_ray``).
  """
  x0, x1, y0, y1 = terrain.extent()
  nrow, ncol = terrain.shape
  return (terrain.samples().astype(np.float32), x0, y0, (x1 - x0) / (ncol - 1), (y1 - y0) / (nrow - 1))


def surface_height(surface: _Surface, x: jax.Array, y: jax.Array) -> jax.Array:
  """Height of an :func:`hfield_surface` at (x, y); -inf outside it (the floor is below)."""
  heights, x0, y0, dx, dy = surface
  nrow, ncol = heights.shape
  c, r = (x - x0) / dx, (y - y0) / dy
  inside = (c >= 0) & (c <= ncol - 1) & (r >= 0) & (r <= nrow - 1)
  c0 = jp.clip(jp.floor(c), 0, ncol - 2).astype(jp.int32)
  r0 = jp.clip(jp.floor(r), 0, nrow - 2).astype(jp.int32)
  fc, fr = jp.clip(c - c0, 0.0, 1.0), jp.clip(r - r0, 0.0, 1.0)
  h = jp.asarray(heights)
  z00, z01, z10, z11 = h[r0, c0], h[r0, c0 + 1], h[r0 + 1, c0], h[r0 + 1, c0 + 1]
  upper = z00 + fc * (z01 - z00) + fr * (z11 - z01)  # triangle (r0,c0) (r0,c1) (r1,c1)
  lower = z00 + fr * (z10 - z00) + fc * (z11 - z10)  # triangle (r0,c0) (r1,c0) (r1,c1)
  return jp.where(inside, jp.where(fc >= fr, upper, lower), -jp.inf)


def ray_surface(
  surface: _Surface, pnt: jax.Array, vec: jax.Array, max_dist: ArrayLike, samples: int, bisections: int
) -> jax.Array:
  """Distance along a unit ray to the terrain surface (inf if none within ``max_dist``).

  Marches ``samples`` points to find the first one below the surface, then bisects.  The
  surface is continuous and piecewise linear, so this finds the first crossing unless the
  ray enters and leaves the terrain within one march step (grazing a ridge).
  """
  t = jp.linspace(0.0, max_dist, samples)
  p = pnt[None, :] + t[:, None] * vec[None, :]
  below = p[:, 2] <= surface_height(surface, p[:, 0], p[:, 1])
  first = jp.argmax(below)
  hit = below.any() & (first > 0)  # a ray starting inside the terrain reads nothing
  hi = t[first]
  lo = t[jp.maximum(first - 1, 0)]

  def bisect(_, bounds):
    a, b = bounds
    mid = 0.5 * (a + b)
    q = pnt + mid * vec
    under = q[2] <= surface_height(surface, q[0], q[1])
    return jp.where(under, a, mid), jp.where(under, mid, b)

  lo, hi = jax.lax.fori_loop(0, bisections, bisect, (lo, hi))
  return jp.where(hit, hi, jp.inf)
