"""mjxswarm.analysis.figures and maps: every figure writes a PNG of figsize × dpi pixels and draws what
its data says; the arena outline is the geometry of the compiled scene (its walls, step and
target discs where the arena configs put them).  C MuJoCo scenes only, no JAX rollouts."""

from __future__ import annotations

import csv
import math

import mujoco
import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from mjxswarm.analysis import figures, maps, outline, stats, torso
from mjxswarm.analysis.table import make_table, rows
from mjxswarm.sim import arenas, scene

STEP = arenas.Step(width=3.0, wall_thickness=0.3, height=0.45, x_face=12.0, x_step=13.5)
TARGETS = arenas.TargetArena(side=16.0, targets=((-4.0, 2.5), (5.0, -3.0)), target_radius=1.2)


@pytest.fixture(scope='module')
def step_scene():
  return scene.build_scene(scene.SceneConfig(arena=STEP, robots=2))


@pytest.fixture(scope='module')
def target_scene():
  return scene.build_scene(scene.SceneConfig(arena=TARGETS, robots=1))


def _axes():
  return Figure(figsize=(5, 4)).subplots()


def _png_size(path):
  assert path.exists() and path.stat().st_size > 0
  with Image.open(path) as im:
    return im.size


def _walk(robots=3, steps=120, seed=0):
  rng = np.random.default_rng(seed)
  start = np.stack([np.linspace(-3.0, -1.0, robots), np.linspace(-1.0, 1.0, robots)], -1)
  return start[:, None] + np.cumsum(rng.normal([0.05, 0.0], 0.02, (robots, steps, 2)), 1)


def _by_name(shapes):
  return {s.name: s for s in shapes}


# ----------------------------------------------------------------------------- arena outline


def test_outline_of_the_step_arena_has_its_walls_and_step_where_the_config_puts_them(step_scene):
  shapes = _by_name(outline.arena_outline(step_scene.model))
  wall_y = STEP.width / 2 + STEP.wall_thickness / 2
  for name, sign in (('wall_left', 1), ('wall_right', -1)):
    wall = shapes[name]
    assert isinstance(wall, outline.Rect)
    np.testing.assert_allclose(wall.center[1], sign * wall_y, atol=1e-9)
    np.testing.assert_allclose(wall.half[1], STEP.wall_thickness / 2, atol=1e-9)
    np.testing.assert_allclose(wall.top, STEP.wall_top, atol=1e-9)
  step = shapes['step']
  x0, x1, y0, y1 = step.bounds()
  np.testing.assert_allclose([x0, x1, y0, y1], [STEP.x_face, STEP.x_end, -STEP.width / 2, STEP.width / 2], atol=1e-9)
  np.testing.assert_allclose(step.top, STEP.height, atol=1e-9)
  assert shapes['floor'].kind == 'plane'
  # robots are no part of the arena
  assert not any(name.startswith('r0/') or name.startswith('r1/') for name in shapes)
  b = outline.outline_bounds(list(shapes.values()))
  t = STEP.wall_thickness
  np.testing.assert_allclose(b, [STEP.x_start - t, STEP.x_end + t, -STEP.width / 2 - t, STEP.width / 2 + t], atol=1e-9)


def test_outline_of_the_target_arena_has_its_target_discs(target_scene):
  shapes = outline.arena_outline(target_scene.model)
  discs = [s for s in shapes if s.name.startswith('target_')]
  assert len(discs) == len(TARGETS.targets)
  for disc, centre in zip(sorted(discs, key=lambda s: s.name), TARGETS.targets):
    assert isinstance(disc, outline.Circle) and disc.decor
    np.testing.assert_allclose(disc.center, centre, atol=1e-9)
    np.testing.assert_allclose(disc.radius, TARGETS.target_radius, atol=1e-9)
  walls = [s for s in shapes if s.name.startswith('wall_')]
  assert len(walls) == 4 and not any(w.decor for w in walls)


