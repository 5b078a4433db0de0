"""Swarm measurement factors (mjxswarm/analysis/swarm_metrics.py, Ch7 §7.3.4) against independent truth.

Largest cluster against a breadth-first search in plain Python; the enclosing ellipse
against a brute-force minimum enclosing circle, scipy's SLSQP on the Löwner-John problem,
ellipses known in closed form, and the degenerate sets (1, 2, collinear points).
Every kernel is jitted once per shape and vmapped over many point sets.
"""
import collections
import itertools

import jax
import jax.numpy as jp
import numpy as np
import pytest
from scipy import optimize

from mjxswarm.measures import swarm_metrics as sm

LINK = sm.LINK_DISTANCE


# ---------------------------------------------------------------------------- references
def bfs_largest(xy, link=LINK):
  """(size, mask) by BFS; ties to the component holding the lowest index."""
  n = len(xy)
  seen = [-1] * n
  comps = []
  for s in range(n):
    if seen[s] >= 0:
      continue
    comp, queue = [], collections.deque([s])
    seen[s] = len(comps)
    while queue:
      i = queue.popleft()
      comp.append(i)
      for j in range(n):
        if seen[j] < 0 and j != i and np.hypot(*(xy[i] - xy[j])) < link:
          seen[j] = len(comps)
          queue.append(j)
    comps.append(comp)
  best = max(comps, key=lambda c: (len(c), -min(c)))
  mask = np.zeros(n, bool)
  mask[best] = True
  return len(best), mask


def min_circle_radius(pts):
  """Smallest enclosing circle by brute force over pairs and triples."""
  best = np.inf
  cands = []
  for a, b in itertools.combinations(pts, 2):
    cands.append(((a + b) / 2, np.linalg.norm(a - b) / 2))
  for a, b, c in itertools.combinations(pts, 3):
    m = 2 * np.array([b - a, c - a])
    if abs(np.linalg.det(m)) < 1e-12:
      continue
    center = np.linalg.solve(m, [b @ b - a @ a, c @ c - a @ a])
    cands.append((center, np.linalg.norm(a - center)))
  for center, r in cands:
    if np.all(np.linalg.norm(pts - center, axis=1) <= r * (1 + 1e-9) + 1e-12):
      best = min(best, r)
  return best


def slsqp_mvee_area(pts):
  """Löwner-John ellipse {x: |L (x - c)| <= 1}, L = [[l1, 0], [l2, l3]], by SLSQP."""
  r = min_circle_radius(pts)
  c0 = pts.mean(0)
  z0 = np.array([1 / (r * 1.5), 0.0, 1 / (r * 1.5), *c0])

  def cons(z):
    l1, l2, l3, cx, cy = z
    d = pts - [cx, cy]
    return 1.0 - ((l1 * d[:, 0]) ** 2 + (l2 * d[:, 0] + l3 * d[:, 1]) ** 2)

  res = optimize.minimize(lambda z: -np.log(z[0]) - np.log(z[2]), z0, method='SLSQP',
                          constraints=[{'type': 'ineq', 'fun': cons}],
                          bounds=[(1e-6, None), (None, None), (1e-6, None), (None, None),
                                  (None, None)],
                          options=dict(maxiter=500, ftol=1e-12))
  assert res.success, res.message
  assert cons(res.x).min() > -1e-6
  return np.pi / (res.x[0] * res.x[2])


# ---------------------------------------------------------------------------- jitted kernels
cluster_batch = jax.jit(jax.vmap(sm.largest_cluster))
ellipse_batch = jax.jit(jax.vmap(sm.enclosing_ellipse))
ellipse_one = jax.jit(sm.enclosing_ellipse)
ellipse_rough = jax.jit(jax.vmap(lambda p, m: sm.enclosing_ellipse(p, m, iters=8)))


# ---------------------------------------------------------------------------- clusters
def test_largest_cluster_equals_bfs_on_random_sets():
  rng = np.random.default_rng(0)
  # boxes from crowded to sparse so sizes span 1..N
  sets = np.concatenate([rng.uniform(0, w, size=(60, 10, 2)) for w in (6, 12, 20, 40)])
  size, mask = cluster_batch(jp.asarray(sets, jp.float32))
  sizes_seen = set()
  for xy, s, m in zip(sets, np.asarray(size), np.asarray(mask)):
    ref_s, ref_m = bfs_largest(xy)
    assert s == ref_s
    np.testing.assert_array_equal(m, ref_m)
    sizes_seen.add(ref_s)
  assert len(sizes_seen) >= 5  # the sets really exercise different cluster sizes


