"""Nonparametric statistics over tidy tables (``mjxswarm.analysis.table``): summaries per
group, Kruskal–Wallis across groups, pairwise Mann–Whitney U with multiple-comparison
correction and effect sizes, conditions against a reference condition per controller (the
sensor-deactivation counts of Ch3 Table 3.3), and correlations of a measurement factor with
a score (Ch6 Fig 6.8).  The tests themselves are scipy's; this module groups rows, drops
non-finite values (and counts them), corrects p-values and lays results out as tables, so
they can be written with ``table.write_csv`` and printed with ``table.markdown``.

    t = table.read_csv('evaluation.csv')
    res = compare(t, 'total', 'condition', by='controller', reference='I')
    print(table.markdown(res['count']))

Every function takes column names; ``by`` is ``None``, one name or a list of names and
gives one set of results per distinct combination of those columns (in order of first
appearance).  A value that is NaN or infinite (a diverged rollout) is left out of every
statistic and counted in ``n_nan``; a group left with no finite value gives NaN statistics
with ``n = 0``.
"""

from __future__ import annotations

import itertools
import math
import warnings
from typing import Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
from scipy import stats as scipy_stats

from mjxswarm.analysis.table import Table, concat, group_by

Columns = Union[None, str, Sequence[str]]
Value = Union[str, float]  # a value of a text or numeric column

CORRECTIONS = ('bonferroni', 'holm', 'bh', 'none')
ALTERNATIVES = ('two-sided', 'less', 'greater')
CORRELATIONS = ('spearman', 'pearson', 'kendall')
FAMILIES = ('by', 'all')
MANNWHITNEY_METHODS = ('auto', 'exact', 'asymptotic')


# ----------------------------------------------------------------------------- arguments


def _names(by: Columns) -> List[str]:
  if by is None:
    return []
  if isinstance(by, str):
    return [by]
  return [str(b) for b in by]


def _require(table: Table, names: Sequence[str], where: str) -> None:
  for name in names:
    if name not in table:
      raise ValueError(f'{where}: table has no column {name!r}; columns: {", ".join(table) or "(none)"}')


def _numeric(table: Table, name: str, where: str) -> np.ndarray:
  col = table[name]
  if not (np.issubdtype(col.dtype, np.number) or col.dtype == bool):
    raise ValueError(f'{where}: column {name!r} holds {col.dtype} values; a statistic needs a numeric column')
  return col.astype(np.float64)


def _choice(where: str, arg: str, value, allowed: Sequence[str]) -> None:
  if value not in allowed:
    raise ValueError(f'{where}: {arg}={value!r}; allowed: {", ".join(map(repr, allowed))}')


def _check_alpha(where: str, alpha: float) -> None:
  if not (isinstance(alpha, (int, float)) and 0.0 < alpha < 1.0):
    raise ValueError(f'{where}: alpha={alpha!r}; alpha is a number in (0, 1)')


def _distinct(where: str, **columns) -> None:
  """Raises if one column is named in two roles (a value grouped by itself)."""
  seen: Dict[str, str] = {}
  for role, names in columns.items():
    for n in _names(names):
      if n in seen:
        raise ValueError(f'{where}: column {n!r} is both {seen[n]} and {role}')
      seen[n] = role


def _test_arguments(
  where: str,
  table: Table,
  value: str,
  by: Columns,
  roles: Dict[str, str],
  correction: str,
  alternative: str,
  alpha: float,
  method: Optional[str] = None,
) -> List[str]:
  """Checks the arguments a family of tests shares (columns present and in one role each, a
  numeric ``value``, ``correction``, ``alternative``, ``alpha`` and scipy's Mann–Whitney
  ``method`` where given) and returns ``by`` as a list of names.  ``roles`` maps each other
  role (group, pair, condition) to its column."""
  by = _names(by)
  _require(table, [value, *roles.values()] + by, where)
  _distinct(where, value=value, **roles, by=by)
  _numeric(table, value, where)
  _choice(where, 'correction', correction, CORRECTIONS)
  _choice(where, 'alternative', alternative, ALTERNATIVES)
  if method is not None:
    _choice(where, 'method', method, MANNWHITNEY_METHODS)
  _check_alpha(where, alpha)
  return by