MJCF = """
<mujoco>
  <asset><hfield name="hf" nrow="3" ncol="3" size="2 1 0.5 0.1"
    elevation="0 0 0  0 1 0  0 0 0"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1"/>
    <geom name="turned" type="box" pos="1 2 0.5" size="0.5 0.2 0.5" euler="0 0 30"/>
    <geom name="ball" type="sphere" pos="-3 1 1" size="0.25"/>
    <geom name="lying" type="cylinder" fromto="4 -1 0.1  6 -1 0.1" size="0.1"/>
    <geom name="terrain" type="hfield" hfield="hf" pos="0 -5 0"/>
    <body name="shelf" pos="0 6 0">
      <geom name="shelf_box" type="box" pos="1 0 0.2" size="0.3 0.3 0.2"/>
    </body>
    <body name="robot" pos="0 0 1"><freejoint/><geom name="torso" type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>
"""


def test_outline_footprints_of_rotated_tilted_welded_and_terrain_geoms():
  """A box turned about z is a rotated rectangle, a lying cylinder the rectangle of its
  projection, a box of a body welded to the world is static, a free body is not, a height
  field gives its extent and top."""
  m = mujoco.MjModel.from_xml_string(MJCF)
  shapes = _by_name(outline.arena_outline(m))
  assert 'torso' not in shapes
  turned = shapes['turned']
  assert isinstance(turned, outline.Rect)
  np.testing.assert_allclose(
    [turned.angle, *turned.center, *turned.half, turned.top], [math.pi / 6, 1, 2, 0.5, 0.2, 1.0]
  )
  c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
  np.testing.assert_allclose(turned.corners()[1], [1 + 0.5 * c + 0.2 * s, 2 + 0.5 * s - 0.2 * c])
  assert isinstance(shapes['ball'], outline.Circle) and shapes['ball'].radius == pytest.approx(0.25)
  lying = shapes['lying']
  assert isinstance(lying, outline.Polygon)
  np.testing.assert_allclose(lying.bounds(), [4, 6, -1.1, -0.9], atol=1e-9)
  np.testing.assert_allclose(lying.top, 0.2, atol=1e-9)
  np.testing.assert_allclose(shapes['shelf_box'].center, [1, 6])
  terrain = shapes['terrain']
  assert terrain.kind == 'hfield'
  np.testing.assert_allclose([*terrain.bounds(), terrain.top], [-2, 2, -6, -4, 0.5])
  assert shapes['floor'].bounds() == (-math.inf, math.inf, -math.inf, math.inf)
  assert outline.outline_bounds(list(shapes.values()))[2] == pytest.approx(-6.0)


def test_outline_of_a_slanted_step_face_is_its_prism_footprint():
  """An obtuse face (a ramp-like mesh): the footprint starts at the face's foot."""
  cfg = arenas.Step(face='obtuse', face_angle=45.0)
  m = scene.build_scene(scene.SceneConfig(arena=cfg, robots=1)).model
  step = _by_name(outline.arena_outline(m))['step']
  assert isinstance(step, outline.Polygon)
  np.testing.assert_allclose(step.bounds(), [cfg.face_foot, cfg.x_end, -cfg.width / 2, cfg.width / 2], atol=1e-6)
  np.testing.assert_allclose(step.top, cfg.height, atol=1e-6)


def test_arena_outline_rejects_what_is_not_a_model(step_scene):
  with pytest.raises(ValueError, match='mj_model is a Scene'):
    outline.arena_outline(step_scene)


# ----------------------------------------------------------------------------- torso paths


