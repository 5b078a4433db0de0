"""Tidy tables: one row per observation, one column per variable, held as
``{column name: 1-D numpy array}`` (every column the same length).  Re-evaluations write them,
statistics and figures read them; CSV on disk.

    t = read_csv('evaluation.csv')
    for (controller,), rows in group_by(t, ['controller']):
      print(controller, rows['total'].mean())

A column is numeric (float64) when every value of it parses as a number (``nan``, ``inf``
included), else text (numpy ``str``).
"""

from __future__ import annotations

import csv
import math
import os
import pathlib
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

Table = Dict[str, np.ndarray]


def make_table(columns: Mapping[str, Sequence]) -> Table:
  """A table from ``{name: values}``: each column a 1-D array, all of one length."""
  out = {}
  for name, values in columns.items():
    a = np.asarray(values)
    if a.ndim != 1:
      raise ValueError(f'table column {name!r} has shape {a.shape}; a column is 1-D')
    out[str(name)] = a
  lengths = {k: len(v) for k, v in out.items()}
  if len(set(lengths.values())) > 1:
    raise ValueError(f'table columns differ in length: {lengths}')
  return out


def rows(table: Table) -> int:
  """The number of rows."""
  return len(next(iter(table.values()))) if table else 0


def concat(tables: Sequence[Table]) -> Table:
  """Rows of ``tables`` one after another (all with the same columns)."""
  tables = [t for t in tables if t]
  if not tables:
    return {}
  names = list(tables[0])
  for t in tables[1:]:
    if list(t) != names:
      raise ValueError(f'concat: columns {list(t)} differ from {names}')
  return {k: np.concatenate([t[k] for t in tables]) for k in names}


def concat_shared(tables: Sequence[Table]) -> Tuple[Table, List[str]]:
  """Rows of ``tables`` one after another in the columns that every one of them has (e.g. the
  re-evaluations of two checkpoints, one written before a column was added), in the first
  table's order; also the names of the columns left out, each once."""
  tables = list(tables)
  shared = [c for c in tables[0] if all(c in t for t in tables[1:])] if tables else []
  left_out = list(dict.fromkeys(c for t in tables for c in t if c not in shared))
  return concat([{c: t[c] for c in shared} for t in tables]), left_out


def stacked(named: Sequence[Tuple[str, Table]]) -> Table:
  """The tables of ``named`` (name, table) pairs one under another, a first column ``table``
  naming each row's table and the union of their columns after it (a cell a table lacks is
  empty): every statistic of one ``compare`` call in one CSV."""
  cols = ['table'] + list(dict.fromkeys(c for _, tab in named for c in tab))
  out: Dict[str, list] = {c: [] for c in cols}
  for n, tab in named:
    n_rows = rows(tab)
    out['table'] += [n] * n_rows
    for c in cols[1:]:
      out[c] += list(tab[c]) if c in tab else [''] * n_rows
  return {c: np.asarray(v, dtype=object) for c, v in out.items()}


def select(table: Table, mask: np.ndarray) -> Table:
  """The rows where ``mask`` is true (or the rows at integer indices ``mask``)."""
  return {k: v[mask] for k, v in table.items()}


def where(table: Table, **equal: Any) -> Table:
  """The rows whose columns equal the given values: ``where(t, condition='step=0.45')``."""
  mask = np.ones(rows(table), bool)
  for name, value in equal.items():
    mask &= _column(table, name) == value
  return select(table, mask)


def group_by(table: Table, columns: Sequence[str]) -> Iterator[Tuple[Tuple, Table]]:
  """``(key tuple, sub-table)`` per distinct combination of ``columns``, in order of first
  appearance."""
  columns = list(columns)
  cols = [_column(table, c) for c in columns]
  seen: Dict[Tuple, List[int]] = {}
  for i in range(rows(table)):
    seen.setdefault(tuple(_scalar(c[i]) for c in cols), []).append(i)
  for key, idx in seen.items():
    yield key, select(table, np.asarray(idx, int))


AGGREGATES = ('median', 'mean')


def aggregate(table: Table, per: Sequence[str], values: Sequence[str], statistic: str = 'median') -> Table:
  """One row per distinct combination of the ``per`` columns (in order of first appearance):
  those columns, ``n`` (the rows it stands for), each of ``values`` reduced by ``statistic``
  ('median' or 'mean', over its finite values; NaN when it has none), and every other column
  that is constant within every group (e.g. a controller's sweep point and trial).  A
  re-evaluation's K rows per controller become one observation per controller, so a test
  over controllers (trials) does not count one controller's placements as independent."""
  if statistic not in AGGREGATES:
    raise ValueError(f'aggregate: statistic {statistic!r}; allowed: {", ".join(AGGREGATES)}')
  per, values = list(per), list(values)
  if not per:
    raise ValueError('aggregate: per names no column')
  for name in per + values:
    _column(table, name)
  for name in values:
    if name in per:
      raise ValueError(f'aggregate: {name!r} is both a per column and a value')
    if table[name].dtype.kind not in 'fiub':
      raise ValueError(f'aggregate: value column {name!r} is not numeric')
  groups = list(group_by(table, per))
  reduce = np.nanmedian if statistic == 'median' else np.nanmean
  out: Dict[str, List] = {name: [key[i] for key, _ in groups] for i, name in enumerate(per)}
  out['n'] = [rows(sub) for _, sub in groups]
  for name in values:
    col = []
    for _, sub in groups:
      x = np.asarray(sub[name], np.float64)
      col.append(float(reduce(x)) if np.isfinite(x).any() else float('nan'))
    out[name] = col
  for name, col in table.items():
    if name not in out and all(_constant(sub[name]) for _, sub in groups):
      out[name] = [_scalar(sub[name][0]) for _, sub in groups]
  return make_table(out)


