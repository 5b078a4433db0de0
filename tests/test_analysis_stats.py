"""mjxswarm.analysis.stats: every statistic equals scipy's (or numpy's) on the finite values
of each group, hand-computed small cases, p-value corrections by hand, non-finite values
counted and left out, the Ch3 Table 3.3 counts on a constructed table, markdown output,
argument errors and a CSV round trip."""

import itertools
import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from mjxswarm.analysis import stats, table
from mjxswarm.analysis.table import make_table, where


def _evaluations(seed=0, controllers=('c0', 'c1'), conditions=('I', 'II', 'III'), per=12):
  """A re-evaluation-like table: ``per`` evaluations of each controller in each condition,
  scores rounded to 1 decimal so that ties occur."""
  rng = np.random.default_rng(seed)
  rows = [(c, k, e) for c in controllers for k in conditions for e in range(per)]
  shift = {k: i for i, k in enumerate(conditions)}
  total = np.round([rng.normal(shift[k] * 0.6, 1.0) for _, k, _ in rows], 1)
  return table.make_table(
    {
      'controller': [r[0] for r in rows],
      'condition': [r[1] for r in rows],
      'evaluation': [float(r[2]) for r in rows],
      'total': total,
      'factor': rng.normal(size=len(rows)) + 0.5 * total,
    }
  )


def _finite(t, **equal):
  x = table.where(t, **equal)['total']
  return x[np.isfinite(x)]


def test_describe_equals_numpy_and_counts_non_finite():
  t = _evaluations()
  t['total'][[0, 3]] = [np.nan, np.inf]
  t['total'][t['condition'] == 'III'] = np.where(t['controller'][t['condition'] == 'III'] == 'c1', np.nan, 1.0)
  d = stats.describe(t, 'total', ['controller', 'condition'])
  assert len(d['n']) == 6 and set(d['variable']) == {'total'}
  for i in range(6):
    rows = table.where(t, controller=d['controller'][i], condition=d['condition'][i])['total']
    x = rows[np.isfinite(rows)]
    assert d['n'][i] == len(x) and d['n_nan'][i] == len(rows) - len(x)
    if len(x) == 0:  # c1 in III: every value NaN
      assert (d['controller'][i], d['condition'][i]) == ('c1', 'III')
      assert all(np.isnan(d[k][i]) for k in ('median', 'q1', 'q3', 'mean', 'sd', 'min', 'max'))
      continue
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    np.testing.assert_allclose(
      [d[k][i] for k in ('median', 'q1', 'q3', 'mean', 'sd', 'min', 'max')],
      [med, q1, q3, x.mean(), x.std(ddof=1), x.min(), x.max()],
    )
  first = table.where(d, controller='c0', condition='I')
  assert first['n'][0] == 10 and first['n_nan'][0] == 2
  whole = stats.describe(t, 'total')
  assert whole['n'][0] + whole['n_nan'][0] == table.rows(t)


def test_kruskal_equals_scipy_and_a_hand_case():
  t = _evaluations()
  t['total'][5] = np.nan
  k = stats.kruskal_wallis(t, 'total', 'condition', by='controller')
  assert list(k['controller']) == ['c0', 'c1']
  for i, c in enumerate(k['controller']):
    samples = [_finite(t, controller=c, condition=g) for g in ('I', 'II', 'III')]
    ref = scipy_stats.kruskal(*samples)
    np.testing.assert_allclose([k['H'][i], k['p'][i]], [ref.statistic, ref.pvalue])
    assert k['df'][i] == 2 and k['k'][i] == 3 and k['n'][i] == sum(map(len, samples))
  assert k['n_nan'][0] == 1 and k['n_nan'][1] == 0
  # ranks 1..3 and 4..6, no ties: H = 12/(6·7)·(6²/3 + 15²/3) − 3·7 = 27/7, df 1
  hand = table.make_table({'g': ['a'] * 3 + ['b'] * 3, 'v': [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]})
  h = stats.kruskal_wallis(hand, 'v', 'g')
  np.testing.assert_allclose([h['H'][0], h['p'][0]], [27 / 7, scipy_stats.chi2.sf(27 / 7, 1)])
  assert h['df'][0] == 1 and h['n'][0] == 6