def test_torso_xy_reads_every_robots_free_joint(step_scene):
  m, roots = step_scene.model, step_scene.index.root_qpos
  d = mujoco.MjData(m)
  qpos = np.stack([d.qpos.copy() for _ in range(4)])
  for t in range(4):
    for r, k in enumerate(roots):
      qpos[t, k : k + 2] = (10 * r + t, -t)
  xy = torso.torso_xy(qpos, roots)
  assert xy.shape == (len(roots), 4, 2)
  np.testing.assert_array_equal(xy[1, 3], [13, -3])
  # and it equals the torso body's position that MuJoCo computes
  d.qpos[:] = qpos[2]
  mujoco.mj_kinematics(m, d)
  np.testing.assert_allclose(xy[:, 2], d.xpos[step_scene.index.torso_body][:, :2])
  assert torso.torso_xy(np.stack([qpos, qpos]), roots).shape == (2, len(roots), 4, 2)
  with pytest.raises(ValueError, match=r'roots=\[.*\]'):
    torso.torso_xy(qpos, [m.nq - 3])


# ----------------------------------------------------------------------------- trajectories


def test_trajectories_png_size_and_markers(step_scene, tmp_path):
  xy = _walk(robots=3, steps=120)
  out = maps.trajectories(xy, tmp_path / 't.png', model=step_scene.model, every=25, figsize=(5, 3), dpi=80)
  assert _png_size(out) == (400, 240)
  ax = maps.trajectories(xy, model=step_scene.model, every=25, ax=_axes())
  by_gid = {}
  for c in ax.collections:
    by_gid.setdefault(c.get_gid(), []).append(c)
  np.testing.assert_allclose(np.concatenate([c.get_offsets() for c in by_gid['start']]), xy[:, 0])
  np.testing.assert_allclose(np.concatenate([c.get_offsets() for c in by_gid['end']]), xy[:, -1])
  ticks = np.arange(0, 120, 25)
  for r, c in enumerate(by_gid['time']):  # time markers coloured by their step
    np.testing.assert_allclose(c.get_offsets(), xy[r, ticks])
    np.testing.assert_allclose(c.get_array(), ticks)
  drawn = {p.get_gid() for p in ax.patches} | {a.get_gid() for a in ax.get_children()}
  assert {'arena:wall_left', 'arena:wall_right', 'arena:step'} <= drawn and 'arena:floor' not in drawn


def test_trajectories_of_episodes_one_panel_each_with_marked_steps(target_scene, tmp_path):
  xy = np.stack([_walk(2, 60, seed=s) for s in range(3)])  # (episodes, robots, T, 2)
  shapes = outline.arena_outline(target_scene.model)
  fig = Figure(figsize=(9, 3))
  axes = fig.subplots(1, 3)
  maps.trajectories(xy, arena_outline=shapes, every=[10, 40, 500], labels=['a', 'b', 'c'], ax=axes)
  for e, a in enumerate(axes):
    assert a.get_title() == 'abc'[e]
    marked = [c for c in a.collections if c.get_gid() == 'step 40']
    np.testing.assert_allclose(np.concatenate([c.get_offsets() for c in marked]), xy[e, :, 40])
    assert not [c for c in a.collections if c.get_gid() == 'step 500']  # past the end: left out
  out = maps.trajectories(xy, tmp_path / 'e.png', arena_outline=shapes, overlay=True, figsize=(4, 4), dpi=50)
  assert _png_size(out) == (200, 200)
  # recordings of different lengths: each ends where it ends
  a = maps.trajectories([xy[0], xy[1, :, :30]], overlay=True, every=[], ax=_axes())
  ends = np.concatenate([c.get_offsets() for c in a.collections if c.get_gid() == 'end'])
  np.testing.assert_allclose(ends, np.concatenate([xy[0, :, -1], xy[1, :, 29]]))


