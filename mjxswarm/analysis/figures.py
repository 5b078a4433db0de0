"""Figures of runs and re-evaluations: learning curves of run directories (Ch3 Fig 3.5/3.7,
Ch5 Fig 5.5, Ch7 Fig 7.4), box plots with significance brackets (Ch3 Fig 3.8/3.11, Ch5
Fig 5.9, Ch7 Fig 7.5), robot paths over the arena (Ch4 Fig 4.9, Ch7 Fig 7.7), position heat
maps (Ch5 Fig 5.7(d)) and measurement factors over time (Ch7 Fig 7.8).

Each function draws onto the Axes it is given (``ax=``, so figures compose) or onto a figure
of its own; with ``out`` it writes a PNG of ``figsize × dpi`` pixels and returns the path,
without it returns the Axes drawn on.  Figures are ``matplotlib.figure.Figure`` objects that
the Agg canvas renders: pyplot's global backend and figure list are never touched.

The arena under paths and heat maps comes from the compiled MuJoCo model
(:func:`outline.arena_outline`: every static geom's top-down footprint), so a figure shows
the walls, step, obstacles and target areas that the robots met.
"""

from __future__ import annotations

import math
import os
import pathlib
from typing import TYPE_CHECKING, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import mujoco
import numpy as np

from mjxswarm import runio
from mjxswarm.analysis import stats
from mjxswarm.analysis.outline import Shape, arena_outline, draw_outline
from mjxswarm.analysis.table import Table, rows

if TYPE_CHECKING:
  from matplotlib.axes import Axes
  from matplotlib.figure import Figure

DPI = 110
"""Default resolution of the PNGs (dots per inch)."""
PathLike = Union[str, os.PathLike]
Bounds = Tuple[float, float, float, float]
AxesArg = Union['Axes', Sequence['Axes'], None]
Drawn = Union[pathlib.Path, 'Axes', List['Axes']]

# ----------------------------------------------------------------------------- plumbing


def _new_figure(panels: int, columns: int, panel_size: Tuple[float, float], figsize, dpi) -> Tuple['Figure', list]:
  from matplotlib.figure import Figure  # pylint: disable=import-outside-toplevel

  rows_ = math.ceil(panels / columns)
  if figsize is None:
    figsize = (panel_size[0] * columns, panel_size[1] * rows_)
  fig = Figure(figsize=figsize, dpi=dpi, layout='constrained')
  axes = fig.subplots(rows_, columns, squeeze=False).ravel()
  for a in axes[panels:]:
    a.set_visible(False)
  return fig, list(axes[:panels])


def _axes(ax: AxesArg, panels: int, what: str) -> Optional[list]:
  """The caller's Axes as a list of ``panels`` (None: make a figure)."""
  if ax is None:
    return None
  axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
  if len(axes) != panels:
    raise ValueError(f'ax: {len(axes)} Axes given; {what} draws {panels} panel(s), pass that many')
  return axes


def _finish(fig: 'Figure', axes: list, out: Optional[PathLike], dpi: float) -> Drawn:
  if out is None:
    return axes[0] if len(axes) == 1 else axes
  out = pathlib.Path(out)
  out.parent.mkdir(parents=True, exist_ok=True)
  fig.savefig(out, dpi=dpi)
  return out


def _check_dpi(dpi) -> None:
  if isinstance(dpi, bool) or not isinstance(dpi, (int, float)) or not dpi > 0:
    raise ValueError(f'dpi={dpi!r}; must be a number > 0')


def _label(v) -> str:
  if isinstance(v, (float, np.floating)) and float(v).is_integer():
    return str(int(v))
  return str(v.item() if isinstance(v, np.generic) else v)


def _key(v):
  """A group value as it compares across tables (a CSV's 1.0 equals a group's '1')."""
  try:
    return float(v)
  except (TypeError, ValueError):
    return str(v)


# ----------------------------------------------------------------------------- curves


def _run_csv(run: PathLike) -> pathlib.Path:
  p = pathlib.Path(run)
  return p / 'metrics.csv' if p.is_dir() else p


def _float(v) -> float:
  return math.nan if v in ('', None) else float(v)


