"""Measurement factors of collective behaviour (Ch7 §7.3.4): clusters and enclosing ellipses.

Kernels on the planar positions of one swarm, ``xy`` (N, 2) in metres; each is pure and
jittable, so ``jax.vmap`` maps it over time and episodes (``(episodes, T, N, 2)`` inputs
with two vmaps).

* :func:`largest_cluster`: robots i ≠ j are connected when closer than ``link`` (4.5 m,
  §7.3.4); clusters are the connected components of that adjacency matrix (its
  reachability matrix), found by min-label propagation with a fixed N - 1 rounds (no path
  in a graph of N nodes is longer).  N_Largest_Cluster is the size of the largest.
* :func:`cluster_mean_x`: x̄, the mean x of the robots of the largest cluster.
* :func:`enclosing_ellipse`: the minimum-area (Löwner-John) ellipse containing the
  cluster, by Khachiyan's algorithm with Todd-Yildirim away steps; d_Major and d_Minor are
  its two diameters.
* :func:`swarm_factors`: all four at once.

Desirable line formation (§7.3.4): large N_Largest_Cluster, rising x̄, large d_Major,
small d_Minor.
"""

from __future__ import annotations

import jax
import jax.numpy as jp
from flax import struct

LINK_DISTANCE = 4.5
"""Robots closer than this (m) are connected (Ch7 §7.3.4)."""
ELLIPSE_ITERS = 400
"""Khachiyan iterations (ours): with away steps, 10-20 points come within 1e-4 of the optimal
area (float32), 50 points within 3e-3."""
COLLINEAR_TOL = 1e-6
"""Points whose spread across their principal axis is at most this fraction of their spread
along it are treated as collinear (ours); their minimum ellipse is the segment itself."""


# ---------------------------------------------------------------------------- clusters
def cluster_labels(xy: jax.Array, link: float = LINK_DISTANCE) -> jax.Array:
  """(N,) int32: each robot's cluster label, the smallest robot index in its cluster.

  Each round every robot takes the smallest label among itself and its neighbours, so
  after N - 1 rounds a label has crossed every path (the reachability matrix of §7.3.4).
  """
  n = xy.shape[0]
  d2 = jp.sum(jp.square(xy[:, None, :] - xy[None, :, :]), -1)
  adj = (d2 < link * link) | jp.eye(n, dtype=bool)  # "shorter than the threshold"

  def spread(_, labels):
    return jp.min(jp.where(adj, labels[None, :], n), axis=1)

  return jax.lax.fori_loop(0, max(n - 1, 0), spread, jp.arange(n, dtype=jp.int32))


def largest_cluster(xy: jax.Array, link: float = LINK_DISTANCE) -> tuple[jax.Array, jax.Array]:
  """N_Largest_Cluster and its members (Ch7 §7.3.4, factor 1).

  ``xy`` (N, 2).  Returns ``(size () int32, mask (N,) bool)``.  Ties between clusters of
  the same size go to the cluster holding the lowest robot index (ours).
  """
  labels = cluster_labels(xy, link)
  sizes = jp.sum(labels[:, None] == labels[None, :], axis=1)  # (N,) size of i's cluster
  # lexicographic (larger size, then smaller label): first maximum of argmax on i, whose
  # label is itself the smallest index of the cluster
  best = labels[jp.argmax(sizes)]
  mask = labels == best
  return jp.sum(mask).astype(jp.int32), mask


def cluster_mean_x(xy: jax.Array, mask: jax.Array) -> jax.Array:
  """x̄: mean x of the robots in ``mask`` (Ch7 §7.3.4, factor 2); NaN for an empty mask."""
  return jp.sum(jp.where(mask, xy[:, 0], 0.0)) / jp.sum(mask)


# ---------------------------------------------------------------------------- ellipse
@struct.dataclass
class Ellipse:
  """{x : |R^T (x - c)|² scaled by the semi-axes ≤ 1}: centre, axes and diameters.

  ``axes`` (2, 2): columns are the unit major and minor directions.  ``major >= minor``
  are the DIAMETERS (m).  A degenerate ellipse (1 point, 2 points, collinear points) has
  ``minor == 0`` (and ``major == 0`` for one point): it is the segment itself.
  """

  center: jax.Array  # (2,)
  axes: jax.Array  # (2, 2)
  major: jax.Array  # ()
  minor: jax.Array  # ()

  @property
  def area(self) -> jax.Array:
    return jp.pi * self.major * self.minor / 4.0

  @property
  def matrix(self) -> jax.Array:
    """A (2, 2) with (x - c)^T A (x - c) <= 1 inside; not finite for a degenerate ellipse."""
    inv = 4.0 / jp.square(jp.stack([self.major, self.minor]))
    return (self.axes * inv) @ self.axes.T


def _sym2_inv(m: jax.Array) -> jax.Array:
  """Inverse of a symmetric 2 × 2 matrix (closed form: no LAPACK call, cheap when batched)."""
  a, b, d = m[0, 0], m[0, 1], m[1, 1]
  return jp.array([[d, -b], [-b, a]]) / (a * d - b * b)