def test_trajectories_reject_bad_shapes_and_arguments(step_scene):
  with pytest.raises(ValueError, match=r'xy has shape \(3, 10\)'):
    maps.trajectories(np.zeros((3, 10)), ax=_axes())
  with pytest.raises(ValueError, match=r'xy has shape \(2, 10, 3\)'):
    maps.trajectories(np.zeros((2, 10, 3)), ax=_axes())
  with pytest.raises(ValueError, match='labels: 1 given for 2 robots'):
    maps.trajectories(np.zeros((2, 10, 2)), labels=['a'], ax=_axes())
  with pytest.raises(ValueError, match='every=0'):
    maps.trajectories(np.zeros((2, 10, 2)), every=0, ax=_axes())
  with pytest.raises(ValueError, match='model and arena_outline'):
    maps.trajectories(np.zeros((2, 10, 2)), model=step_scene.model, arena_outline=[], ax=_axes())
  with pytest.raises(ValueError, match='ax: 1 Axes given; trajectories draws 2'):
    maps.trajectories(np.zeros((2, 2, 10, 2)), ax=_axes())


# ----------------------------------------------------------------------------- heat map


def test_heat_map_counts_the_points_inside_its_extent(step_scene, tmp_path):
  xy = _walk(robots=4, steps=200, seed=3)
  xy[0, 5] = np.nan  # a gap counts nowhere
  extent = (-2.5, 1.0, -0.8, 0.8)
  ax = maps.heat_map(xy, model=step_scene.model, bins=20, extent=extent, ax=_axes())
  (im,) = [i for i in ax.images if i.get_gid() == 'occupancy']
  p = xy.reshape(-1, 2)
  inside = (p[:, 0] >= extent[0]) & (p[:, 0] <= extent[1]) & (p[:, 1] >= extent[2]) & (p[:, 1] <= extent[3])
  assert 0 < inside.sum() < len(p) - 1
  assert im.get_array().sum() == inside.sum()
  assert im.get_array().shape == (round(20 * 1.6 / 3.5), 20)  # square cells: (ny, nx)
  assert tuple(im.get_extent()) == extent
  # without an extent every finite point is counted
  ax = maps.heat_map(xy, bins=(7, 5), ax=_axes())
  assert ax.images[0].get_array().sum() == np.isfinite(p).all(1).sum()
  out = maps.heat_map(xy, tmp_path / 'h.png', model=step_scene.model, figsize=(6, 2.5), dpi=60, log=True)
  assert _png_size(out) == (360, 150)


def test_heat_map_rejects_bad_shapes():
  with pytest.raises(ValueError, match=r'xy has shape \(5, 3\)'):
    maps.heat_map(np.zeros((5, 3)), ax=_axes())
  with pytest.raises(ValueError, match='bins=0'):
    maps.heat_map(np.zeros((5, 2)), bins=0, ax=_axes())
  with pytest.raises(ValueError, match='extent='):
    maps.heat_map(np.zeros((5, 2)), extent=(1, 0, 0, 1), ax=_axes())


# ----------------------------------------------------------------------------- box plots


def _scores():
  rng = np.random.default_rng(1)
  setting = np.repeat(['A', 'B', 'C'], 24)
  ctrl = np.tile(['elman', 'tripod'], 36)
  total = rng.normal(size=72) + (setting == 'C') * 3.0
  return make_table(dict(total=total, setting=setting, controller=ctrl))


def _brackets(ax):
  lines = [ln for ln in ax.lines if ln.get_gid() == 'bracket']
  labels = [t.get_text() for t in ax.texts if t.get_gid() == 'stars']
  return lines, labels