def curves(
  runs: Union[PathLike, Sequence[PathLike]],
  column: Union[str, Sequence[str]] = 'best',
  out: Optional[PathLike] = None,
  labels: Optional[Sequence[str]] = None,
  x: str = 'generation',
  *,
  run_col: Optional[str] = None,
  point_labels: Optional[Mapping[str, str]] = None,
  panels: bool = False,
  smooth: int = 1,
  ax: AxesArg = None,
  title: Optional[str] = None,
  ylabel: Optional[str] = None,
  xlabel: Optional[str] = None,
  figsize: Optional[Tuple[float, float]] = None,
  dpi: float = DPI,
) -> Drawn:
  """Learning curves of run directories (each a metrics.csv, or the CSV's path): ``column``
  (one name or several, e.g. ``['best', 'mean']`` as Ch5 Fig 5.5) against ``x``, as the mean ±
  sd over the run's trials (``run_col``; default ``trial``, or ``seed`` for a PPO run),
  one curve per run (``labels``, default the directory names) and per sweep point (a
  ``sweep`` column) or reward setting (a ``setting`` column: a PPO run of several).  Empty
  cells (an episode return logged only where an episode ended, a term of another stage) are
  left out and the curve is drawn through the rest.

  Evolution runs: ``x='generation'`` (across stages), ``column`` any of best, best_so_far,
  mean, <term>_best ...; PPO runs: ``x='update'`` or ``'env_steps'`` (per seed: runs with other
  actor counts compare on it), ``column='reward'`` or ``'episode_return'``.

  ``point_labels``: a legend label per sweep point or reward setting (its ``sweep`` /
  ``setting`` value, e.g. ``{'fitness.use_deltas=0': '0-A'}``) in place of ``run [point]``;
  a key that no run has is refused, naming the points there are.

  ``panels``: one panel per column (terms of different scales, e.g. r1, r2 and the episode
  return); otherwise every column shares one.  ``smooth``: each trial's values are first
  averaged over a centred window of that many logged points (a PPO term that swings with the
  episode's phase); the sd is then over trials of the smoothed values."""
  _check_dpi(dpi)
  if not isinstance(panels, bool):
    raise ValueError(f'panels={panels!r}; must be True or False')
  if isinstance(smooth, bool) or not isinstance(smooth, (int, np.integer)) or smooth < 1:
    raise ValueError(f'smooth={smooth!r}; must be an int >= 1 (1: no smoothing)')
  runs = [runs] if isinstance(runs, (str, os.PathLike)) else list(runs)
  cols = [column] if isinstance(column, str) else list(column)
  if not runs:
    raise ValueError('runs: empty; give one or more run directories (or metrics.csv paths)')
  if not cols:
    raise ValueError('column: empty; give a metrics.csv column name or several')
  if labels is None:
    labels = [_run_csv(r).parent.name or str(r) for r in runs]
  if len(labels) != len(runs):
    raise ValueError(f'labels: {len(labels)} given for {len(runs)} runs; give one per run')
  n_panels = len(cols) if panels else 1
  axes = _axes(ax, n_panels, 'curves')
  if axes is None:
    fig, axes = _new_figure(n_panels, min(n_panels, 3), (6.4, 3.8) if n_panels == 1 else (4.6, 3.2), figsize, dpi)
  else:
    fig = axes[0].figure
  styles = ['-', '--', ':', '-.']
  curve = 0
  per = set()
  point_labels = dict(point_labels or {})
  seen_points = []
  for run, label in zip(runs, labels):
    path = _run_csv(run)
    data = runio.read_csv(path)
    if not data:
      raise ValueError(f'runs: {path} is missing or has no rows')
    header = list(data[0])
    rc = run_col or ('trial' if 'trial' in header else 'seed')
    for name in [x, rc, *cols]:
      if name not in header:
        raise ValueError(f'{path} has no column {name!r} (x / run_col / column); columns: {", ".join(header)}')
    # one curve per sweep point or reward setting (a PPO run of several)
    group = next((g for g in ('sweep', 'setting') if g in header), None)
    points = list(dict.fromkeys(r[group] for r in data)) if group else [None]
    seen_points += [q for q in points if q is not None]
    for point in points:
      sel = [r for r in data if point is None or r[group] == point]
      per.add((len({r[rc] for r in sel}), rc))
      colour = f'C{curve % 10}'
      curve += 1
      for k, col in enumerate(cols):
        by_trial: Dict[str, Dict[float, float]] = {}
        for r in sel:
          v = _float(r.get(col))
          if math.isfinite(v):
            by_trial.setdefault(r[rc], {})[float(r[x])] = v
        by_x: Dict[float, List[float]] = {}
        for series in by_trial.values():
          at = sorted(series)
          for xv, v in zip(at, _moving_mean(np.array([series[t] for t in at]), smooth)):
            by_x.setdefault(xv, []).append(v)
        xs = np.array(sorted(by_x))
        vals = [np.array(by_x[v]) for v in xs]
        mu = np.array([v.mean() for v in vals])
        sd = np.array([v.std() for v in vals])
        a = axes[k if panels else 0]
        name = point_labels.get(point, label + ('' if point is None else f' [{point}]'))
        text = name + ('' if len(cols) == 1 or panels else f' {col}')
        marker = 'o' if len(xs) == 1 else None  # a run of one logged point is a dot, not an invisible line
        ls = '-' if panels else styles[k % len(styles)]
        a.plot(xs, mu, color=colour, ls=ls, lw=1.2, marker=marker, label=text, gid='curve')
        if any(len(v) > 1 for v in vals):
          a.fill_between(xs, mu - sd, mu + sd, color=colour, alpha=0.2, lw=0)
  unknown = [q for q in point_labels if q not in seen_points]
  if unknown:
    raise ValueError(
      f'point_labels: {unknown} name no sweep point or setting of these runs; they have: {list(dict.fromkeys(seen_points))}'
    )
  over = ', '.join(f'{n} {rc}{"s" if n != 1 else ""}' for n, rc in sorted(per))
  over += '' if smooth == 1 else f'; moving mean of {smooth} points'
  for k, a in enumerate(axes):
    a.set_xlabel(xlabel or {'env_steps': 'env steps per seed'}.get(x, x))
    a.set_ylabel(ylabel or (cols[k] if panels else cols[0] if len(cols) == 1 else 'value'))
    a.legend(fontsize=7)
  if panels and len(axes) > 1:
    fig.suptitle((f'{title}  ' if title else '') + f'(mean ± sd over {over})', fontsize=10)
  else:
    axes[0].set_title((f'{title}  ' if title else '') + f'(mean ± sd over {over})', fontsize=10)
  return _finish(fig, axes, out, dpi)