def test_kruskal_with_too_few_groups_is_nan_not_an_error():
  t = table.make_table({'g': ['a', 'a', 'b', 'b'], 'v': [1.0, 2.0, np.nan, np.nan]})
  k = stats.kruskal_wallis(t, 'v', 'g')
  assert k['k'][0] == 1 and k['n'][0] == 2 and k['n_nan'][0] == 2
  assert np.isnan(k['H'][0]) and np.isnan(k['p'][0])


def test_pairwise_equals_scipy_with_effect_sizes_by_definition():
  t = _evaluations()
  t['total'][2] = np.nan
  pw = stats.pairwise_mannwhitney(t, 'total', 'condition', by='controller')
  assert table.rows(pw) == 2 * 3
  for i in range(table.rows(pw)):
    x = _finite(t, controller=pw['controller'][i], condition=pw['a'][i])
    y = _finite(t, controller=pw['controller'][i], condition=pw['b'][i])
    ref = scipy_stats.mannwhitneyu(x, y, alternative='two-sided')
    np.testing.assert_allclose([pw['U'][i], pw['p'][i]], [ref.statistic, ref.pvalue])
    assert (pw['n_a'][i], pw['n_b'][i]) == (len(x), len(y))
    np.testing.assert_allclose([pw['median_a'][i], pw['median_b'][i]], [np.median(x), np.median(y)])
    # A12: the probability that a value of a beats one of b, ties counted half
    a12 = np.mean([(u > v) + 0.5 * (u == v) for u, v in itertools.product(x, y)])
    np.testing.assert_allclose([pw['A12'][i], pw['r'][i]], [a12, 2 * a12 - 1])
  for c in ('c0', 'c1'):  # Bonferroni over the 3 pairs of one controller
    rows = table.where(pw, controller=c)
    np.testing.assert_allclose(rows['p_adj'], np.minimum(1.0, 3 * rows['p']))
    assert list(rows['significant']) == list(rows['p_adj'] < 0.05)
  assert list(zip(pw['a'][:3], pw['b'][:3])) == [('I', 'II'), ('I', 'III'), ('II', 'III')]


def test_mann_whitney_hand_case_and_one_sided():
  t = table.make_table({'g': ['a'] * 3 + ['b'] * 3, 'v': [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]})
  pw = stats.pairwise_mannwhitney(t, 'v', 'g', correction='none')
  assert pw['U'][0] == 0 and pw['A12'][0] == 0 and pw['r'][0] == -1
  np.testing.assert_allclose(pw['p'][0], 0.1)  # exact: 2 of the C(6,3) = 20 orderings
  assert pw['p_adj'][0] == pw['p'][0] and not pw['significant'][0]
  less = stats.pairwise_mannwhitney(t, 'v', 'g', alternative='less', correction='none')
  np.testing.assert_allclose(less['p'][0], 0.05)
  swapped = stats.pairwise_mannwhitney(table.select(t, np.array([3, 4, 5, 0, 1, 2])), 'v', 'g')
  assert (swapped['a'][0], swapped['U'][0], swapped['A12'][0], swapped['r'][0]) == ('b', 9, 1, 1)


def test_adjustments_by_hand():
  p = [0.01, 0.04, 0.03, 0.005]
  np.testing.assert_allclose(stats.adjust(p, 'bonferroni'), [0.04, 0.16, 0.12, 0.02])
  # Holm: sorted 0.005·4, 0.01·3, 0.03·2, 0.04·1 -> 0.02, 0.03, 0.06, max(0.06, 0.04)
  np.testing.assert_allclose(stats.adjust(p, 'holm'), [0.03, 0.06, 0.06, 0.02])
  np.testing.assert_allclose(stats.adjust([0.3, 0.6], 'bonferroni'), [0.6, 1.0])  # capped at 1
  np.testing.assert_allclose(stats.adjust([0.3, 0.6], 'holm'), [0.6, 0.6])
  np.testing.assert_allclose(stats.adjust(p, 'none'), p)
  np.testing.assert_allclose(stats.adjust(p, 'bh'), scipy_stats.false_discovery_control(p))
  out = stats.adjust([0.01, np.nan, 0.02], 'bonferroni')  # NaN is no test: m = 2
  np.testing.assert_allclose(out, [0.02, np.nan, 0.04])
  t = _evaluations()
  holm = stats.pairwise_mannwhitney(t, 'total', 'condition', by='controller', correction='holm')
  for c in ('c0', 'c1'):
    rows = table.where(holm, controller=c)
    np.testing.assert_allclose(rows['p_adj'], stats.adjust(rows['p'], 'holm'))