# ----------------------------------------------------------------------------- building tables


def _groups(table: Table, by: List[str]) -> Iterator[Tuple[Tuple, Table]]:
  if by:
    yield from group_by(table, by)
  else:
    yield (), table


def _finite(x: np.ndarray) -> Tuple[np.ndarray, int]:
  keep = np.isfinite(x)
  return x[keep], int(np.count_nonzero(~keep))


def _build(records: List[Dict], columns: List[str], where: str) -> Table:
  """A table from row dicts, with ``columns`` in order (and empty columns when no rows)."""
  if len(set(columns)) != len(columns):
    dup = sorted({c for c in columns if columns.count(c) > 1})
    raise ValueError(f'{where}: grouping column(s) {dup} collide with result columns; rename them')
  out = {}
  for c in columns:
    vals = [r[c] for r in records]
    out[c] = np.asarray(vals) if vals else np.zeros(0)
  return out


def _order(col: np.ndarray) -> List:
  """Distinct values of ``col`` in order of first appearance."""
  return list(dict.fromkeys(v.item() if isinstance(v, np.generic) else v for v in col))


def _median(x: np.ndarray) -> float:
  return float(np.median(x)) if len(x) else math.nan


def _quiet(fn, *args, **kwargs):
  """A scipy call whose degenerate cases (constant or tied input) return NaN, without the
  warnings that come with them: NaN in the result already says so."""
  with warnings.catch_warnings():
    warnings.simplefilter('ignore')
    return fn(*args, **kwargs)


# ----------------------------------------------------------------------------- p-values


def adjust(p: Sequence[float], correction: str = 'bonferroni') -> np.ndarray:
  """p-values corrected for the family ``p`` (NaN entries are not tests: they stay NaN and do
  not count towards the family size m).  'bonferroni': min(1, m·p); 'holm': step-down
  Holm–Bonferroni; 'bh': Benjamini–Hochberg false-discovery rate (scipy); 'none': as given."""
  _choice('adjust', 'correction', correction, CORRECTIONS)
  p = np.asarray(p, np.float64)
  out = np.full(p.shape, np.nan)
  ok = np.isfinite(p)
  q = p[ok]
  m = len(q)
  if m == 0 or correction == 'none':
    out[ok] = q
    return out
  if correction == 'bonferroni':
    out[ok] = np.minimum(1.0, q * m)
  elif correction == 'holm':
    order = np.argsort(q, kind='stable')
    stepped = np.maximum.accumulate(np.minimum(1.0, q[order] * (m - np.arange(m))))
    adj = np.empty(m)
    adj[order] = stepped
    out[ok] = adj
  else:
    out[ok] = scipy_stats.false_discovery_control(q, method='bh')
  return out


def _corrected(family: List[Dict], correction: str, alpha: float) -> List[Dict]:
  """The records of one family of tests with p_adj (``correction`` of their 'p' over the
  family) and significant (p_adj < alpha) added."""
  for rec, q in zip(family, adjust([r['p'] for r in family], correction)):
    rec.update(p_adj=q, significant=bool(q < alpha))
  return family


def stars(p: float, levels: Sequence[float] = (0.001, 0.01, 0.05)) -> str:
  """Significance marks for figures: '***' p < 0.001, '**' p < 0.01, '*' p < 0.05, else
  'ns'; 'n/a' where no test was possible (NaN)."""
  p = float(p)
  if not math.isfinite(p):
    return 'n/a'
  for i, level in enumerate(sorted(levels)):
    if p < level:
      return '*' * (len(levels) - i)
  return 'ns'


def _mannwhitney(x: np.ndarray, y: np.ndarray, alternative: str, method: str) -> Dict[str, float]:
  """U of ``x`` against ``y`` (scipy), its p-value and the effect sizes A12 = U/(n_x n_y)
  (the probability that a value of x exceeds one of y, ties counted half; Vargha & Delaney)
  and rank-biserial r = 2·A12 − 1."""
  if len(x) == 0 or len(y) == 0:
    return {'U': math.nan, 'p': math.nan, 'A12': math.nan, 'r': math.nan}
  res = _quiet(scipy_stats.mannwhitneyu, x, y, alternative=alternative, method=method)
  u = float(res.statistic)
  a12 = u / (len(x) * len(y))
  return {'U': u, 'p': float(res.pvalue), 'A12': a12, 'r': 2.0 * a12 - 1.0}


