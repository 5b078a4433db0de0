"""Figures in the arena's plane: robot paths with time markers (Ch4 Fig 4.9, Ch5 Fig 5.10,
Ch7 Fig 7.7) and position heat maps (Ch5 Fig 5.7(d)), drawn over the arena of the compiled
MuJoCo model (:func:`outline.arena_outline`: every static geom's top-down footprint), so a
figure shows the walls, step, obstacles and target areas that the robots met.  Axes, PNGs
and arguments as every figure of the layer (:mod:`mjxswarm.analysis.plotting`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, List, Optional, Sequence, Tuple, Union

import mujoco
import numpy as np

from mjxswarm.analysis.outline import Shape, arena_outline, draw_outline
from mjxswarm.analysis.plotting import DPI, AxesArg, Drawn, PathLike
from mjxswarm.analysis.plotting import check_dpi, check_dt, finish, new_figure, panel_axes

if TYPE_CHECKING:
  from matplotlib.axes import Axes


Bounds = Tuple[float, float, float, float]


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
  check_dpi(dpi)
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
  check_dt(dt)
  shapes = _outline(model, arena_outline)
  view = _check_extent(extent) if extent is not None else _data_bounds(eps, 1.0, 'trajectories', q.shape)
  panels = 1 if (single or overlay) else E
  axes = panel_axes(ax, panels, 'trajectories')
  if axes is None:
    if columns is None:
      wide = (view[1] - view[0]) >= 2.0 * (view[3] - view[2])
      columns = 1 if wide else min(panels, 3)
    size = _panel_size(view, 7.0 if columns == 1 else 4.2)
    fig, axes = new_figure(panels, min(columns, panels), size, figsize, dpi)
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
  return finish(fig, axes, out, dpi)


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
  check_dpi(dpi)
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
    fig, axes = new_figure(1, 1, _panel_size(view, 6.4), figsize, dpi)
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
  return finish(fig, axes, out, dpi)