def _sym2_eig(m: jax.Array):
  """Eigen-decomposition of a symmetric 2 × 2 matrix in closed form.

  Returns ``(small, large, v_small, v_large)``: eigenvalues and unit eigenvectors (2,).
  """
  a, b, d = m[0, 0], m[0, 1], m[1, 1]
  mid, half = 0.5 * (a + d), jp.hypot(0.5 * (a - d), b)
  theta = 0.5 * jp.arctan2(2.0 * b, a - d)  # direction of the large eigenvalue
  v_large = jp.stack([jp.cos(theta), jp.sin(theta)])
  v_small = jp.stack([-jp.sin(theta), jp.cos(theta)])
  return mid - half, mid + half, v_small, v_large


def _moments(p: jax.Array, u: jax.Array, reg: float):
  """Weighted centre c = Σ u x (2,) and scatter S = Σ u (x - c)(x - c)ᵀ + reg·I (2, 2)."""
  c = u @ p
  d = p - c
  return c, (d * u[:, None]).T @ d + reg * jp.eye(2, dtype=p.dtype)


def _khachiyan(p: jax.Array, mask: jax.Array, iters: int, reg: float) -> jax.Array:
  """Weights u (N,) of the minimum-area enclosing ellipse of ``p[mask]`` (d = 2).

  Khachiyan's barycentric coordinate ascent on the dual, with Todd & Yildirim's (2007)
  away steps so weights of interior points can drop back to 0.  With points lifted to
  q = (x, 1) and X(u) = Σ u_i q_i q_iᵀ, M_i = q_iᵀ X⁻¹ q_i = 1 + (x_i - c)ᵀ S⁻¹ (x_i - c)
  (c, S the weighted centre and scatter), which equals d + 1 = 3 on the support at the
  optimum.  The step u ← (1 - τ)u + τ e_j with τ = (M_j - 3) / (3 (M_j - 1)) is the exact
  line search; an away step is the same with τ < 0, bounded so u_j stays ≥ 0.
  """
  k = jp.maximum(jp.sum(mask), 1)
  u0 = jp.where(mask, 1.0 / k, 0.0)

  def body(_, u):
    c, s = _moments(p, u, reg)
    d = p - c
    m = 1.0 + jp.sum((d @ _sym2_inv(s)) * d, axis=1)
    up = jp.argmax(jp.where(mask, m, -jp.inf))
    down = jp.argmin(jp.where(mask & (u > 0), m, jp.inf))
    away = (3.0 - m[down]) > (m[up] - 3.0)
    j = jp.where(away, down, up)
    mj = m[j]
    tau = (mj - 3.0) / (3.0 * jp.maximum(mj - 1.0, 1e-12))
    uj = u[j]
    # an away step may at most empty u_j: τ >= -u_j / (1 - u_j)
    tau = jp.where(away, jp.maximum(tau, -uj / jp.maximum(1.0 - uj, 1e-12)), tau)
    u = (1.0 - tau) * u
    u = u.at[j].add(tau)
    return jp.where(mask, jp.maximum(u, 0.0), 0.0)

  return jax.lax.fori_loop(0, iters, body, u0)