# ----------------------------------------------------------------------------- summaries


def describe(table: Table, value: str, by: Columns = None) -> Table:
  """Per ``by`` group: n (finite values), n_nan (non-finite values left out), median, q1, q3
  (numpy's linear-interpolation quartiles), mean, sd (sample, ddof=1; NaN below 2 values),
  min, max of column ``value``."""
  where = 'describe'
  by = _names(by)
  _require(table, [value] + by, where)
  _distinct(where, value=value, by=by)
  _numeric(table, value, where)
  records = []
  for key, sub in _groups(table, by):
    x, n_nan = _finite(_numeric(sub, value, where))
    n = len(x)
    rec = dict(zip(by, key))
    rec.update(variable=value, n=n, n_nan=n_nan)
    if n:
      q1, med, q3 = np.percentile(x, [25, 50, 75])
      rec.update(median=med, q1=q1, q3=q3, mean=x.mean(), sd=x.std(ddof=1) if n > 1 else math.nan)
      rec.update(min=x.min(), max=x.max())
    else:
      rec.update({k: math.nan for k in ('median', 'q1', 'q3', 'mean', 'sd', 'min', 'max')})
    records.append(rec)
  cols = ['variable'] + by + ['n', 'n_nan', 'median', 'q1', 'q3', 'mean', 'sd', 'min', 'max']
  return _build(records, cols, where)


def kruskal_wallis(table: Table, value: str, group: str, by: Columns = None) -> Table:
  """Kruskal–Wallis H test (scipy, tie-corrected) of ``value`` across the groups of column
  ``group``, one row per ``by`` group: k (groups with at least one finite value; groups with
  none are left out of the test), n (finite values), n_nan, H, df = k − 1, p.  Fewer than two
  groups, or all values tied, give NaN H and p."""
  where = 'kruskal_wallis'
  by = _names(by)
  _require(table, [value, group] + by, where)
  _distinct(where, value=value, group=group, by=by)
  _numeric(table, value, where)
  records = []
  for key, sub in _groups(table, by):
    samples, n_nan = [], 0
    for _, g in group_by(sub, [group]):
      x, bad = _finite(_numeric(g, value, where))
      n_nan += bad
      if len(x):
        samples.append(x)
    k = len(samples)
    h = p = math.nan
    if k >= 2:
      res = _quiet(scipy_stats.kruskal, *samples)
      h, p = float(res.statistic), float(res.pvalue)
    rec = dict(zip(by, key))
    rec.update(variable=value, k=k, n=int(sum(len(s) for s in samples)), n_nan=n_nan, H=h, df=max(k - 1, 0), p=p)
    records.append(rec)
  return _build(records, ['variable'] + by + ['k', 'n', 'n_nan', 'H', 'df', 'p'], where)


def pairwise_mannwhitney(
  table: Table,
  value: str,
  group: str,
  by: Columns = None,
  correction: str = 'bonferroni',
  alternative: str = 'two-sided',
  alpha: float = 0.05,
  method: str = 'auto',
) -> Table:
  """Mann–Whitney U (scipy) of every pair (a, b) of groups of column ``group`` (in order of
  first appearance), within each ``by`` group: n_a, n_b, median_a, median_b, U (of a),
  p, p_adj (``correction`` over the pairs of one ``by`` group), significant (p_adj < alpha),
  A12 (P(a > b) + P(a = b)/2) and rank-biserial r = 2·A12 − 1.  ``alternative`` 'greater'
  tests a > b.  ``method`` is scipy's ('auto': exact for small samples without ties)."""
  where = 'pairwise_mannwhitney'
  by = _test_arguments(where, table, value, by, dict(group=group), correction, alternative, alpha, method)
  order = _order(table[group])
  records = []
  for key, sub in _groups(table, by):
    samples = {g[0]: _finite(_numeric(s, value, where))[0] for g, s in group_by(sub, [group])}
    names = [g for g in order if g in samples]
    family = []
    for a, b in itertools.combinations(names, 2):
      x, y = samples[a], samples[b]
      rec = dict(zip(by, key))
      rec.update(variable=value, a=a, b=b, n_a=len(x), n_b=len(y), median_a=_median(x), median_b=_median(y))
      rec.update(_mannwhitney(x, y, alternative, method))
      family.append(rec)
    records += _corrected(family, correction, alpha)
  cols = (
    ['variable'] + by + ['a', 'b', 'n_a', 'n_b', 'median_a', 'median_b', 'U', 'p', 'p_adj', 'significant', 'A12', 'r']
  )
  return _build(records, cols, where)