def _sensor_table():
  """Five controllers (trials 1, 1, 2, 2, 3) in conditions I (reference), II, III: c2 scores
  far lower in II, c4 far higher in III, every other condition repeats the reference."""
  rng = np.random.default_rng(3)
  cols = {'trial': [], 'controller': [], 'condition': [], 'total': []}
  for i, trial in enumerate([1, 1, 2, 2, 3]):
    ref = rng.normal(10.0, 1.0, 10)
    for cond in ('I', 'II', 'III'):
      x = ref - 20.0 if (i, cond) == (2, 'II') else ref + 20.0 if (i, cond) == (4, 'III') else ref
      cols['trial'] += [float(trial)] * 10
      cols['controller'] += [f'c{i}'] * 10
      cols['condition'] += [cond] * 10
      cols['total'] += list(x)
  return table.make_table(cols)


def test_versus_reference_counts_the_controller_that_differs():
  t = _sensor_table()
  vr = stats.versus_reference(t, 'total', 'controller', 'condition', 'I')
  assert table.rows(vr) == 5 * 2 and set(vr['reference']) == {'I'} and set(vr['condition']) == {'II', 'III'}
  for i in range(table.rows(vr)):
    x = _finite(t, controller=vr['controller'][i], condition=vr['condition'][i])
    ref = _finite(t, controller=vr['controller'][i], condition='I')
    res = scipy_stats.mannwhitneyu(x, ref)
    np.testing.assert_allclose([vr['U'][i], vr['p'][i]], [res.statistic, res.pvalue])
  for c in ['c0', 'c1', 'c2', 'c3', 'c4']:  # Bonferroni over each controller's 2 comparisons
    rows = table.where(vr, controller=c)
    np.testing.assert_allclose(rows['p_adj'], np.minimum(1.0, 2 * rows['p']))
  low = table.where(vr, controller='c2', condition='II')
  high = table.where(vr, controller='c4', condition='III')
  assert low['significant'][0] and low['direction'][0] == 'lower' and low['A12'][0] == 0
  assert high['significant'][0] and high['direction'][0] == 'higher' and high['A12'][0] == 1
  assert vr['significant'].sum() == 2
  n = stats.count_significant(vr)
  assert list(n['condition']) == ['II', 'III']
  assert list(n['compared']) == [5, 5] and list(n['significant']) == [1, 1]
  assert list(n['lower']) == [1, 0] and list(n['higher']) == [0, 1]
  # per evolution trial, as the rows of Table 3.3 (trial is carried as an extra grouping column)
  per = stats.count_significant(stats.versus_reference(t, 'total', ['trial', 'controller'], 'condition', 'I'), 'trial')
  lower = {(tr, c): v for tr, c, v in zip(per['trial'], per['condition'], per['lower'])}
  assert lower == {(1, 'II'): 0, (1, 'III'): 0, (2, 'II'): 1, (2, 'III'): 0, (3, 'II'): 0, (3, 'III'): 0}
  # one family over all 10 comparisons: the separated samples stay significant
  every = stats.versus_reference(t, 'total', 'controller', 'condition', 'I', family='all', correction='holm')
  np.testing.assert_allclose(every['p_adj'], stats.adjust(every['p'], 'holm'))
  assert every['significant'].sum() == 2


def test_versus_reference_without_reference_rows_and_numeric_conditions():
  t = _sensor_table()
  keep = ~((t['controller'] == 'c1') & (t['condition'] == 'I'))
  vr = stats.versus_reference(table.select(t, keep), 'total', 'controller', 'condition', 'I')
  c1 = table.where(vr, controller='c1')
  assert list(c1['n_ref']) == [0, 0] and np.isnan(c1['p']).all() and set(c1['direction']) == {'n/a'}
  assert not c1['significant'].any()
  assert list(stats.count_significant(vr)['compared']) == [4, 4]
  steps = table.make_table({'step': [0.3] * 5 + [0.45] * 5, 'total': [5.0, 6, 7, 8, 9, 0, 1, 2, 3, 4]})
  s = stats.versus_reference(steps, 'total', None, 'step', '0.3')  # as typed on a command line
  assert s['condition'][0] == 0.45 and s['reference'][0] == 0.3 and s['direction'][0] == 'lower'
  with pytest.raises(ValueError, match=r"reference='V'.*values: I, II, III"):
    stats.versus_reference(t, 'total', 'controller', 'condition', 'V')