def enclosing_ellipse(
  xy: jax.Array,
  mask: jax.Array | None = None,
  iters: int = ELLIPSE_ITERS,
  reg: float = 1e-9,
  collinear_tol: float = COLLINEAR_TOL,
) -> Ellipse:
  """Minimum-area ellipse containing the points ``xy[mask]`` (Ch7 §7.3.4, factor 3).

  ``xy`` (N, 2), ``mask`` (N,) bool (all points if None).  Löwner-John ellipse by
  :func:`_khachiyan` on points centred, turned onto their principal axes and scaled to unit
  spread along each axis (so ``reg``, the ridge on the scatter matrix, and the tolerances
  do not depend on metres, and a thin set, e.g. three robots nearly in a row, is as well
  conditioned as a round one: the minimum ellipse commutes with affine maps); the result is
  then scaled up by the largest (x - c)ᵀ A (x - c) over the points, so every point is inside
  even when the iterations stop early, and the area exceeds the optimum only by the
  remaining Khachiyan gap.  All 2 × 2 algebra is in closed form (no batched LAPACK calls);
  the small eigenvalue (the major axis) is the determinant over the large one, so a
  diameter ratio far beyond float32's precision keeps both diameters accurate.

  Degenerate sets are explicit: no point gives centre 0 and diameters 0; a single point
  gives that point and diameters 0; points on one line (two points included; spread
  across the principal axis ≤ ``collinear_tol`` × spread along it) give the segment
  between the extreme points: its midpoint, major = its length, minor = 0.
  """
  n = xy.shape[0]
  xy = xy.astype(jp.float32)
  mask = jp.ones(n, bool) if mask is None else mask.astype(bool)
  k = jp.sum(mask)
  w = mask.astype(xy.dtype) / jp.maximum(k, 1)
  mean = w @ xy
  scale = jp.maximum(jp.max(jp.where(mask[:, None], jp.abs(xy - mean), 0.0)), 1e-12)
  p = jp.where(mask[:, None], (xy - mean) / scale, 0.0)

  # principal axes of the masked points, for the degenerate cases
  _, _, across, along = _sym2_eig((p * w[:, None]).T @ p)
  proj_a, proj_c = p @ along, p @ across
  lo_a = jp.min(jp.where(mask, proj_a, jp.inf))
  hi_a = jp.max(jp.where(mask, proj_a, -jp.inf))
  lo_c = jp.min(jp.where(mask, proj_c, jp.inf))
  hi_c = jp.max(jp.where(mask, proj_c, -jp.inf))
  length = jp.where(k > 0, hi_a - lo_a, 0.0)
  width = jp.where(k > 0, hi_c - lo_c, 0.0)
  degenerate = (k < 3) | (width <= collinear_tol * length)

  # segment: midpoint of the extremes along the principal axis
  seg_center = mean + scale * (0.5 * (lo_a + hi_a) * along + 0.5 * (lo_c + hi_c) * across)
  seg_center = jp.where(k > 0, seg_center, jp.zeros(2, xy.dtype))
  frame = jp.stack([along, across], 1)  # columns: the principal axes (the segment's axes)

  # full ellipse, in the whitened frame q = (proj_a / half_a, proj_c / half_c):
  # A_q = (1/d) S⁻¹ with d = 2, grown to hold every point; the floors keep the unselected
  # branch finite for degenerate sets
  half_a = jp.maximum(jp.max(jp.where(mask, jp.abs(proj_a), 0.0)), 1e-12)
  half_c = jp.maximum(jp.max(jp.where(mask, jp.abs(proj_c), 0.0)), 1e-12 * half_a)
  q = jp.where(mask[:, None], jp.stack([proj_a / half_a, proj_c / half_c], 1), 0.0)
  u = _khachiyan(q, mask, iters, reg)
  c, s = _moments(q, u, reg)
  aq = _sym2_inv(s) / 2.0
  d = q - c
  m = jp.sum((d @ aq) * d, axis=1)
  aq = aq / jp.max(jp.where(mask, m, 0.0))
  # A in the (along, across) frame: diag(1 / half) A_q diag(1 / half)
  a11, a12, a22 = aq[0, 0] / half_a**2, aq[0, 1] / (half_a * half_c), aq[1, 1] / half_c**2
  det = (aq[0, 0] * aq[1, 1] - aq[0, 1] ** 2) / (half_a * half_c) ** 2
  large = 0.5 * (a11 + a22) + jp.hypot(0.5 * (a11 - a22), a12)
  small = det / large  # the major axis
  theta = 0.5 * jp.arctan2(2.0 * a12, a11 - a22)  # the large eigenvalue's direction
  v_large = frame @ jp.stack([jp.cos(theta), jp.sin(theta)])
  v_small = frame @ jp.stack([-jp.sin(theta), jp.cos(theta)])
  major = 2.0 / jp.sqrt(jp.maximum(small, 1e-30)) * scale
  minor = 2.0 / jp.sqrt(jp.maximum(large, 1e-30)) * scale
  ell_axes = jp.stack([v_small, v_large], 1)
  ell_center = mean + scale * (frame @ (c * jp.stack([half_a, half_c])))

  return Ellipse(
    center=jp.where(degenerate, seg_center, ell_center),
    axes=jp.where(degenerate, frame, ell_axes),
    major=jp.where(degenerate, length * scale, major),
    minor=jp.where(degenerate, 0.0, minor),
  )


def inside(ellipse: Ellipse, xy: jax.Array, tol: float = 1e-5) -> jax.Array:
  """(N,) bool: points within the ellipse, grown by ``tol`` (relative, and in m for
  degenerate ellipses); a degenerate ellipse holds the points of its segment."""
  d = (xy - ellipse.center) @ ellipse.axes  # (N, 2) in (major, minor) coordinates
  half = 0.5 * jp.stack([ellipse.major, ellipse.minor])
  scale = 1.0 + jp.abs(ellipse.major)
  full = jp.sum(jp.square(d / jp.maximum(half, 1e-30)), 1) <= 1.0 + tol
  seg = (jp.abs(d[:, 0]) <= half[0] + tol * scale) & (jp.abs(d[:, 1]) <= half[1] + tol * scale)
  return jp.where(ellipse.minor > 0, full, seg)


# ---------------------------------------------------------------------------- all factors
@struct.dataclass
class SwarmFactors:
  """The four measurement factors of Ch7 §7.3.4 for one swarm snapshot."""

  n_largest_cluster: jax.Array  # () int32
  mean_x: jax.Array  # () m
  d_major: jax.Array  # () m
  d_minor: jax.Array  # () m


def swarm_factors(xy: jax.Array, link: float = LINK_DISTANCE, iters: int = ELLIPSE_ITERS) -> SwarmFactors:
  """N_Largest_Cluster, x̄, d_Major, d_Minor of positions ``xy`` (N, 2) (Ch7 §7.3.4)."""
  size, mask = largest_cluster(xy, link)
  e = enclosing_ellipse(xy, mask, iters)
  return SwarmFactors(n_largest_cluster=size, mean_x=cluster_mean_x(xy, mask), d_major=e.major, d_minor=e.minor)