def pairwise_paired(
  table: Table,
  value: str,
  group: str,
  pair: str = 'evaluation',
  by: Columns = None,
  correction: str = 'bonferroni',
  alternative: str = 'two-sided',
  alpha: float = 0.05,
) -> Table:
  """Paired tests of every pair (a, b) of groups of column ``group`` whose rows are matched by
  column ``pair``: a re-evaluation puts every controller on the same placements (common random
  numbers), so controller a's and b's scores on placement k form a pair.  Per pair of groups:
  n (matched pairs with both values finite), wins (a > b), losses, ties, median_diff (a − b),
  the sign test's p (scipy ``binomtest`` of wins among the untied pairs), the Wilcoxon
  signed-rank test's p (scipy; NaN with fewer than one untied pair), p_adj (``correction`` of
  the Wilcoxon p over the pairs of one ``by`` group) and significant.  ``alternative``
  'greater' tests a > b.  A ``pair`` value given twice in one group is refused."""
  where = 'pairwise_paired'
  by = _test_arguments(where, table, value, by, dict(group=group, pair=pair), correction, alternative, alpha)
  order = _order(table[group])
  records = []
  for key, sub in _groups(table, by):
    series = {}
    for g, s in group_by(sub, [group]):
      keys = [k.item() if isinstance(k, np.generic) else k for k in s[pair]]
      if len(set(keys)) != len(keys):
        raise ValueError(
          f'{where}: {group}={g[0]!r} has a {pair} value more than once; pair must identify a row per group'
        )
      series[g[0]] = dict(zip(keys, _numeric(s, value, where)))
    names = [g for g in order if g in series]
    family = []
    for a, b in itertools.combinations(names, 2):
      common = [k for k in series[a] if k in series[b]]
      x = np.asarray([series[a][k] for k in common], float)
      y = np.asarray([series[b][k] for k in common], float)
      ok = np.isfinite(x) & np.isfinite(y)
      d = x[ok] - y[ok]
      wins, losses = int(np.sum(d > 0)), int(np.sum(d < 0))
      rec = dict(zip(by, key))
      rec.update(variable=value, a=a, b=b, n=int(ok.sum()), wins=wins, losses=losses, ties=int(np.sum(d == 0)))
      rec['median_diff'] = _median(d)
      untied = wins + losses
      rec['p_sign'] = (
        float(scipy_stats.binomtest(wins, untied, 0.5, alternative=alternative).pvalue) if untied else float('nan')
      )
      rec['p'] = float(_quiet(scipy_stats.wilcoxon, d, alternative=alternative).pvalue) if untied else float('nan')
      family.append(rec)
    records += _corrected(family, correction, alpha)
  cols = (
    ['variable'] + by + ['a', 'b', 'n', 'wins', 'losses', 'ties', 'median_diff', 'p_sign', 'p', 'p_adj', 'significant']
  )
  return _build(records, cols, where)


def _same(col: np.ndarray, reference: Value, where: str) -> np.ndarray:
  """Rows of ``col`` equal to ``reference``, read as the column's type (so a condition
  written as '0.45' matches a numeric column read back from CSV)."""
  if np.issubdtype(col.dtype, np.number):
    try:
      ref = float(reference)
    except (TypeError, ValueError):
      raise ValueError(f'{where}: reference={reference!r} is not a number; the condition column is numeric') from None
    return col == ref
  return col == str(reference)