def test_correlation_equals_scipy_per_group():
  t = _evaluations()
  t['factor'][[1, 40]] = np.nan
  t['total'][2] = -np.inf
  for method, fn in [
    ('spearman', scipy_stats.spearmanr),
    ('pearson', scipy_stats.pearsonr),
    ('kendall', scipy_stats.kendalltau),
  ]:
    r = stats.correlation(t, 'factor', 'total', by='controller', method=method)
    assert list(r['controller']) == ['c0', 'c1'] and set(r['method']) == {method}
    for i, c in enumerate(r['controller']):
      sub = table.where(t, controller=c)
      keep = np.isfinite(sub['factor']) & np.isfinite(sub['total'])
      ref = fn(sub['factor'][keep], sub['total'][keep])
      np.testing.assert_allclose([r['r'][i], r['p'][i]], [ref.statistic, ref.pvalue])
      assert r['n'][i] == keep.sum() and r['n_nan'][i] == (~keep).sum()
    assert list(r['n_nan']) == [2, 1]
  const = table.make_table({'x': [1.0, 1.0, 1.0], 'y': [1.0, 2.0, 3.0]})
  assert np.isnan(stats.correlation(const, 'x', 'y')['r'][0])
  one = stats.correlation(table.make_table({'x': [1.0, np.nan], 'y': [2.0, 3.0]}), 'x', 'y')
  assert one['n'][0] == 1 and np.isnan(one['p'][0])


def test_compare_bundles_the_same_results():
  t = _sensor_table()
  out = stats.compare(t, 'total', 'condition', by='controller')
  assert list(out) == ['describe', 'kruskal', 'pairwise']
  out = stats.compare(t, 'total', 'condition', by='controller', reference='I', correction='holm')
  assert list(out) == ['describe', 'kruskal', 'pairwise', 'versus_reference', 'count']
  assert table.rows(out['describe']) == 15 and table.rows(out['kruskal']) == 5 and table.rows(out['pairwise']) == 15
  vr = stats.versus_reference(t, 'total', 'controller', 'condition', 'I', correction='holm')
  np.testing.assert_array_equal(out['versus_reference']['p_adj'], vr['p_adj'])
  assert list(out['count']['significant']) == [1, 1]


def test_markdown_has_a_header_and_one_line_per_row():
  t = _sensor_table()
  vr = stats.versus_reference(t, 'total', 'controller', 'condition', 'I')
  md = table.markdown(vr)
  lines = md.strip().split('\n')
  assert len(lines) == 2 + table.rows(vr)
  assert lines[0] == '| ' + ' | '.join(vr) + ' |' and set(lines[1]) <= set('|-')
  assert all(line.count('|') == len(vr) + 1 for line in lines)
  some = table.markdown(vr, ['controller', 'p', 'significant'], digits=2).strip().split('\n')
  assert some[0] == '| controller | p | significant |'
  assert some[2] == '| c0 | 1 | no |'  # c0's condition II repeats its reference: U = n²/2, p = 1
  c2 = [line for line in some[2:] if line.startswith('| c2 ')]
  assert c2[0].endswith('| yes |') and c2[1].endswith('| no |')
  tiny = table.make_table(
    {'p': [1e-9, 0.0123456, 1.08e-5, np.nan], 'n': [3.0, 4.0, 5.0, 6.0], 'H': [1.23456, 2.0, 3.0, 0.00002]}
  )
  assert table.markdown(tiny).strip().split('\n')[2:] == [
    '| <1e-6 | 3 | 1.235 |',
    '| 0.0123 | 4 | 2.000 |',
    '| 1.08e-5 | 5 | 3.000 |',
    '| n/a | 6 | 2e-5 |',
  ]


def test_stars():
  assert [stats.stars(p) for p in (0.0001, 0.005, 0.02, 0.05, 0.5, math.nan)] == ['***', '**', '*', 'ns', 'ns', 'n/a']