def test_box_plot_draws_one_bracket_per_significant_pair(tmp_path):
  t = _scores()
  pairwise = make_table(dict(a=['A', 'A', 'B'], b=['B', 'C', 'C'], p_adj=[0.3, 0.0004, 0.02]))
  ax = figures.box_plot(t, 'total', 'setting', pairwise=pairwise, ax=_axes())
  lines, labels = _brackets(ax)
  assert len(lines) == 2 and sorted(labels) == ['*', '***']
  ticks = {tk.get_text(): tk.get_position()[0] for tk in ax.get_xticklabels()}
  assert list(ticks) == ['A', 'B', 'C']
  for ln in lines:  # each bracket spans its pair's boxes and clears their points
    x = ln.get_xdata()
    spanned = [s for s, px in ticks.items() if min(x) <= px <= max(x)]
    assert len(spanned) >= 2
    top = max(t['total'][t['setting'] == s].max() for s in spanned)
    assert min(ln.get_ydata()) > top
  # the precomputed table's own verdicts win over p_adj
  flagged = dict(pairwise, significant=np.array([True, False, False]))
  assert len(_brackets(figures.box_plot(t, 'total', 'setting', pairwise=flagged, ax=_axes()))[0]) == 1
  shown = _brackets(figures.box_plot(t, 'total', 'setting', pairwise=pairwise, show_ns=True, ax=_axes()))
  assert len(shown[0]) == 3 and 'ns' in shown[1]
  out = figures.box_plot(t, 'total', 'setting', pairwise=pairwise, out=tmp_path / 'b.png', figsize=(4, 3), dpi=100)
  assert _png_size(out) == (400, 300)


def test_box_plot_brackets_of_the_statistics_module():
  """stats.pairwise_mannwhitney's table as it comes (and as it reads back from CSV, where
  its verdicts are text): a bracket for each pair it calls significant."""
  t = _scores()
  pairwise = stats.pairwise_mannwhitney(t, 'total', 'setting', by='controller')
  significant = int(np.sum(pairwise['significant'].astype(bool)))
  assert 0 < significant < rows(pairwise)
  ax = figures.box_plot(t, 'total', 'setting', by='controller', pairwise=pairwise, ax=_axes())
  assert len(_brackets(ax)[0]) == significant
  as_text = dict(pairwise, significant=pairwise['significant'].astype(str))
  ax = figures.box_plot(t, 'total', 'setting', by='controller', pairwise=as_text, ax=_axes())
  assert len(_brackets(ax)[0]) == significant


def test_box_plot_by_cluster_puts_brackets_in_their_cluster(tmp_path):
  t = _scores()
  pairwise = make_table(dict(controller=['tripod', 'elman'], a=['A', 'B'], b=['C', 'C'], p_adj=[0.001, 0.004]))
  ax = figures.box_plot(t, 'total', 'setting', by='controller', pairwise=pairwise, ax=_axes())
  lines, labels = _brackets(ax)
  assert sorted(labels) == ['**', '**']
  assert [tk.get_text() for tk in ax.get_xticklabels()] == ['elman', 'tripod']
  spans = sorted(tuple(sorted(set(ln.get_xdata()))) for ln in lines)
  assert spans == [(1, 2), (4, 6)]  # boxes at 0,1,2 (elman) and 4,5,6 (tripod)
  with pytest.raises(ValueError, match="pairwise: no column 'controller'"):
    figures.box_plot(t, 'total', 'setting', by='controller', pairwise=dict(a=['A'], b=['B'], p_adj=[0.01]), ax=_axes())
  out = figures.box_plot(t, 'total', 'setting', by='controller', out=tmp_path / 'c.png', figsize=(5, 3), dpi=50)
  assert _png_size(out) == (250, 150)


def test_box_plot_rejects_unknown_columns_and_groups():
  t = _scores()
  with pytest.raises(ValueError, match="value='score' is no column"):
    figures.box_plot(t, 'score', 'setting', ax=_axes())
  with pytest.raises(ValueError, match="value='setting' is a text column"):
    figures.box_plot(t, 'setting', 'controller', ax=_axes())
  with pytest.raises(ValueError, match="group 'D' has no box"):
    figures.box_plot(t, 'total', 'setting', pairwise=dict(a=['A'], b=['D'], p_adj=[0.01]), ax=_axes())


# ----------------------------------------------------------------------------- factors and curves