def _moving_mean(v: np.ndarray, k: int) -> np.ndarray:
  """Centred moving mean of ``v`` over ``k`` points (fewer at the ends)."""
  if k == 1 or len(v) == 0:
    return v
  c = np.concatenate([[0.0], np.cumsum(v)])
  i = np.arange(len(v))
  lo, hi = np.maximum(i - k // 2, 0), np.minimum(i - k // 2 + k, len(v))
  return (c[hi] - c[lo]) / (hi - lo)


# ----------------------------------------------------------------------------- box plots


def _significant(pairwise: Table, i: int, alpha: float) -> bool:
  if 'significant' in pairwise:
    v = pairwise['significant'][i]
    return str(v).strip().lower() in ('true', '1', '1.0') if isinstance(v, (str, np.str_)) else bool(v)
  return float(pairwise['p_adj'][i]) < alpha


def box_plot(
  table: Table,
  value: str,
  group: str,
  by: Optional[str] = None,
  pairwise: Optional[Table] = None,
  out: Optional[PathLike] = None,
  title: Optional[str] = None,
  ylabel: Optional[str] = None,
  *,
  order: Optional[Sequence] = None,
  by_order: Optional[Sequence] = None,
  highlight: Sequence = (),
  points: bool = True,
  alpha: float = 0.05,
  show_ns: bool = False,
  ax: Optional['Axes'] = None,
  figsize: Optional[Tuple[float, float]] = None,
  dpi: float = DPI,
) -> Drawn:
  """Box plots of ``value`` per ``group`` (a condition: setting, step, controller), the
  observations overlaid as jittered points (Ch3 Fig 3.8/3.11, Ch7 Fig 7.5).  With ``by``,
  one cluster of boxes per value of ``by`` (e.g. per controller), the groups side by side in
  each and coloured alike across clusters.  ``order``/``by_order``: the groups' and clusters'
  order (default: first appearance); boxes of the groups in ``highlight`` get bold lines (Ch5
  Fig 5.9: the setting the controllers were obtained in).

  ``pairwise``: a table of pairwise tests (``stats.pairwise_mannwhitney``; columns a, b,
  p_adj, optionally significant and, with ``by``, the ``by`` column) -- one bracket with
  stars (``stats.stars``) over each significant pair (``significant``, else p_adj <
  ``alpha``; also the others, marked ns, with ``show_ns``), stacked so none overlap."""
  _check_dpi(dpi)
  for arg, name in (('value', value), ('group', group)) + ((('by', by),) if by is not None else ()):
    if name not in table:
      raise ValueError(f'box_plot: {arg}={name!r} is no column of the table; columns: {", ".join(table)}')
  y = np.asarray(table[value])
  if y.dtype.kind not in 'fiub':
    raise ValueError(f'box_plot: value={value!r} is a text column; it must be numeric')
  y = y.astype(float)
  g = [_key(v) for v in table[group]]
  b = [_key(v) for v in table[by]] if by is not None else [None] * rows(table)
  groups = [_key(v) for v in order] if order is not None else list(dict.fromkeys(g))
  clusters = [_key(v) for v in by_order] if by_order is not None else list(dict.fromkeys(b))
  names = {k: _label(v) for k, v in zip(g, table[group])} | {_key(v): _label(v) for v in (order or ())}
  cnames = {k: _label(v) for k, v in zip(b, table[by])} if by is not None else {}
  bold = {_key(v) for v in highlight}
  gi = np.array(g, dtype=object)
  bi = np.array(b, dtype=object)
  pos: Dict[Tuple, float] = {}
  data: Dict[Tuple, np.ndarray] = {}
  for c, cl in enumerate(clusters):
    for i, gr in enumerate(groups):
      v = y[(gi == gr) & ((bi == cl) if by is not None else True)]
      v = v[np.isfinite(v)]
      if len(v):
        pos[(cl, gr)] = c * (len(groups) + 1) + i if by is not None else i
        data[(cl, gr)] = v
  if not data:
    raise ValueError(f'box_plot: no finite {value!r} values in the groups {groups}')
  if ax is None:
    wide = len(pos) * 0.75 + 1.5
    fig, axes = _new_figure(1, 1, (max(4.0, wide), 4.0), figsize, dpi)
  else:
    fig, axes = ax.figure, [ax]
  a = axes[0]
  rng = np.random.default_rng(0)  # the same jitter in every figure
  keys = list(pos)
  for cl, gr in keys:
    colour = f'C{groups.index(gr) % 10}'
    lw = 2.4 if gr in bold else 1.0
    bp = a.boxplot(
      [data[(cl, gr)]],
      positions=[pos[(cl, gr)]],
      widths=0.6,
      patch_artist=True,
      showfliers=not points,
      medianprops=dict(color='k', lw=lw),
      boxprops=dict(lw=lw),
      whiskerprops=dict(lw=lw),
      capprops=dict(lw=lw),
    )
    bp['boxes'][0].set(fc=(*_rgb(colour), 0.35), ec='k')
    if points:
      v = data[(cl, gr)]
      a.scatter(pos[(cl, gr)] + rng.uniform(-0.18, 0.18, len(v)), v, s=7, c=colour, alpha=0.6, lw=0, zorder=3)
  if by is None:
    a.set_xticks([pos[k] for k in keys], [names[gr] for _, gr in keys])
    a.set_xlabel(group)
  else:
    centres = [c * (len(groups) + 1) + 0.5 * (len(groups) - 1) for c in range(len(clusters))]
    a.set_xticks(centres, [cnames.get(cl, _label(cl)) for cl in clusters])
    a.set_xlabel(by)
    from matplotlib.patches import Patch  # pylint: disable=import-outside-toplevel

    handles = [
      Patch(fc=(*_rgb(f'C{i % 10}'), 0.35), ec='k', label=names.get(gr, _label(gr))) for i, gr in enumerate(groups)
    ]
    a.legend(handles=handles, title=group, fontsize=7, title_fontsize=8)
  a.set_ylabel(ylabel or value)
  if title:
    a.set_title(title, fontsize=10)
  if pairwise is not None:
    _brackets(a, pairwise, by, pos, data, alpha, show_ns, names)
  return _finish(fig, axes, out, dpi)


def _rgb(colour: str) -> Tuple[float, float, float]:
  from matplotlib.colors import to_rgb  # pylint: disable=import-outside-toplevel

  return to_rgb(colour)


def _brackets(a, pairwise: Table, by, pos, data, alpha, show_ns, names) -> None:
  """Significance brackets over the boxes (stacked: narrow spans first, each above the
  boxes it spans and the brackets under it)."""
  for col in ('a', 'b', 'p_adj'):
    if col not in pairwise:
      raise ValueError(f'pairwise: no column {col!r}; needs a, b, p_adj (columns: {", ".join(pairwise)})')
  if by is not None and rows(pairwise) and by not in pairwise:
    raise ValueError(f'pairwise: no column {by!r}; with by={by!r} each pair names its cluster')
  lo_all = min(float(v.min()) for v in data.values())
  hi_all = max(float(v.max()) for v in data.values())
  step = 0.07 * ((hi_all - lo_all) or 1.0)
  todo = []
  for i in range(rows(pairwise)):
    sig = _significant(pairwise, i, alpha)
    if not (sig or show_ns):
      continue
    cl = _key(pairwise[by][i]) if by is not None else None
    ka, kb = (cl, _key(pairwise['a'][i])), (cl, _key(pairwise['b'][i]))
    for k in (ka, kb):
      if k not in pos:
        where_ = f' in {by}={_label(cl)}' if by is not None else ''
        raise ValueError(
          f'pairwise row {i}: group {_label(k[1])!r}{where_} has no box; groups: {[names[g] for _, g in pos]}'
        )
    x0, x1 = sorted((pos[ka], pos[kb]))
    todo.append((x1 - x0, x0, x1, float(pairwise['p_adj'][i]), sig))
  placed: List[Tuple[float, float, float]] = []
  top = hi_all
  for _, x0, x1, p, sig in sorted(todo):
    base = max(float(data[k].max()) for k, x in pos.items() if x0 <= x <= x1)
    base = max([base] + [yb for (u0, u1, yb) in placed if u0 <= x1 and x0 <= u1])
    yb = base + step
    placed.append((x0, x1, yb))
    a.plot([x0, x0, x1, x1], [yb - 0.3 * step, yb, yb, yb - 0.3 * step], color='k', lw=0.9, gid='bracket')
    a.text(0.5 * (x0 + x1), yb, stats.stars(p), ha='center', va='bottom', fontsize=8, gid='stars')
    top = max(top, yb + step)
  if placed:
    lo, hi = a.get_ylim()
    a.set_ylim(lo, max(hi, top + 0.3 * step))


# ----------------------------------------------------------------------------- paths, heat maps


def _outline(model, shapes) -> List[Shape]:
  if model is not None and shapes is not None:
    raise ValueError('model and arena_outline both given; pass one (arena_outline(model) is what model gives)')
  if model is not None:
    return arena_outline(model)
  return list(shapes or [])


def _data_bounds(pts: np.ndarray, pad: float, what: str, shape) -> Bounds:
  ok = np.isfinite(pts).all(-1)
  if not ok.any():
    raise ValueError(f'{what}: no finite position in xy of shape {shape}')
  p = pts[ok]
  x0, y0 = p.min(0) - pad
  x1, y1 = p.max(0) + pad
  return float(x0), float(x1), float(y0), float(y1)


def _check_extent(extent) -> Bounds:
  try:
    x0, x1, y0, y1 = (float(v) for v in extent)
  except (TypeError, ValueError):
    raise ValueError(f'extent={extent!r}; must be (x0, x1, y0, y1)') from None
  if not (x0 < x1 and y0 < y1 and all(map(math.isfinite, (x0, x1, y0, y1)))):
    raise ValueError(f'extent={extent!r}; needs finite x0 < x1 and y0 < y1')
  return x0, x1, y0, y1


def _panel_size(extent: Bounds, width: float) -> Tuple[float, float]:
  w, h = extent[1] - extent[0], extent[3] - extent[2]
  return width, min(max(width * h / w, 1.4), width) + 0.6


_MARKS = 'o^*svDpP'


def _episodes(xy) -> np.ndarray:
  """``xy`` as an array; a list of (robots, T_e, 2) episodes of different lengths is stacked
  with NaN after each one's end."""
  if isinstance(xy, (list, tuple)) and xy:
    eps = [np.asarray(e, dtype=float) for e in xy]
    if all(e.ndim == 3 and e.shape[0] == eps[0].shape[0] and e.shape[2] == 2 for e in eps):
      T = max(e.shape[1] for e in eps)
      return np.stack([np.pad(e, ((0, 0), (0, T - e.shape[1]), (0, 0)), constant_values=np.nan) for e in eps])
  return np.asarray(xy, dtype=float)


def trajectories(
  xy: np.ndarray,
  out: Optional[PathLike] = None,
  model: Optional[mujoco.MjModel] = None,
  arena_outline: Optional[Sequence[Shape]] = None,
  every: Union[int, Sequence[int], None] = None,
  labels: Optional[Sequence[str]] = None,
  *,
  dt: Optional[float] = None,
  overlay: bool = False,
  extent: Optional[Sequence[float]] = None,
  columns: Optional[int] = None,
  colorbar: bool = True,
  title: Optional[str] = None,
  ax: AxesArg = None,
  figsize: Optional[Tuple[float, float]] = None,
  dpi: float = DPI,
) -> Drawn:
  """Robot paths in the plane (Ch4 Fig 4.9, Ch7 Fig 7.7) over the arena of ``model`` (or the
  shapes ``arena_outline`` gives): ``xy`` (robots, T, 2), e.g. :func:`torso.torso_xy` of a
  replay, or (episodes, robots, T, 2) (or a list of (robots, T_e, 2) episodes of any
  lengths) -- one panel per episode, or all on one Axes with ``overlay`` (each episode one
  colour).  ``evaluate_policy``'s (episodes, T, robots, 2) is
  ``xy.transpose(0, 2, 1, 3)``.

  Each path starts at a white circle and ends at a black square.  ``every``: an int k puts
  a marker every k steps coloured by time (steps, or seconds with ``dt``; default about ten
  per path); a list of steps instead marks the robots' positions at those steps with one
  marker shape each (circle, triangle, star, ... as the thesis's figures; ``[]``: none).
  ``labels``: one per episode (panel titles, or legend entries with ``overlay``); for a
  (robots, T, 2) ``xy``, one per robot (legend).  ``extent`` (x0, x1, y0, y1): the view;
  default the paths' bounds plus 1 m (``outline.outline_bounds(shapes)`` shows the whole arena).
  Non-finite positions are gaps."""
  _check_dpi(dpi)
  q = _episodes(xy)
  if q.ndim not in (3, 4) or q.shape[-1] != 2 or q.shape[-2] < 1 or q.shape[-3] < 1:
    raise ValueError(f'trajectories: xy has shape {q.shape}; allowed (robots, T, 2) or (episodes, robots, T, 2)')
  single = q.ndim == 3
  eps = q[None] if single else q
  E, R, T, _ = eps.shape
  if labels is not None and len(labels) != (R if single else E):
    need = f'{R} robots' if single else f'{E} episodes'
    raise ValueError(f'labels: {len(labels)} given for {need}; give one each')
  if every is None:
    every = max(1, T // 10)
  if isinstance(every, (int, np.integer)) and not isinstance(every, bool):
    if every < 1:
      raise ValueError(f'every={every}; an int must be >= 1 (a list of steps marks those steps; [] none)')
    marks, ticks = [], np.arange(0, T, int(every))
  else:
    marks = [int(s) for s in every]
    if any(s < 0 for s in marks):
      raise ValueError(f'every={list(every)}; steps must be >= 0')
    marks, ticks = [s for s in marks if s < T], np.arange(0)
  if dt is not None and not (isinstance(dt, (int, float)) and dt > 0):
    raise ValueError(f'dt={dt!r}; must be a number > 0 (seconds per step) or None')
  shapes = _outline(model, arena_outline)
  view = _check_extent(extent) if extent is not None else _data_bounds(eps, 1.0, 'trajectories', q.shape)
  panels = 1 if (single or overlay) else E
  axes = _axes(ax, panels, 'trajectories')
  if axes is None:
    if columns is None:
      wide = (view[1] - view[0]) >= 2.0 * (view[3] - view[2])
      columns = 1 if wide else min(panels, 3)
    size = _panel_size(view, 7.0 if columns == 1 else 4.2)
    fig, axes = _new_figure(panels, min(columns, panels), size, figsize, dpi)
  else:
    fig = axes[0].figure
  scale = 1.0 if dt is None else float(dt)
  scatter = None
  for e in range(E):
    a = axes[0 if panels == 1 else e]
    for r in range(R):
      path = eps[e, r]
      colour = f'C{(e if overlay else r) % 10}'
      label = None
      if labels is not None and (single or overlay) and (single or r == 0):
        label = labels[r if single else e]
      a.plot(path[:, 0], path[:, 1], color=colour, lw=0.9, alpha=0.85, label=label, zorder=2)
      ok = np.flatnonzero(np.isfinite(path).all(-1))
      if not len(ok):
        continue
      first, last = path[ok[0]], path[ok[-1]]
      a.scatter(*first, marker='o', s=26, fc='w', ec='k', lw=0.9, zorder=4, gid='start')
      a.scatter(*last, marker='s', s=20, fc='k', ec='k', zorder=4, gid='end')
      if len(ticks):
        scatter = a.scatter(
          path[ticks, 0], path[ticks, 1], c=ticks * scale, cmap='viridis', vmin=0.0, vmax=max(T - 1, 1) * scale,
          s=9, lw=0, zorder=3, gid='time',
        )  # fmt: skip
      for s, mk in zip(marks, _MARKS):
        a.scatter(*path[s], marker=mk, s=34, fc=colour, ec='k', lw=0.6, zorder=5, gid=f'step {s}')
  for i, a in enumerate(axes):
    draw_outline(a, shapes)
    a.set_xlim(view[0], view[1])
    a.set_ylim(view[2], view[3])
    a.set_aspect('equal', adjustable='box')
    a.set_xlabel('x (m)')
    a.set_ylabel('y (m)')
    if labels is not None and not (single or overlay):
      a.set_title(labels[i], fontsize=9)
    _path_legend(a, marks, labels is not None and (single or overlay))
  if title:
    fig.suptitle(title, fontsize=10)
  if scatter is not None and colorbar:
    fig.colorbar(scatter, ax=axes, label='time (s)' if dt is not None else 'step', shrink=0.8)
  return _finish(fig, axes, out, dpi)


def _path_legend(a, marks: Sequence[int], with_lines: bool) -> None:
  from matplotlib.lines import Line2D  # pylint: disable=import-outside-toplevel

  handles = a.get_legend_handles_labels()[0] if with_lines else []
  handles += [
    Line2D([], [], marker='o', ls='', mfc='w', mec='k', label='start'),
    Line2D([], [], marker='s', ls='', mfc='k', mec='k', label='end'),
  ]
  handles += [Line2D([], [], marker=mk, ls='', mfc='0.6', mec='k', label=f'step {s}') for s, mk in zip(marks, _MARKS)]
  a.legend(handles=handles, fontsize=6, loc='best', framealpha=0.7)


def _bins(bins, view: Bounds) -> Tuple[int, int]:
  if isinstance(bins, (int, np.integer)) and not isinstance(bins, bool) and bins >= 1:
    w, h = view[1] - view[0], view[3] - view[2]
    n = int(bins)
    return (n, max(1, round(n * h / w))) if w >= h else (max(1, round(n * w / h)), n)
  if (
    isinstance(bins, (tuple, list))
    and len(bins) == 2
    and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 1 for v in bins)
  ):
    return int(bins[0]), int(bins[1])
  raise ValueError(f'bins={bins!r}; allowed: an int >= 1 (cells along the longer side, square cells) or (nx, ny)')


def heat_map(
  xy: np.ndarray,
  out: Optional[PathLike] = None,
  model: Optional[mujoco.MjModel] = None,
  bins: Union[int, Tuple[int, int]] = 60,
  extent: Optional[Sequence[float]] = None,
  *,
  arena_outline: Optional[Sequence[Shape]] = None,
  log: bool = False,
  cmap: str = 'magma',
  title: Optional[str] = None,
  ax: Optional['Axes'] = None,
  figsize: Optional[Tuple[float, float]] = None,
  dpi: float = DPI,
) -> Drawn:
  """Occupancy of the plane (Ch5 Fig 5.7(d)): a 2-D histogram of every position in ``xy``
  (any shape (..., 2): (robots, T, 2), (episodes, robots, T, 2)), counts in robot-steps per
  cell (zero cells blank; ``log``: a log colour scale), with the arena of ``model`` (or the
  shapes ``arena_outline``) drawn on top as outlines.  ``extent`` (x0, x1, y0, y1): the
  histogram's region (default the positions' bounds); positions outside it are not counted.
  ``bins``: cells along the longer side (square cells), or (nx, ny)."""
  _check_dpi(dpi)
  q = np.asarray(xy, dtype=float)
  if q.ndim < 2 or q.shape[-1] != 2:
    raise ValueError(f'heat_map: xy has shape {q.shape}; allowed (..., 2): (robots, T, 2) or (episodes, robots, T, 2)')
  pts = q.reshape(-1, 2)
  pts = pts[np.isfinite(pts).all(1)]
  if extent is not None:
    view = _check_extent(extent)
  else:
    view = _data_bounds(q, 0.0, 'heat_map', q.shape)
    if view[1] - view[0] < 1e-9 or view[3] - view[2] < 1e-9:  # all points on one line
      view = (view[0] - 0.5, view[1] + 0.5, view[2] - 0.5, view[3] + 0.5)
  nx, ny = _bins(bins, view)
  counts, _, _ = np.histogram2d(pts[:, 0], pts[:, 1], bins=(nx, ny), range=[view[:2], view[2:]])
  shapes = _outline(model, arena_outline)
  if ax is None:
    fig, axes = _new_figure(1, 1, _panel_size(view, 6.4), figsize, dpi)
  else:
    fig, axes = ax.figure, [ax]
  a = axes[0]
  from matplotlib.colors import LogNorm  # pylint: disable=import-outside-toplevel

  shown = np.ma.masked_equal(counts.T, 0)
  norm = LogNorm(vmin=1, vmax=max(counts.max(), 1)) if log else None
  im = a.imshow(shown, origin='lower', extent=view, cmap=cmap, norm=norm, interpolation='nearest', aspect='equal')
  im.set_gid('occupancy')
  draw_outline(a, shapes, filled=False, zorder=3)
  a.set_xlim(view[0], view[1])
  a.set_ylim(view[2], view[3])
  a.set_xlabel('x (m)')
  a.set_ylabel('y (m)')
  a.set_title(title or f'occupancy ({int(counts.sum())} robot-steps)', fontsize=10)
  fig.colorbar(im, ax=a, label='robot-steps per cell', shrink=0.8)
  return _finish(fig, axes, out, dpi)


# ----------------------------------------------------------------------------- factors over time


def factor_series(
  series: Mapping[str, np.ndarray],
  out: Optional[PathLike] = None,
  dt: Optional[float] = None,
  *,
  label: Optional[str] = None,
  spread: str = 'sd',
  labels: Optional[Sequence[str]] = None,
  columns: Optional[int] = None,
  title: Optional[str] = None,
  ax: AxesArg = None,
  figsize: Optional[Tuple[float, float]] = None,
  dpi: float = DPI,
) -> Drawn:
  """Measurement factors over time (Ch7 Fig 7.8; torso roll and pitch of a replay): one panel
  per ``{name: array}`` of ``series``, each (episodes, T) or (T,), against the step (or
  seconds, with ``dt``).  ``spread='sd'``: the mean over episodes with a ± sd band;
  ``'runs'``: every episode its own line (``labels``: one per episode, for the legend).
  ``label`` names this call's curves in the legend, so calls onto the same Axes (``ax``, one
  per factor) compare settings."""
  _check_dpi(dpi)
  if not series:
    raise ValueError('series: empty; give {name: array (episodes, T) or (T,)}')
  if spread not in ('sd', 'runs'):
    raise ValueError(f"spread={spread!r}; allowed: ['runs', 'sd']")
  if dt is not None and not (isinstance(dt, (int, float)) and dt > 0):
    raise ValueError(f'dt={dt!r}; must be a number > 0 (seconds per step) or None')
  arrays = {}
  for name, v in series.items():
    a = np.asarray(v, dtype=float)
    if a.ndim not in (1, 2) or a.shape[-1] < 1:
      raise ValueError(f'series[{name!r}] has shape {a.shape}; allowed (episodes, T) or (T,)')
    arrays[name] = a.reshape(-1, a.shape[-1])
  if labels is not None:
    for name, a in arrays.items():
      if len(labels) != a.shape[0]:
        raise ValueError(f'labels: {len(labels)} given; series[{name!r}] has {a.shape[0]} episodes')
  n = len(arrays)
  axes = _axes(ax, n, 'factor_series')
  if axes is None:
    fig, axes = _new_figure(n, min(columns or 4, n), (4.2, 3.2), figsize, dpi)
  else:
    fig = axes[0].figure
  for a, (name, v) in zip(axes, arrays.items()):
    t = np.arange(v.shape[1]) * (1.0 if dt is None else dt)
    if spread == 'sd':
      with np.errstate(all='ignore'):
        mu, sd = np.nanmean(v, 0), np.nanstd(v, 0)
      (line,) = a.plot(t, mu, lw=1.1, label=label, gid='mean')
      if v.shape[0] > 1:
        a.fill_between(t, mu - sd, mu + sd, color=line.get_color(), alpha=0.25, lw=0)
    else:
      colour = None
      for k, row in enumerate(v):
        text = labels[k] if labels is not None else (label if k == 0 else None)
        (line,) = a.plot(t, row, lw=0.8, color=colour if labels is None else None, label=text, gid='run')
        colour = line.get_color()
    a.set_title(name, fontsize=10)
    a.set_xlabel('time (s)' if dt is not None else 'step')
    if label is not None or labels is not None:
      a.legend(fontsize=7)
  if title:
    fig.suptitle(title, fontsize=10)
  return _finish(fig, axes, out, dpi)