def test_chains_are_linked_transitively():
  rng = np.random.default_rng(1)
  sets = []
  # straight chain 4 m apart, shuffled (ends 36 m apart), plus a zigzag chain
  line = np.stack([np.arange(10) * 4.0, np.zeros(10)], 1)
  sets.append(line[rng.permutation(10)])
  zig = np.cumsum(np.stack([np.full(10, 3.0), np.where(np.arange(10) % 2, 2.5, -2.5)], 1), 0)
  sets.append(zig[rng.permutation(10)])
  # two chains of 5, both the same size: the tie goes to the one holding robot 0
  two = np.concatenate([line[:5], line[:5] + [0, 30]])
  order = rng.permutation(10)
  sets.append(two[order])
  size, mask = cluster_batch(jp.asarray(np.stack(sets), jp.float32))
  assert list(np.asarray(size)) == [10, 10, 5]
  ref_s, ref_m = bfs_largest(sets[2])
  np.testing.assert_array_equal(np.asarray(mask[2]), ref_m)
  assert np.asarray(mask[2])[0]
  # the chain breaks once a gap reaches the link distance (strictly "shorter than")
  gap = line.copy()
  gap[5:, 0] += 0.5  # one gap of exactly 4.5 m
  s, m = sm.largest_cluster(jp.asarray(gap, jp.float32))
  assert int(s) == 5 and np.asarray(m)[:5].all()


def test_cluster_mean_x():
  rng = np.random.default_rng(2)
  xy = rng.uniform(0, 15, size=(10, 2)).astype(np.float32)
  s, m = sm.largest_cluster(jp.asarray(xy))
  _, ref_m = bfs_largest(xy)
  assert float(sm.cluster_mean_x(jp.asarray(xy), m)) == pytest.approx(xy[ref_m, 0].mean(), rel=1e-5)


# ---------------------------------------------------------------------------- ellipse
def _quad(e, pts):
  d = pts - np.asarray(e.center)
  return np.einsum('ni,ij,nj->n', d, np.asarray(e.matrix), d)