def test_factor_series_mean_and_band_per_factor(tmp_path):
  rng = np.random.default_rng(2)
  series = {'N largest cluster': rng.integers(1, 6, (5, 40)).astype(float), 'mean x (m)': np.linspace(0, 3, 40)}
  axes = figures.factor_series(series, dt=0.5, label='D', ax=list(Figure().subplots(1, 2)))
  np.testing.assert_allclose(axes[0].lines[0].get_ydata(), series['N largest cluster'].mean(0))
  np.testing.assert_allclose(axes[0].lines[0].get_xdata(), np.arange(40) * 0.5)
  assert len(axes[0].collections) == 1 and not axes[1].collections  # a band only over several episodes
  assert [a.get_title() for a in axes] == list(series)
  runs = figures.factor_series({'roll': rng.normal(size=(3, 10))}, spread='runs', labels=['a', 'b', 'c'], ax=_axes())
  assert [ln.get_label() for ln in runs.lines] == ['a', 'b', 'c']
  out = figures.factor_series(series, tmp_path / 'f.png', figsize=(6, 2), dpi=100)
  assert _png_size(out) == (600, 200)
  with pytest.raises(ValueError, match=r"series\['pitch'\] has shape \(2, 3, 4\)"):
    figures.factor_series({'pitch': np.zeros((2, 3, 4))}, ax=_axes())