def test_errors_name_the_bad_column_or_choice():
  t = _evaluations()
  with pytest.raises(ValueError, match=r"no column 'score'.*controller, condition, evaluation, total, factor"):
    stats.describe(t, 'score', 'controller')
  with pytest.raises(ValueError, match="no column 'ctrl'"):
    stats.kruskal_wallis(t, 'total', 'condition', by='ctrl')
  with pytest.raises(ValueError, match=r"correction='sidak'.*'bonferroni', 'holm', 'bh', 'none'"):
    stats.pairwise_mannwhitney(t, 'total', 'condition', correction='sidak')
  with pytest.raises(ValueError, match=r"alternative='bigger'.*'two-sided', 'less', 'greater'"):
    stats.versus_reference(t, 'total', 'controller', 'condition', 'I', alternative='bigger')
  with pytest.raises(ValueError, match=r"method='tau'.*'spearman', 'pearson', 'kendall'"):
    stats.correlation(t, 'factor', 'total', method='tau')
  with pytest.raises(ValueError, match=r"alpha=1\.5"):
    stats.pairwise_mannwhitney(t, 'total', 'condition', alpha=1.5)
  with pytest.raises(ValueError, match="column 'controller' holds"):
    stats.describe(t, 'controller', 'condition')
  with pytest.raises(ValueError, match="'condition' is both group and by"):
    stats.kruskal_wallis(t, 'total', 'condition', by='condition')
  with pytest.raises(ValueError, match="no column 'pvalue'"):
    table.markdown(stats.kruskal_wallis(t, 'total', 'condition'), ['H', 'pvalue'])


def test_results_survive_a_csv_round_trip(tmp_path):
  t = _sensor_table()
  t['total'][0] = np.nan
  out = stats.compare(t, 'total', 'condition', by='controller', reference='I')
  for name, result in out.items():
    back = table.read_csv(table.write_csv(tmp_path / f'{name}.csv', result))
    assert list(back) == list(result)
    for col in result:
      if result[col].dtype == bool:  # CSV has no booleans: True/False text
        assert list(back[col]) == [str(v) for v in result[col]]
      else:
        np.testing.assert_array_equal(back[col], result[col])
  back = table.read_csv(tmp_path / 'versus_reference.csv')
  again = stats.count_significant(back)
  for col in out['count']:
    np.testing.assert_array_equal(again[col], out['count'][col])
  assert table.markdown(back) == table.markdown(out['versus_reference']).replace('| yes |', '| True |').replace(
    '| no |', '| False |'
  )


def test_paired_tests_match_scipy_and_a_hand_case():
  """Controllers on the same placements (common random numbers): the sign test counts the
  placements where a beats b, Wilcoxon tests the paired differences; both as scipy, and a
  hand case: a wins 6 of 6 -> two-sided sign test p = 2 / 2**6."""
  from scipy import stats as ss

  rng = np.random.default_rng(3)
  base = rng.normal(size=6)
  vals = {'a': base + 1.0 + 0.01 * np.arange(6), 'b': base, 'c': base + rng.normal(size=6)}
  t = make_table(
    dict(
      controller=np.repeat(list(vals), 6),
      evaluation=np.tile(np.arange(6), 3),
      total=np.concatenate(list(vals.values())),
    )
  )
  res = stats.pairwise_paired(t, 'total', 'controller')
  assert list(zip(res['a'], res['b'])) == [('a', 'b'), ('a', 'c'), ('b', 'c')]
  ab = where(res, a='a', b='b')
  assert ab['wins'][0] == 6 and ab['losses'][0] == 0 and ab['n'][0] == 6
  np.testing.assert_allclose(ab['p_sign'][0], 2 / 2**6)
  np.testing.assert_allclose(ab['p'][0], ss.wilcoxon(vals['a'] - vals['b']).pvalue)
  bc = where(res, a='b', b='c')
  np.testing.assert_allclose(bc['p'][0], ss.wilcoxon(vals['b'] - vals['c']).pvalue)
  np.testing.assert_allclose(res['p_adj'], np.minimum(1, 3 * res['p']))
  # a placement missing for one controller, or NaN, drops out of the pairs
  t2 = dict(t, total=t['total'].copy())
  t2['total'][0] = np.nan
  assert where(stats.pairwise_paired(t2, 'total', 'controller'), a='a', b='b')['n'][0] == 5
  dup = dict(t, evaluation=np.zeros(18, int))
  with pytest.raises(ValueError, match='more than once'):
    stats.pairwise_paired(dup, 'total', 'controller')