def versus_reference(
  table: Table,
  value: str,
  by: Columns,
  condition: str,
  reference: Value,
  correction: str = 'bonferroni',
  alternative: str = 'two-sided',
  alpha: float = 0.05,
  family: str = 'by',
  method: str = 'auto',
) -> Table:
  """For every ``by`` group (e.g. each controller) and every value of column ``condition``
  other than ``reference``: Mann–Whitney U (scipy) of the condition's values against the
  same group's reference values.  Columns: condition, reference, n, n_ref, median,
  median_ref, U, p, p_adj, significant (p_adj < alpha), direction ('higher'/'lower' when
  A12 is above/below 1/2, 'equal' at 1/2, 'n/a' without data), A12 (P(condition >
  reference), ties half) and r.  ``family`` is what one correction covers: 'by' (the
  conditions of one group against its reference, the default) or 'all' (every comparison
  in the table).  Ch3 Table 3.3 counts uncorrected tests (p < 0.05): ``correction='none'``.
  A group without reference rows gives NaN statistics with n_ref = 0."""
  where = 'versus_reference'
  _choice(where, 'family', family, FAMILIES)
  by = _test_arguments(where, table, value, by, dict(condition=condition), correction, alternative, alpha, method)
  is_ref = _same(table[condition], reference, where)
  if not is_ref.any():
    raise ValueError(
      f'{where}: reference={reference!r} is not a value of column {condition!r}; '
      f'values: {", ".join(map(str, _order(table[condition])))}'
    )
  ref_value = table[condition][is_ref][0]
  ref_value = ref_value.item() if isinstance(ref_value, np.generic) else ref_value
  order = [c for c in _order(table[condition]) if c != ref_value]
  families: List[List[Dict]] = []
  for key, sub in _groups(table, by):
    ref = _finite(_numeric(sub, value, where)[_same(sub[condition], reference, where)])[0]
    samples = {g[0]: _finite(_numeric(s, value, where))[0] for g, s in group_by(sub, [condition])}
    fam = []
    for c in order:
      if c not in samples:
        continue
      x = samples[c]
      rec = dict(zip(by, key))
      rec.update(variable=value, condition=c, reference=ref_value, n=len(x), n_ref=len(ref))
      rec.update(median=_median(x), median_ref=_median(ref))
      rec.update(_mannwhitney(x, ref, alternative, method))
      a12 = rec['A12']
      rec['direction'] = 'n/a' if math.isnan(a12) else 'higher' if a12 > 0.5 else 'lower' if a12 < 0.5 else 'equal'
      fam.append(rec)
    families.append(fam)
  if family == 'all':
    families = [[r for fam in families for r in fam]]
  records = [rec for fam in families for rec in _corrected(fam, correction, alpha)]
  cols = ['variable'] + by + ['condition', 'reference', 'n', 'n_ref', 'median', 'median_ref', 'U', 'p', 'p_adj']
  cols += ['significant', 'direction', 'A12', 'r']
  return _build(records, cols, where)


def _truth(col: np.ndarray) -> np.ndarray:
  """A boolean column, also as read back from CSV (text 'True'/'False' or numbers 1/0)."""
  if col.dtype == bool:
    return col
  if np.issubdtype(col.dtype, np.number):
    return col != 0
  low = np.char.lower(col.astype(str))
  bad = sorted(set(low.tolist()) - {'true', 'false'})
  if bad:
    raise ValueError(f'count_significant: column significant holds {bad}; expected True/False')
  return low == 'true'