def _write_metrics(path, header, rows):
  path.parent.mkdir(parents=True, exist_ok=True)
  with open(path, 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(header)
    w.writerows(rows)


def test_curves_mean_over_trials_per_run_and_sweep_point(tmp_path):
  # run 1-A: 3 trials, best = generation + trial; a term logged only from generation 1 on
  rows = [(0, g, g, t, g + t, g + t, 0.5 * (g + t), '' if g == 0 else 1.0) for g in range(4) for t in range(3)]
  _write_metrics(
    tmp_path / '1-A' / 'metrics.csv',
    ['stage', 'generation', 'stage_generation', 'trial', 'best', 'best_so_far', 'mean', 'fitness_2_best'],
    rows,
  )
  # run 1-C: a sweep over two points, two trials each
  rows = [(g, t, f'c5={p}', 10 * p + g) for g in range(4) for t in range(4) for p in (1, 2) if t // 2 == p - 1]
  _write_metrics(tmp_path / '1-C' / 'metrics.csv', ['generation', 'trial', 'sweep', 'best'], rows)
  ax = figures.curves([tmp_path / '1-A', tmp_path / '1-C' / 'metrics.csv'], ax=_axes())
  lines = [ln for ln in ax.lines if ln.get_gid() == 'curve']
  assert [ln.get_label() for ln in lines] == ['1-A', '1-C [c5=1]', '1-C [c5=2]']
  np.testing.assert_allclose(lines[0].get_ydata(), np.arange(4) + 1.0)  # mean of g + {0, 1, 2}
  np.testing.assert_allclose(lines[2].get_ydata(), 20 + np.arange(4))
  sparse = figures.curves(tmp_path / '1-A', column=['best', 'fitness_2_best'], ax=_axes())
  np.testing.assert_array_equal(sparse.lines[1].get_xdata(), [1, 2, 3])
  out = figures.curves([tmp_path / '1-A'], 'mean', tmp_path / 'c.png', labels=['Setting 1-A'], figsize=(5, 3), dpi=60)
  assert _png_size(out) == (300, 180)
  # PPO runs: updates and seeds
  _write_metrics(
    tmp_path / 'D' / 'metrics.csv', ['update', 'seed', 'env_steps', 'reward'],
    [(u, s, (u + 1) * 4, u * s) for u in range(3) for s in range(2)],
  )
  ppo = figures.curves(tmp_path / 'D', 'reward', x='update', ax=_axes())
  np.testing.assert_allclose(ppo.lines[0].get_ydata(), [0.0, 0.5, 1.0])
  # runs with 4x the actors per update compare per env step, not per update
  _write_metrics(
    tmp_path / 'D4' / 'metrics.csv', ['update', 'seed', 'env_steps', 'reward'], [(u, 0, (u + 1) * 16, u) for u in range(2)]
  )
  both = figures.curves([tmp_path / 'D', tmp_path / 'D4'], 'reward', x='env_steps', ax=_axes())
  lines = [ln for ln in both.lines if ln.get_gid() == 'curve']
  np.testing.assert_array_equal(lines[0].get_xdata(), [4, 8, 12])
  np.testing.assert_array_equal(lines[1].get_xdata(), [16, 32])
  # a run of several reward settings: one curve per setting, over its own seeds
  _write_metrics(
    tmp_path / 'AD' / 'metrics.csv', ['update', 'seed', 'setting', 'env_steps', 'reward'],
    [(u, s, 'AD'[s // 2], (u + 1) * 4, u + 10 * (s // 2) + s % 2) for u in range(3) for s in range(4)],
  )
  lines = [ln for ln in figures.curves(tmp_path / 'AD', 'reward', x='update', ax=_axes()).lines if ln.get_gid() == 'curve']
  assert [ln.get_label() for ln in lines] == ['AD [A]', 'AD [D]']
  np.testing.assert_allclose(lines[1].get_ydata(), [10.5, 11.5, 12.5])
  # sweep points named (Ch4: 0-A and 0-B are one sweep run); a name for no point is refused
  named = figures.curves([tmp_path / '1-A', tmp_path / '1-C'], point_labels={'c5=2': 'setting X'}, ax=_axes())
  assert [ln.get_label() for ln in named.lines if ln.get_gid() == 'curve'] == ['1-A', '1-C [c5=1]', 'setting X']
  with pytest.raises(ValueError, match=r"\['c5=3'\] name no sweep point.*\['c5=1', 'c5=2'\]"):
    figures.curves(tmp_path / '1-C', point_labels={'c5=3': 'Y'}, ax=_axes())
  from mjxswarm import analyze
  argv = ['figures', str(tmp_path / '1-A'), str(tmp_path / '1-C'), '--label', 'A', '--label', 'C', '--point-label',
          'c5=1=C one', '--column', 'best', '--out', str(tmp_path / 'named')]
  assert analyze.main(argv) == 0 and (tmp_path / 'named' / 'curves.png').stat().st_size > 1000
  assert analyze.main(argv[:3] + ['--label', 'A', '--out', str(tmp_path / 'bad')]) == 2  # one label, two runs
  assert analyze.main(argv[:3] + ['--point-label', 'c5', '--out', str(tmp_path / 'bad')]) == 2
  assert not (tmp_path / 'bad').exists()
  with pytest.raises(ValueError, match="no column 'generation'"):
    figures.curves(tmp_path / 'D', 'reward', ax=_axes())
  with pytest.raises(ValueError, match='is missing or has no rows'):
    figures.curves(tmp_path / 'nothing', ax=_axes())


def test_curves_of_one_stage_of_a_staged_run(tmp_path):
  """``stage``: only that stage's rows (Ch6's step stage, whose totals are 1e-3 after the
  seeding stages' 1-10); a stage the run does not have, or a run without stages, is refused."""
  rows = [(st, g + 3 * st, g, t, (1.0 if st == 0 else 1e-3) * (g + t)) for st in (0, 1) for g in range(3) for t in range(2)]
  _write_metrics(tmp_path / 'ch6' / 'metrics.csv', ['stage', 'generation', 'stage_generation', 'trial', 'best'], rows)
  step = figures.curves(tmp_path / 'ch6', 'best', stage=1, ax=_axes())
  np.testing.assert_array_equal(step.lines[0].get_xdata(), [3, 4, 5])
  np.testing.assert_allclose(step.lines[0].get_ydata(), 1e-3 * (np.arange(3) + 0.5))
  within = figures.curves(tmp_path / 'ch6', 'best', stage=1, x='stage_generation', ax=_axes())
  np.testing.assert_array_equal(within.lines[0].get_xdata(), [0, 1, 2])
  with pytest.raises(ValueError, match=r'stage=2: .* has stages \[0, 1\]'):
    figures.curves(tmp_path / 'ch6', stage=2, ax=_axes())
  with pytest.raises(ValueError, match='must be an int >= 0'):
    figures.curves(tmp_path / 'ch6', stage=-1, ax=_axes())
  _write_metrics(tmp_path / 'D' / 'metrics.csv', ['update', 'seed', 'reward'], [(0, 0, 1.0)])
  with pytest.raises(ValueError, match='has no stage column'):
    figures.curves(tmp_path / 'D', 'reward', x='update', stage=0, ax=_axes())
  from mjxswarm import analyze
  argv = ['figures', str(tmp_path / 'ch6'), '--column', 'best', '--stage', '1', '--out', str(tmp_path / 'fig')]
  assert analyze.main(argv) == 0 and (tmp_path / 'fig' / 'curves.png').stat().st_size > 1000


def test_curves_in_panels_and_smoothed_per_trial(tmp_path):
  """``panels``: one Axes per column; ``smooth``: each seed's values are averaged over a
  centred window before the mean and sd over seeds (a term that alternates every update
  smooths to its mean)."""
  rows = [(u, s, (u + 1) * 4, s + (-1) ** u, 100 * u) for u in range(6) for s in range(2)]
  _write_metrics(tmp_path / 'D' / 'metrics.csv', ['update', 'seed', 'env_steps', 'r2', 'episode_return'], rows)
  axes = figures.curves(tmp_path / 'D', ['r2', 'episode_return'], x='update', panels=True, ax=list(Figure().subplots(1, 2)))
  assert [a.get_ylabel() for a in axes] == ['r2', 'episode_return']
  np.testing.assert_allclose(axes[0].lines[0].get_ydata(), [1.5, -0.5, 1.5, -0.5, 1.5, -0.5])
  smooth = figures.curves(tmp_path / 'D', ['r2', 'episode_return'], x='update', panels=True, smooth=2, ax=list(Figure().subplots(1, 2)))
  np.testing.assert_allclose(smooth[0].lines[0].get_ydata(), [1.5] + [0.5] * 5)  # windows (u-1, u), u = 0 alone
  np.testing.assert_allclose(smooth[1].lines[0].get_ydata(), [0, 50, 150, 250, 350, 450])
  assert 'moving mean of 2 points' in smooth[0].figure.get_suptitle()
  out = figures.curves(tmp_path / 'D', ['r2', 'episode_return'], tmp_path / 'p.png', x='update', panels=True, dpi=50)
  assert _png_size(out) == (460, 160)
  with pytest.raises(ValueError, match="smooth=0; must be an int >= 1"):
    figures.curves(tmp_path / 'D', 'r2', x='update', smooth=0, ax=_axes())
  with pytest.raises(ValueError, match="ax: 1 Axes given; curves draws 2 panel"):
    figures.curves(tmp_path / 'D', ['r2', 'episode_return'], x='update', panels=True, ax=_axes())


@pytest.mark.parametrize('dt', [0, -1.0, True, '0.1'])
def test_every_figure_with_a_time_axis_refuses_a_bad_dt_before_drawing(dt):
  xy = np.zeros((2, 10, 2))
  with pytest.raises(ValueError, match=r'dt=.*must be a number > 0'):
    maps.trajectories(xy, dt=dt, ax=_axes())
  with pytest.raises(ValueError, match=r'dt=.*must be a number > 0'):
    figures.factor_series({'Sigma': np.zeros((2, 10))}, dt=dt, ax=_axes())
  with pytest.raises(ValueError, match=r'dpi=.*must be a number > 0'):
    maps.heat_map(xy, dpi=dt if dt != '0.1' else 0, ax=_axes())