def test_concat_shared_keeps_the_common_columns_in_order():
  """Tables of two checkpoints, the later with a new column: the rows of both in the columns
  they share, the new column named once."""
  a = make_table({'update': [1, 1], 'x': [0.5, 0.7]})
  b = make_table({'update': [2], 'setting': ['D'], 'x': [0.9]})
  c = make_table({'x': [1.1], 'update': [3], 'setting': ['A']})
  t, left_out = table.concat_shared([a, b, c])
  assert list(t) == ['update', 'x'] and left_out == ['setting']
  np.testing.assert_array_equal(t['update'], [1, 1, 2, 3])
  np.testing.assert_allclose(t['x'], [0.5, 0.7, 0.9, 1.1])
  assert table.concat_shared([a, a])[1] == [] and table.rows(table.concat_shared([a, a])[0]) == 4


def test_compare_labels_each_table_by_its_folder_with_source_column(tmp_path, capsys):
  """Two re-evaluations of one checkpoint on the same placements (say before and after a
  sensor fix): ``--source-column`` gives every row its table's folder name, so the two are
  grouped and tested against each other, with the test scipy gives on the same numbers."""
  from mjxswarm import analyze
  from scipy import stats as sps

  vals = {'before': [1.0, 2.0, 3.0, 4.0, 5.0], 'after': [3.0, 4.0, 5.0, 6.0, 7.5]}
  paths = []
  for name, v in vals.items():
    (tmp_path / name).mkdir()
    paths.append(
      table.write_csv(tmp_path / name / 'evaluation.csv', make_table({'evaluation': list(range(5)), 'x': v}))
    )
  out = tmp_path / 'stats'
  argv = ['compare', *map(str, paths), '--value', 'x', '--source-column', 'kernel', '--group', 'kernel']
  assert analyze.main(argv + ['--out', str(out)]) == 0
  pw = table.read_csv(out / 'x_pairwise.csv')
  assert {pw['a'][0], pw['b'][0]} == {'before', 'after'}
  np.testing.assert_allclose(pw['p'][0], sps.mannwhitneyu(vals['before'], vals['after']).pvalue, rtol=1e-9)
  capsys.readouterr()
  assert analyze.main(['compare', str(paths[0]), '--value', 'x', '--source-column', 'kernel']) == 2
  assert 'two or more tables' in capsys.readouterr().err
  assert analyze.main(['compare', *map(str, paths), '--value', 'x', '--source-column', 'evaluation']) == 2
  assert "already has a column 'evaluation'" in capsys.readouterr().err


def test_aggregate_gives_one_row_per_controller_with_its_median():
  """Three controllers of two settings, 4 placements each: one row per controller, each value
  the median (or mean) of its finite rows, the setting kept (constant per controller), the
  placement dropped (it is not); bad arguments are named."""
  t = make_table(
    {
      'controller': ['a'] * 4 + ['b'] * 4 + ['c'] * 4,
      'sweep': ['k2=0'] * 8 + ['k2=4e-4'] * 4,
      'evaluation': list(range(4)) * 3,
      'x': [1.0, 2.0, 3.0, 10.0, 5.0, 5.0, 6.0, np.nan, np.nan, np.nan, np.nan, np.nan],
      'd_major': [np.nan] * 4 + [2.0] * 8,  # constant per controller, NaN for one robot
    }
  )
  a = table.aggregate(t, ['controller'], ['x'])
  assert list(a['controller']) == ['a', 'b', 'c'] and list(a['sweep']) == ['k2=0', 'k2=0', 'k2=4e-4']
  np.testing.assert_array_equal(a['d_major'], [np.nan, 2.0, 2.0])
  assert 'evaluation' not in a and list(a['n']) == [4, 4, 4]
  np.testing.assert_allclose(a['x'][:2], [2.5, 5.0])
  assert np.isnan(a['x'][2])
  np.testing.assert_allclose(table.aggregate(t, ['controller'], ['x'], 'mean')['x'][:2], [4.0, 16 / 3])
  with pytest.raises(ValueError, match="statistic 'max'; allowed: median, mean"):
    table.aggregate(t, ['controller'], ['x'], 'max')
  with pytest.raises(ValueError, match="value column 'sweep' is not numeric"):
    table.aggregate(t, ['controller'], ['sweep'])
  with pytest.raises(ValueError, match="no column 'trial'"):
    table.aggregate(t, ['trial'], ['x'])