def test_ellipse_encloses_and_beats_references():
  rng = np.random.default_rng(3)
  n_sets = 40
  pts = rng.normal(size=(n_sets, 8, 2)) * rng.uniform(0.5, 6, size=(n_sets, 1, 2)) + 20
  mask = np.ones((n_sets, 8), bool)
  mask[: n_sets // 2, 6:] = False  # half the sets ignore their last two points
  e = ellipse_batch(jp.asarray(pts, jp.float32), jp.asarray(mask))
  # stopped far from convergence, the ellipse still holds every point (it is scaled up)
  rough = ellipse_rough(jp.asarray(pts, jp.float32), jp.asarray(mask))
  for i in range(n_sets):
    ei = jax.tree.map(lambda x: x[i], e)
    p = pts[i][mask[i]]
    ri = jax.tree.map(lambda x: x[i], rough)
    assert _quad(ri, p).max() <= 1 + 1e-4
    assert float(ri.area) >= float(ei.area) * (1 - 1e-5)
    assert float(ei.minor) > 0 and float(ei.major) >= float(ei.minor)
    assert _quad(ei, p).max() <= 1 + 1e-4
    area = float(ei.area)
    assert area <= np.pi * min_circle_radius(p) ** 2 * (1 + 1e-5)
    if i % 4 == 0:  # SLSQP is the slow part
      assert area == pytest.approx(slsqp_mvee_area(p), rel=2e-3)


def test_ellipse_recovers_known_ellipse():
  a, b, theta, c = 3.0, 1.2, 0.7, np.array([41.0, -3.0])
  rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
  t = 2 * np.pi * np.arange(9) / 9 + 0.3  # equal steps in eccentric anomaly
  pts = (rot @ np.stack([a * np.cos(t), b * np.sin(t)])).T + c
  # interior points must not change it
  inner = (rot @ (0.5 * np.stack([a * np.cos(t[:4]), b * np.sin(t[:4])]))).T + c
  e = ellipse_one(jp.asarray(np.concatenate([pts, inner]), jp.float32))
  np.testing.assert_allclose(np.asarray(e.center), c, atol=1e-4)
  assert float(e.major) == pytest.approx(2 * a, rel=1e-4)
  assert float(e.minor) == pytest.approx(2 * b, rel=1e-4)
  assert abs(np.asarray(e.axes[:, 0]) @ rot[:, 0]) == pytest.approx(1.0, abs=1e-5)


def test_ellipse_of_thin_triangles_is_the_steiner_ellipse():
  # three robots nearly in a row (snapshots of a Ch7 re-evaluation, where the unwhitened
  # iteration gave NaN or 6e15 m), and thin triangles down to a width/length of 1e-4: the
  # minimum ellipse of a triangle is its Steiner circumellipse, A = S^-1 / 2 about the
  # centroid with S the points' covariance (float64 reference)
  snapshots = np.array([
    [[52.5102, -9.4444], [54.0222, -9.3241], [56.1566, -9.1550]],
    [[70.0532, -11.1643], [71.1297, -11.2183], [74.9839, -11.4096]],
    [[35.6962, 10.6888], [39.0616, 5.0776], [36.9832, 8.5438]],
  ])
  rng = np.random.default_rng(6)
  thin = []
  for ratio in (1e-1, 1e-2, 1e-3, 1e-4):
    t = rng.uniform(0, 2 * np.pi)
    along, across = np.array([np.cos(t), np.sin(t)]), np.array([-np.sin(t), np.cos(t)])
    a = np.array([0.0, rng.uniform(0.2, 0.8), 1.0]) * rng.uniform(2, 8)
    c = np.array([0.0, 1.0, -0.5]) * ratio * a[2]
    thin.append(rng.uniform(-50, 50, 2) + np.outer(a, along) + np.outer(c, across))
  pts = np.concatenate([snapshots, np.stack(thin)])
  e = ellipse_batch(jp.asarray(pts, jp.float32), jp.ones(pts.shape[:2], bool))
  for i, p in enumerate(pts):
    d = p - p.mean(0)
    a = np.linalg.inv(d.T @ d / 3) / 2
    w, v = np.linalg.eigh(a)
    major, minor = 2 / np.sqrt(w)
    assert float(e.major[i]) == pytest.approx(major, rel=1e-4)
    assert float(e.minor[i]) == pytest.approx(minor, rel=1e-2)
    np.testing.assert_allclose(np.asarray(e.center[i]), p.mean(0), atol=1e-3)
    assert abs(np.asarray(e.axes[i][:, 0]) @ v[:, 0]) == pytest.approx(1, abs=1e-5)


def test_ellipse_degenerate_sets():
  rng = np.random.default_rng(4)
  base = rng.uniform(-5, 5, size=(6, 2))
  direction = np.array([np.cos(1.1), np.sin(1.1)])
  line = np.array([3.0, -2.0]) + np.outer([0.5, -4.0, 2.0, 7.5, 1.0, -1.0], direction)
  cases = [  # (points, mask, centre, major)
      (base, np.eye(6, dtype=bool)[2], base[2], 0.0),
      (base, np.isin(np.arange(6), [1, 4]), (base[1] + base[4]) / 2,
       np.linalg.norm(base[1] - base[4])),
      (line, np.ones(6, bool), np.array([3.0, -2.0]) + 1.75 * direction, 11.5),
      (np.concatenate([line[:5], [[50.0, 50.0]]]), np.arange(6) < 5,
       np.array([3.0, -2.0]) + 1.75 * direction, 11.5),
  ]
  pts = np.stack([c[0] for c in cases])
  masks = np.stack([c[1] for c in cases])
  e = ellipse_batch(jp.asarray(pts, jp.float32), jp.asarray(masks))
  for i, (p, m, center, major) in enumerate(cases):
    ei = jax.tree.map(lambda x: x[i], e)
    assert float(ei.minor) == 0.0
    assert float(ei.major) == pytest.approx(major, abs=1e-4)
    np.testing.assert_allclose(np.asarray(ei.center), center, atol=1e-4)
    assert np.asarray(sm.inside(ei, jp.asarray(p[m], jp.float32))).all()
  # the major axis lies along the line
  assert abs(np.asarray(e.axes[2][:, 0]) @ direction) == pytest.approx(1.0, abs=1e-6)
  # an empty mask gives zeros, not NaN
  empty = ellipse_one(jp.asarray(base, jp.float32), jp.zeros(6, bool))
  assert float(empty.major) == 0 and float(empty.minor) == 0
  assert np.isfinite(np.asarray(empty.center)).all()


def test_swarm_factors_vmap_over_time_and_episodes():
  rng = np.random.default_rng(5)
  xy = rng.uniform(0, 14, size=(2, 3, 10, 2)).astype(np.float32)  # (episodes, T, N, 2)
  f = jax.jit(jax.vmap(jax.vmap(sm.swarm_factors)))(jp.asarray(xy))
  for e, t in itertools.product(range(2), range(3)):
    p = xy[e, t]
    size, mask = bfs_largest(p)
    assert int(f.n_largest_cluster[e, t]) == size
    assert float(f.mean_x[e, t]) == pytest.approx(p[mask, 0].mean(), rel=1e-5)
    one = ellipse_one(jp.asarray(p), jp.asarray(mask))
    assert float(f.d_major[e, t]) == pytest.approx(float(one.major), rel=1e-5, abs=1e-5)
    assert float(f.d_minor[e, t]) == pytest.approx(float(one.minor), rel=1e-5, abs=1e-5)