def _constant(col: np.ndarray) -> bool:
  """Whether every value of ``col`` equals the first (NaN equal to NaN)."""
  if col.dtype.kind == 'f':
    return bool(np.all((col == col[0]) | (np.isnan(col) & np.isnan(col[0]))))
  return bool(np.all(col == col[0]))


def _column(table: Table, name: str) -> np.ndarray:
  if name not in table:
    raise ValueError(f'table has no column {name!r}; columns: {", ".join(table)}')
  return table[name]


def _scalar(x):
  return x.item() if isinstance(x, np.generic) else x


def _parse(values: List[str]) -> np.ndarray:
  try:
    return np.asarray([float(v) for v in values], np.float64)
  except ValueError:
    return np.asarray(values, dtype=str)


def read_csv(path: Union[str, os.PathLike]) -> Table:
  """A table from a CSV file with a header row."""
  with open(path, newline='') as f:
    reader = csv.reader(f)
    try:
      header = next(reader)
    except StopIteration:
      raise ValueError(f'{path}: empty file, no header row') from None
    data = list(reader)
  for i, r in enumerate(data):
    if len(r) != len(header):
      raise ValueError(f'{path}: row {i + 2} has {len(r)} fields; the header has {len(header)}')
  return {name: _parse([r[j] for r in data]) for j, name in enumerate(header)}


def _format(x) -> str:
  if isinstance(x, (float, np.floating)):
    return repr(float(x))  # round-trips exactly
  return str(x)


def write_csv(path: Union[str, os.PathLike], table: Table) -> pathlib.Path:
  """Writes ``table`` as CSV (floats with every digit); returns the path."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  n = rows(table)
  with open(path, 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(list(table))
    for i in range(n):
      w.writerow([_format(v[i]) for v in table.values()])
  return path


# ----------------------------------------------------------------------------- markdown
def _g(v: float, digits: int) -> str:
  """``v`` to ``digits`` significant digits, exponents written short (5.6e-5, not 5.6e-05)."""
  text = f'{v:.{max(digits, 1)}g}'
  if 'e' in text:
    mantissa, exponent = text.split('e')
    text = f'{mantissa}e{int(exponent)}'
  return text


def _column_kind(name: str, col: np.ndarray) -> str:
  """How a column's cells are written: 'p' (p-values: columns 'p' and 'p_*'), 'bool',
  'int' (integer dtype, or floats that are all whole, e.g. counts read back from CSV),
  'float' or 'text'."""
  if col.dtype == bool:
    return 'bool'
  if np.issubdtype(col.dtype, np.integer):
    return 'int'
  if np.issubdtype(col.dtype, np.floating):
    if name == 'p' or name.startswith('p_'):
      return 'p'
    finite = col[np.isfinite(col)]
    return 'int' if len(finite) and np.all(finite == np.round(finite)) and np.all(np.abs(finite) < 1e15) else 'float'
  return 'text'


def _cell(v, kind: str, digits: int, p_min: float) -> str:
  if kind == 'bool':
    return 'yes' if v else 'no'
  if kind == 'text':
    return str(v).replace('|', '\\|')
  v = float(v)
  if math.isnan(v):
    return 'n/a'
  if math.isinf(v):
    return 'inf' if v > 0 else '-inf'
  if kind == 'int':
    return str(int(v))
  if kind == 'p':
    return f'<{_g(p_min, 1)}' if v < p_min else _g(v, digits)
  if v != 0.0 and (abs(v) < 10.0**-digits or abs(v) >= 1e9):
    return _g(v, digits)
  return f'{v:.{digits}f}'


def markdown(table: Table, columns: Optional[Sequence[str]] = None, digits: int = 3, p_min: float = 1e-6) -> str:
  """``table`` as a GitHub markdown table (header, separator, one line per row): numbers with
  ``digits`` decimals (a column of whole numbers as integers), p-values (columns 'p' and
  'p_*') with ``digits`` significant digits or '<p_min' (e.g. '<1e-6'), booleans yes/no,
  NaN as 'n/a'; ``columns`` picks and orders the columns shown."""
  columns = list(table) if columns is None else list(columns)
  for c in columns:
    _column(table, c)
  if not columns:
    raise ValueError('markdown: no columns to show')
  if not (isinstance(digits, int) and digits >= 0):
    raise ValueError(f'markdown: digits={digits!r}; digits is an integer >= 0')
  lines = ['| ' + ' | '.join(columns) + ' |', '|' + '|'.join('---' for _ in columns) + '|']
  kinds = {c: _column_kind(c, table[c]) for c in columns}
  for i in range(rows(table)):
    cells = [_cell(table[c][i], kinds[c], digits, p_min) for c in columns]
    lines.append('| ' + ' | '.join(cells) + ' |')
  return '\n'.join(lines) + '\n'