def test_compare_per_controller_tests_controllers_not_placements(tmp_path, capsys):
  """Five controllers per setting, 20 placements each, the settings' controllers drawn from one
  distribution but each controller offset: over the 100 + 100 rows a test finds a difference
  that over the 5 + 5 controllers it does not.  ``--per controller`` gives the 5 vs 5 test,
  equal to scipy on the controllers' medians; the box plot draws 5 points a box."""
  from mjxswarm import analyze
  from scipy import stats as sps

  rng = np.random.default_rng(0)
  offsets = {'A': [0.0, 1.0, 2.0, 3.0, 4.5], 'C': [0.5, 1.5, 2.5, 3.5, 5.0]}
  cols = {'controller': [], 'sweep': [], 'evaluation': [], 'x': []}
  for s, offs in offsets.items():
    for i, o in enumerate(offs):
      cols['controller'] += [f'{s}{i}'] * 20
      cols['sweep'] += [s] * 20
      cols['evaluation'] += list(range(20))
      cols['x'] += list(o + 0.1 * rng.standard_normal(20))
  path = table.write_csv(tmp_path / 'evaluation.csv', make_table(cols))
  med = {
    s: [np.median(np.asarray(cols['x'])[np.asarray(cols['controller']) == f'{s}{i}']) for i in range(5)]
    for s in offsets
  }
  out = tmp_path / 'stats'
  base = ['compare', str(path), '--value', 'x', '--group', 'sweep']
  assert analyze.main(base + ['--out', str(tmp_path / 'pooled')]) == 0
  assert analyze.main(base + ['--per', 'controller', '--out', str(out)]) == 0
  pooled = table.read_csv(tmp_path / 'pooled' / 'x_pairwise.csv')
  pw = table.read_csv(out / 'x_pairwise.csv')
  assert pooled['n_a'][0] == 100 and pooled['p'][0] < 0.05
  assert pw['n_a'][0] == 5 and pw['n_b'][0] == 5 and pw['p'][0] > 0.3
  np.testing.assert_allclose(pw['p'][0], sps.mannwhitneyu(med['A'], med['C']).pvalue, rtol=1e-9)
  fig = tmp_path / 'fig'
  argv = ['figures', str(path), '--value', 'x', '--group', 'sweep', '--per', 'controller', '--out', str(fig)]
  assert analyze.main(argv + ['--point-label', 'A=1-A', '--point-label', 'C=1-C']) == 0
  assert (fig / 'evaluation_x_box.png').stat().st_size > 0
  capsys.readouterr()
  assert analyze.main(argv + ['--point-label', 'B=1-B']) == 2
  assert "--point-label B: no value of sweep is 'B'; values: A, C" in capsys.readouterr().err
  assert analyze.main(base + ['--per', 'trial']) == 2
  assert '--per trial: no such column' in capsys.readouterr().err
  assert analyze.main(base + ['--per', 'controller', '--paired', 'evaluation']) == 2
  assert '--paired evaluation: with --per controller' in capsys.readouterr().err


def test_compare_writes_every_statistic_of_the_call_into_stats_csv(tmp_path, capsys):
  """One ``compare`` with two ``--value``: stats.csv holds each value's describe, Kruskal–Wallis
  and pairwise rows, named in its ``table`` column, the same numbers as the per-value CSVs."""
  from mjxswarm import analyze

  rng = np.random.default_rng(0)
  g = np.repeat(['a', 'b', 'c'], 8)
  path = table.write_csv(tmp_path / 'evaluation.csv', make_table(
    {'g': list(g), 'x': list(rng.normal(size=24) + (g == 'c')), 'y': list(rng.normal(size=24))}))
  out = tmp_path / 'stats'
  assert analyze.main(['compare', str(path), '--value', 'x', '--value', 'y', '--group', 'g', '--out', str(out)]) == 0
  capsys.readouterr()
  long = table.read_csv(out / 'stats.csv')
  assert list(long)[0] == 'table'
  for v in ('x', 'y'):
    for name in ('describe', 'kruskal', 'pairwise'):
      part = table.read_csv(out / f'{v}_{name}.csv')
      mask = (long['table'] == name) & (long['variable'] == v)
      assert mask.sum() == table.rows(part) > 0, (v, name)
      for c in part:
        if part[c].dtype.kind == 'f':
          np.testing.assert_allclose(long[c][mask].astype(float), part[c], rtol=1e-12, err_msg=f'{v} {name} {c}')
  assert set(long['table']) == {'describe', 'kruskal', 'pairwise'} and table.rows(long) == 2 * (3 + 1 + 3)
