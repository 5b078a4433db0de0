"""What every figure of the analysis layer shares: a figure of panels, the caller's Axes,
writing the PNG, the argument checks and the types (:mod:`mjxswarm.analysis.figures`,
:mod:`mjxswarm.analysis.maps`).

Each figure function draws onto the Axes it is given (``ax=``, so figures compose) or onto a
figure of its own; with ``out`` it writes a PNG of ``figsize × dpi`` pixels and returns the
path, without it returns the Axes drawn on.  Figures are ``matplotlib.figure.Figure`` objects
that the Agg canvas renders: pyplot's global backend and figure list are never touched.
"""

from __future__ import annotations

import math
import os
import pathlib
from typing import TYPE_CHECKING, Any, List, Optional, Sequence, Tuple, Union

import numpy as np

if TYPE_CHECKING:
  from matplotlib.axes import Axes
  from matplotlib.figure import Figure

DPI = 110
"""Default resolution of the PNGs (dots per inch)."""
PathLike = Union[str, os.PathLike]
AxesArg = Union['Axes', Sequence['Axes'], None]
Drawn = Union[pathlib.Path, 'Axes', List['Axes']]


def new_figure(
  panels: int, columns: int, panel_size: Tuple[float, float], figsize: Optional[Tuple[float, float]], dpi: float
) -> Tuple['Figure', list]:
  """A constrained-layout Figure of ``panels`` Axes in ``columns`` columns, each
  ``panel_size`` inches unless ``figsize`` gives the whole; the unused cells are hidden."""
  from matplotlib.figure import Figure  # pylint: disable=import-outside-toplevel

  rows_ = math.ceil(panels / columns)
  if figsize is None:
    figsize = (panel_size[0] * columns, panel_size[1] * rows_)
  fig = Figure(figsize=figsize, dpi=dpi, layout='constrained')
  axes = fig.subplots(rows_, columns, squeeze=False).ravel()
  for a in axes[panels:]:
    a.set_visible(False)
  return fig, list(axes[:panels])


def panel_axes(ax: AxesArg, panels: int, what: str) -> Optional[list]:
  """The caller's Axes as a list of ``panels`` (None: make a figure)."""
  if ax is None:
    return None
  axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
  if len(axes) != panels:
    raise ValueError(f'ax: {len(axes)} Axes given; {what} draws {panels} panel(s), pass that many')
  return axes


def finish(fig: 'Figure', axes: list, out: Optional[PathLike], dpi: float) -> Drawn:
  """With ``out``: the figure written there as a PNG (parents made), its path; without:
  the Axes drawn on (one, or the list)."""
  if out is None:
    return axes[0] if len(axes) == 1 else axes
  out = pathlib.Path(out)
  out.parent.mkdir(parents=True, exist_ok=True)
  fig.savefig(out, dpi=dpi)
  return out


def check_dpi(dpi: Any) -> None:
  """Refuses a ``dpi`` that is not a number > 0."""
  if isinstance(dpi, bool) or not isinstance(dpi, (int, float)) or not dpi > 0:
    raise ValueError(f'dpi={dpi!r}; must be a number > 0')


def check_dt(dt: Any) -> None:
  """Refuses a ``dt`` (seconds per step) that is neither None nor a number > 0."""
  if dt is not None and not (isinstance(dt, (int, float)) and not isinstance(dt, bool) and dt > 0):
    raise ValueError(f'dt={dt!r}; must be a number > 0 (seconds per step) or None')