def count_significant(result: Table, by: Columns = None) -> Table:
  """Per condition of a ``versus_reference`` result (and per ``by`` group of it, e.g. the
  evolution trial of Ch3 Table 3.3): compared (comparisons with a p-value), significant,
  higher and lower (significant ones whose condition is above/below the reference).
  Table 3.3's entries are the ``lower`` counts, per trial and in total: group the comparison
  by ``['trial', 'controller']`` so the result carries the trial, then count with
  ``by='trial'`` (rows) and without (the Total row)."""
  where = 'count_significant'
  by = _names(by)
  _require(result, ['condition', 'p', 'significant', 'direction'] + by, where)
  keys = (['variable'] if 'variable' in result and 'variable' not in by else []) + by + ['condition']
  keys += ['reference'] if 'reference' in result else []
  records = []
  for key, sub in group_by(result, keys):
    sig = _truth(sub['significant'])
    tested = np.isfinite(_numeric(sub, 'p', where))
    direction = sub['direction'].astype(str)
    rec = dict(zip(keys, key))
    rec.update(
      compared=int(tested.sum()),
      significant=int((sig & tested).sum()),
      higher=int((sig & tested & (direction == 'higher')).sum()),
      lower=int((sig & tested & (direction == 'lower')).sum()),
    )
    records.append(rec)
  return _build(records, keys + ['compared', 'significant', 'higher', 'lower'], where)


def correlation(table: Table, x: str, y: str, by: Columns = None, method: str = 'spearman') -> Table:
  """Correlation of columns ``x`` and ``y`` (scipy's Spearman ρ, Pearson r or Kendall τ)
  per ``by`` group: n (rows where both are finite), n_nan (rows left out), r, p.  Fewer
  than 2 rows or a constant column give NaN (Ch6 Fig 6.8: a measurement factor against a
  score, per controller)."""
  where = 'correlation'
  by = _names(by)
  _require(table, [x, y] + by, where)
  _distinct(where, x=x, by=by)
  _distinct(where, y=y, by=by)
  _choice(where, 'method', method, CORRELATIONS)
  _numeric(table, x, where)
  _numeric(table, y, where)
  fn = {'spearman': scipy_stats.spearmanr, 'pearson': scipy_stats.pearsonr, 'kendall': scipy_stats.kendalltau}[method]
  records = []
  for key, sub in _groups(table, by):
    a, b = _numeric(sub, x, where), _numeric(sub, y, where)
    keep = np.isfinite(a) & np.isfinite(b)
    n = int(keep.sum())
    r = p = math.nan
    if n >= 2:
      res = _quiet(fn, a[keep], b[keep])
      r, p = float(res.statistic), float(res.pvalue)
    rec = dict(zip(by, key))
    rec.update(x=x, y=y, method=method, n=n, n_nan=int((~keep).sum()), r=r, p=p)
    records.append(rec)
  return _build(records, by + ['x', 'y', 'method', 'n', 'n_nan', 'r', 'p'], where)


def correlations(table: Table, xs: Sequence[str], y: str, by: Columns = None, method: str = 'spearman') -> Table:
  """:func:`correlation` of each column of ``xs`` with ``y``, stacked into one table (a row
  per ``by`` group and column; ``x`` names the column): Ch6 Fig 6.8 is its box plot of ``r``
  grouped by ``x``."""
  if isinstance(xs, str) or not len(xs):
    raise ValueError(f'correlations xs={xs!r}; give a sequence of one or more column names')
  return concat([correlation(table, x, y, by=by, method=method) for x in xs])


def compare(
  table: Table,
  value: str,
  group: str,
  by: Columns = None,
  reference: Optional[Value] = None,
  correction: str = 'bonferroni',
  alpha: float = 0.05,
  alternative: str = 'two-sided',
) -> Dict[str, Table]:
  """The comparison of ``value`` across the groups of ``group`` (within each ``by`` group):
  {'describe', 'kruskal', 'pairwise'} and, when ``reference`` names a group,
  {'versus_reference', 'count'} (each group against the reference, per ``by`` group, and
  how many ``by`` groups differ per group)."""
  by = _names(by)
  out = {
    'describe': describe(table, value, by + [group]),
    'kruskal': kruskal_wallis(table, value, group, by),
    'pairwise': pairwise_mannwhitney(
      table, value, group, by, correction=correction, alternative=alternative, alpha=alpha
    ),
  }
  if reference is not None:
    vr = versus_reference(
      table, value, by, group, reference, correction=correction, alternative=alternative, alpha=alpha
    )
    out['versus_reference'] = vr
    out['count'] = count_significant(vr)
  return out
