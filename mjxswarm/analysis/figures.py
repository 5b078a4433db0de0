"""Figures of runs, tables and series: learning curves of run directories (Ch3 Fig 3.5/3.7,
Ch5 Fig 5.5, Ch7 Fig 7.4), box plots with significance brackets (Ch3 Fig 3.8/3.11, Ch5
Fig 5.9, Ch7 Fig 7.5) and measurement factors over time (Ch7 Fig 7.8).  Robot paths and
position heat maps over the arena are :mod:`mjxswarm.analysis.maps`.

Each function draws onto the Axes it is given (``ax=``, so figures compose) or onto a figure
of its own; with ``out`` it writes a PNG of ``figsize × dpi`` pixels and returns the path,
without it returns the Axes drawn on (:mod:`mjxswarm.analysis.plotting`).
"""

from __future__ import annotations

import math
import os
import pathlib
from typing import TYPE_CHECKING, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from mjxswarm import runio
from mjxswarm.analysis import stats
from mjxswarm.analysis.plotting import DPI, AxesArg, Drawn, PathLike
from mjxswarm.analysis.plotting import check_dpi, check_dt, finish, new_figure, panel_axes
from mjxswarm.analysis.table import Table, rows

if TYPE_CHECKING:
  from matplotlib.axes import Axes


# ----------------------------------------------------------------------------- group values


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
  stage: Optional[int] = None,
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
  episode's phase); the sd is then over trials of the smoothed values.

  ``stage``: only the rows of that stage of a staged evolution (its ``stage`` column, 0 first;
  e.g. Ch6's step stage, whose totals are on another scale than the stages before it)."""
  check_dpi(dpi)
  if stage is not None and (isinstance(stage, bool) or not isinstance(stage, (int, np.integer)) or stage < 0):
    raise ValueError(f'stage={stage!r}; must be an int >= 0 (a stage of the runs, 0 first) or None (all)')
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
  axes = panel_axes(ax, n_panels, 'curves')
  if axes is None:
    fig, axes = new_figure(n_panels, min(n_panels, 3), (6.4, 3.8) if n_panels == 1 else (4.6, 3.2), figsize, dpi)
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
    if stage is not None:
      stages = sorted({int(r['stage']) for r in data}) if 'stage' in header else []
      if int(stage) not in stages:
        raise ValueError(
          f'stage={stage}: {path} has stages {stages}' if stages else f'stage={stage}: {path} has no stage column'
        )
      data = [r for r in data if int(r['stage']) == int(stage)]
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
  return finish(fig, axes, out, dpi)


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
  check_dpi(dpi)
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
    fig, axes = new_figure(1, 1, (max(4.0, wide), 4.0), figsize, dpi)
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
      few = len(v) <= 20  # one point per controller (--per): each one visible, edged
      a.scatter(
        pos[(cl, gr)] + rng.uniform(-0.18, 0.18, len(v)),
        v,
        s=28 if few else 7,
        c=colour,
        alpha=0.9 if few else 0.6,
        lw=0.6 if few else 0,
        edgecolors='k' if few else 'none',
        zorder=3,
      )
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
  return finish(fig, axes, out, dpi)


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
  check_dpi(dpi)
  if not series:
    raise ValueError('series: empty; give {name: array (episodes, T) or (T,)}')
  if spread not in ('sd', 'runs'):
    raise ValueError(f"spread={spread!r}; allowed: ['runs', 'sd']")
  check_dt(dt)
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
  axes = panel_axes(ax, n, 'factor_series')
  if axes is None:
    fig, axes = new_figure(n, min(columns or 4, n), (4.2, 3.2), figsize, dpi)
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
  return finish(fig, axes, out, dpi)
