"""The analysis layer end to end at tiny size: conditions, the re-evaluation table of
``mjxswarm analyze evaluate`` (equal controllers score equally on the same placements, the
placements differ, fitness-only conditions share one compiled program, a scene override
really changes the scene), then ``compare`` on that table; sources picked by trial and by
their metrics; a recording made by ``record`` and drawn from its recipe alone by ``figures``
and ``video``; and (slow) a PPO run's re-evaluation, factor series, figures and report."""

import dataclasses
import json
import os
import pathlib

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from PIL import Image

from mjxswarm import analyze, runio
from mjxswarm.analyze import evaluating
from mjxswarm.analysis import evaluate, table, torso
from mjxswarm.evo import seeding
from mjxswarm.experiments import presets, recipes
from mjxswarm.sim import arenas, render, scene as scene_lib

RECIPE = recipes.Recipe(
  'evolve',
  'ch4-exp0',
  '0-C',
  ('trials=2', 'population=2', 'parents=1', 'steps=20', 'physics.impl=jax', 'scene.placement.heading_spread=1.0'),
)


def _hand_run(run_dir, config, theta):
  """A run directory holding a final population ``theta`` (trials, population, dim) and best
  genomes ``theta[:, 0]``, as an evolution's checkpoint would (no evolution runs)."""
  run_dir.mkdir()
  state = seeding.population_from_genomes(config, theta[:, 0])
  runio.save_tree(run_dir / 'checkpoint.msgpack', state.replace(theta=jnp.asarray(theta)))
  (run_dir / 'config.json').write_text(json.dumps(runio.as_json(config.facts())))
  np.save(run_dir / 'best_genomes.npy', theta[:, 0])
  RECIPE.save(run_dir)
  metrics = 'stage,generation,stage_generation,trial,best,best_so_far,mean\n'
  metrics += ''.join(f'0,{g},{g},{t},{g + t},{g + t},{g}\n' for g in range(3) for t in range(2))
  (run_dir / 'metrics.csv').write_text(metrics)


@pytest.fixture(scope='module')
def evaluated(tmp_path_factory):
  """A hand-made run (trials: [g, h], [h, g]) re-evaluated over its whole final population in
  calls of 3 controllers (the last padded), 2 placements, under two fitness-only conditions."""
  tmp = tmp_path_factory.mktemp('analyze')
  config = RECIPE.config()
  g = seeding.tripod_genome(config)
  h = 0.8 * g  # a smaller-stepping gait
  run = tmp / 'run'
  _hand_run(run, config, np.stack([[g, h], [h, g]]).astype(np.float32))
  out = tmp / 'eval'
  rc = analyze.main(
    [
      'evaluate',
      str(run),
      '--population',
      '--vary',
      'fitness.k1=1,2',
      '--evaluations',
      '2',
      '--batch',
      '3',
      '--out',
      str(out),
    ]
  )
  assert rc == 0
  return run, out, table.read_csv(out / 'evaluation.csv'), json.loads((out / 'evaluation.json').read_text())


def test_a_sweep_run_is_evaluated_with_each_points_params_and_labelled(tmp_path, capsys):
  """A run of a sweep (K1 = 1, 3; one trial each, the same best genome): each trial is
  re-evaluated with its own point's fitness params on the same placements, so trial 1 scores
  3 x trial 0, and the table's ``sweep`` column is metrics.csv's label, what ``compare --group
  sweep`` tests (Ch4 1-A against 1-C of one run)."""
  recipe = dataclasses.replace(RECIPE, overrides=RECIPE.overrides[1:], sweep=('fitness.k1=1,3',), trials=1)
  config = recipe.config()
  assert config.trials == 2
  g = seeding.tripod_genome(config)
  run = tmp_path / 'run'
  _hand_run(run, config, np.stack([[g, 0.8 * g]] * 2).astype(np.float32))
  recipe.save(run)
  out = tmp_path / 'eval'
  assert analyze.main(['evaluate', str(run), '--evaluations', '2', '--batch', '3', '--out', str(out)]) == 0
  t = table.read_csv(out / 'evaluation.csv')
  assert list(t)[:4] == ['controller', 'trial', 'sweep', 'condition']
  assert t['sweep'].tolist() == ['fitness.k1=1'] * 2 + ['fitness.k1=3'] * 2
  np.testing.assert_allclose(t['total'][2:], 3 * t['total'][:2], rtol=1e-5)
  assert np.all(t['total'] > 0)
  capsys.readouterr()
  assert analyze.main(['compare', str(out / 'evaluation.csv'), '--group', 'sweep', '--out', str(tmp_path / 's')]) == 0
  assert 'fitness.k1=3' in capsys.readouterr().out


def test_conditions_are_the_product_of_the_varied_keys():
  c = evaluate.conditions(['a.b=1,2', 'c=x,y,z'], fixed=['steps=10'])
  assert len(c) == 6 and c[0].label == 'a.b=1 c=x' and c[-1].label == 'a.b=2 c=z'
  assert c[1].overrides == ('steps=10', 'a.b=1', 'c=y') and c[1].values == (('a.b', '1'), ('c', 'y'))
  assert evaluate.conditions() == [evaluate.BASE]
  for bad in (['a.b'], ['a.b=1,'], ['=1'], ['k=1', 'k=2']):
    with pytest.raises(ValueError, match='condition'):
      evaluate.conditions(bad)


def test_the_table_has_a_row_per_controller_condition_and_evaluation(evaluated):
  run, _, t, meta = evaluated
  n = table.rows(t)
  assert n == 4 * 2 * 2  # 4 individuals x 2 conditions x 2 placements
  for col in ('controller', 'condition', 'evaluation', 'seed', 'fitness.k1', 'total', 'x_final', 'physics_ok', 'flags'):
    assert col in t, col
  assert sorted(set(t['condition'])) == ['fitness.k1=1', 'fitness.k1=2']
  assert sorted(set(t['fitness.k1'])) == [1.0, 2.0]
  assert list(dict.fromkeys(t['controller'])) == [f'{run.name}:{tr}:{i}' for tr in (0, 1) for i in (0, 1)]
  assert (t['physics_ok'] == 1).all() and np.isfinite(t['total']).all()
  assert meta['rows'] == n and meta['evaluations'] == 2 and len(meta['conditions']) == 2


def test_equal_controllers_score_equally_on_the_same_placements(evaluated):
  _, _, t, _ = evaluated
  one = table.where(t, condition='fitness.k1=1')
  total = one['total'].reshape(4, 2)  # g, h, h, g; the 4th is alone in the second, padded call
  np.testing.assert_array_equal(total[0], total[3])
  np.testing.assert_array_equal(total[1], total[2])
  assert not np.array_equal(total[0], total[1])
  assert total[0, 0] != total[0, 1]  # the two placements differ


def test_fitness_only_conditions_share_one_compiled_program(evaluated):
  _, _, t, meta = evaluated
  compiled = [x['compiled'] for x in meta['timings']]
  assert compiled == [True, False]  # two conditions, one program
  a = table.where(t, condition='fitness.k1=1')
  b = table.where(t, condition='fitness.k1=2')
  np.testing.assert_array_equal(a['x_final'], b['x_final'])  # the same walks ...
  assert not np.array_equal(a['total'], b['total'])  # ... scored by another weight


def test_genome_files_of_one_config_are_evaluated_together(evaluated, tmp_path):
  """Two genome files of one preset (a flexibility test's settings) share each condition's
  program calls: one call sequence for all their controllers, not one per file, and every
  row equals the run's own evaluation of the same genome (the placements come from the seed)."""
  run, _, t, _ = evaluated
  g = seeding.tripod_genome(RECIPE.config())
  for name, pair in (('a', [g, 0.8 * g]), ('b', [0.8 * g, g])):
    np.save(tmp_path / f'{name}.npy', np.stack(pair).astype(np.float32))
  sets = [a for o in RECIPE.overrides for a in ('--set', o)]
  argv = ['evaluate', str(tmp_path / 'a.npy'), str(tmp_path / 'b.npy'), '--preset', 'ch4-exp0', '--setting', '0-C']
  argv += [*sets, '--vary', 'fitness.k1=1', '--evaluations', '2', '--batch', '3', '--out', str(tmp_path / 'e')]
  assert analyze.main(argv) == 0
  meta = json.loads((tmp_path / 'e' / 'evaluation.json').read_text())
  assert len(meta['timings']) == 1 and len(meta['sources']) == 2  # one call sequence, two sources
  both = table.read_csv(tmp_path / 'e' / 'evaluation.csv')
  assert list(dict.fromkeys(both['controller'])) == [str(tmp_path / f'{f}.npy:{i}') for f in 'ab' for i in (0, 1)]
  own = table.where(t, condition='fitness.k1=1')
  for mine, theirs in (('a.npy:0', f'{run.name}:0:0'), ('a.npy:1', f'{run.name}:0:1'), ('b.npy:1', f'{run.name}:1:1')):
    a = table.where(both, controller=str(tmp_path / mine))['total']
    np.testing.assert_array_equal(a, table.where(own, controller=theirs)['total'])


def test_compare_reads_the_table(evaluated, tmp_path, capsys):
  _, out, _, _ = evaluated
  rc = analyze.main(
    [
      'compare',
      str(out / 'evaluation.csv'),
      '--value',
      'x_final',
      '--group',
      'controller',
      '--by',
      'condition',
      '--paired',
      'evaluation',
      '--out',
      str(tmp_path),
    ]
  )
  assert rc == 0
  text = capsys.readouterr().out
  assert '## pairwise' in text and '## kruskal' in text
  pairs = table.read_csv(tmp_path / 'x_final_pairwise.csv')
  assert table.rows(pairs) == 2 * 6  # 4 controllers, per condition
  paired = table.read_csv(tmp_path / 'x_final_paired.csv')
  assert table.rows(paired) == 2 * 6 and (paired['n'] == 2).all()
  # controllers 0 and 3 are the same genome g: equal on every placement
  same = table.where(paired, a=table.read_csv(out / 'evaluation.csv')['controller'][0])
  assert (same['ties'][-1] == 2) and '## paired' in text
  argv = [
    'compare',
    str(out / 'evaluation.csv'),
    '--value',
    'x_final',
    '--value',
    'total',
    '--out',
    str(tmp_path / 'two'),
  ]
  assert analyze.main(argv) == 0
  assert '# x_final by condition' in (text := capsys.readouterr().out) and '# total by condition' in text
  assert {p.name for p in (tmp_path / 'two').glob('*_stats.md')} == {'x_final_stats.md', 'total_stats.md'}
  assert analyze.main(['compare', str(out / 'evaluation.csv'), '--value', 'total', '--value', 'nope']) == 2
  assert '--value nope: ' in capsys.readouterr().err
  # several tables (e.g. two checkpoints' re-evaluations) are compared as one
  full = table.read_csv(out / 'evaluation.csv')
  first = full['controller'] == full['controller'][0]
  table.write_csv(tmp_path / 'a.csv', table.select(full, first))
  table.write_csv(tmp_path / 'b.csv', table.select(full, ~first))
  argv = ['--value', 'x_final', '--group', 'controller', '--by', 'condition']
  assert analyze.main(['compare', str(out / 'evaluation.csv'), *argv, '--out', str(tmp_path / 'one')]) == 0
  assert (
    analyze.main(['compare', str(tmp_path / 'a.csv'), str(tmp_path / 'b.csv'), *argv, '--out', str(tmp_path / 'ab')])
    == 0
  )
  one, ab = (table.read_csv(tmp_path / d / 'x_final_pairwise.csv') for d in ('one', 'ab'))
  np.testing.assert_array_equal(np.sort(one['p']), np.sort(ab['p']))
  # a table without a column (an older table's): the shared columns are compared, the rest said
  table.write_csv(tmp_path / 'c.csv', {k: v for k, v in table.select(full, ~first).items() if k != 'total'})
  capsys.readouterr()
  assert (
    analyze.main(['compare', str(tmp_path / 'a.csv'), str(tmp_path / 'c.csv'), *argv, '--out', str(tmp_path / 'ac')])
    == 0
  )
  assert 'left out, not in every table: total' in capsys.readouterr().err
  ac = table.read_csv(tmp_path / 'ac' / 'x_final_pairwise.csv')
  np.testing.assert_array_equal(np.sort(one['p']), np.sort(ac['p']))
  assert analyze.main(['compare', str(tmp_path / 'a.csv'), str(tmp_path / 'c.csv'), '--value', 'total']) == 2
  assert f'--value total: {tmp_path / "c.csv"} has no such column' in capsys.readouterr().err


def test_nonfinite_measurement_factors_are_counted():
  # an unflagged episode with a NaN or infinite factor, at the last step or as an episode mean,
  # counts once; a flagged one is already reported as flagged
  t = {
    'd_major': np.array([1.0, np.nan, 2.0, np.inf, 3.0]),
    'd_major_mean': np.array([1.0, 1.0, np.nan, 1.0, np.nan]),
    'mean_x': np.array([0.0, np.inf, 0.0, 0.0, 0.0]),
    'flagged': np.array([0.0, 0.0, 0.0, 1.0, 0.0]),
  }
  assert evaluating.nonfinite_factor_rows(t) == 3
  assert evaluating.nonfinite_factor_rows({'total': np.array([np.nan])}) == 0  # no factor columns


def test_a_scene_condition_changes_the_scene():
  """``scene.arena.height`` as a condition moves the step's top: a ray cast down onto the step
  (C MuJoCo, no compilation) hits it at the condition's height."""
  config = presets.preset('ch4-exp0', '0-C')
  stage = config.stages[-1]
  step = dataclasses.replace(stage.scene, arena=arenas.Step(), robots=2, placement=None)
  config = dataclasses.replace(config, stages=(dataclasses.replace(stage, scene=step),))
  ev = evaluate.Reevaluator(evaluations=1)
  heights = []
  for c in evaluate.conditions(['scene.arena.height=0.45,0.54']):
    sc = ev.config_of(config, c, 1).stages[-1].scene
    built = scene_lib.build_scene(sc)
    m = built.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    arena = sc.arena
    x = arena.x_face + 0.5  # on the step, past its face
    geomid = np.zeros(1, np.int32)
    dist = mujoco.mj_ray(m, d, np.array([x, 0.0, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
    heights.append(2.0 - dist)
  np.testing.assert_allclose(heights, [0.45, 0.54], atol=1e-6)


def test_bad_input_is_refused_before_compiling(tmp_path, capsys):
  assert analyze.main(['evaluate', str(tmp_path / 'none'), '--out', str(tmp_path / 'o')]) == 2
  assert 'neither a run directory nor a .npy file' in capsys.readouterr().err
  (tmp_path / 'r').mkdir()
  assert analyze.main(['evaluate', str(tmp_path / 'r'), '--out', str(tmp_path / 'o')]) == 2
  assert 'no recipe.json' in capsys.readouterr().err
  RECIPE.save(tmp_path / 'r')
  np.save(tmp_path / 'r' / 'best_genomes.npy', np.zeros((1, 3), np.float32))
  args = ['evaluate', str(tmp_path / 'r'), '--vary', 'fitness.nope=1,2', '--out', str(tmp_path / 'o')]
  assert analyze.main(args) == 2
  assert 'fitness.nope' in capsys.readouterr().err
  with pytest.raises(SystemExit):
    analyze.main(['evaluate', str(tmp_path / 'r'), '--evaluations', '0', '--out', str(tmp_path / 'o')])
  np.save(tmp_path / 'g.npy', np.zeros((2, 3), np.float32))
  assert analyze.main(['evaluate', str(tmp_path / 'g.npy'), '--out', str(tmp_path / 'o')]) == 2
  assert 'needs --preset' in capsys.readouterr().err
  (tmp_path / 'notes.txt').write_text('a file')
  args = [
    'evaluate',
    str(tmp_path / 'g.npy'),
    '--compile-cache',
    str(tmp_path / 'notes.txt'),
    '--out',
    str(tmp_path / 'o'),
  ]
  assert analyze.main(args) == 2
  assert "--compile-cache: '" in capsys.readouterr().err
  assert analyze.main(['evaluate', str(tmp_path / 'r'), '--untrained', '--out', str(tmp_path / 'o')]) == 2
  assert '--untrained: r is an evolve source' in capsys.readouterr().err
  args = ['evaluate', str(tmp_path / 'g.npy'), '--preset', 'ch4-exp0', '--initial', '1', '--out', str(tmp_path / 'o')]
  assert analyze.main(args) == 2
  assert 'g.npy is a file of genomes' in capsys.readouterr().err
  recipes.Recipe('train', 'ch7-line', 'D').save(tmp_path / 'ppo')
  assert analyze.main(['evaluate', str(tmp_path / 'ppo'), '--initial', '1', '--out', str(tmp_path / 'o')]) == 2
  assert 'ppo is a PPO run; its untrained policies are --untrained' in capsys.readouterr().err
  # a run with its recipe.json keeps its config: --preset is for .npy genomes (its best_genomes.npy)
  args = [
    'evaluate',
    str(tmp_path / 'r'),
    str(tmp_path / 'g.npy'),
    '--preset',
    'ch4-exp1',
    '--out',
    str(tmp_path / 'o'),
  ]
  assert analyze.main(args) == 2
  err = capsys.readouterr().err
  assert 'r has its own recipe.json, which says its config' in err
  assert 'r/best_genomes.npy with --preset instead' in err


def test_figures_of_a_table_and_of_a_run(evaluated, tmp_path):
  run, out, _, _ = evaluated
  args = ['figures', str(run), str(out / 'evaluation.csv'), '--value', 'x_final', '--group', 'controller']
  assert analyze.main(args + ['--out', str(tmp_path)]) == 0
  for name in ('curves.png', 'evaluation_x_final_box.png'):
    assert (tmp_path / name).stat().st_size > 1000, name
  # several tables are one (as in compare), several --value give one box plot each
  full = table.read_csv(out / 'evaluation.csv')
  first = full['controller'] == full['controller'][0]
  table.write_csv(tmp_path / 'a.csv', table.select(full, first))
  table.write_csv(tmp_path / 'b.csv', {k: v for k, v in table.select(full, ~first).items() if k != 'total'})
  two = [str(tmp_path / 'a.csv'), str(tmp_path / 'b.csv'), '--group', 'controller', '--out', str(tmp_path / 'ab')]
  assert analyze.main(['figures', *two, '--value', 'x_final', '--value', 'evaluation']) == 0
  assert {p.name for p in (tmp_path / 'ab').glob('*.png')} == {'tables_x_final_box.png', 'tables_evaluation_box.png'}
  assert analyze.main(['figures', *two, '--value', 'total']) == 2  # b.csv lacks it: said before drawing
  args = ['figures', str(run), '--column', 'best', '--column', 'mean', '--panels', '--smooth', '2', '--out']
  assert analyze.main(args + [str(tmp_path / 'panels')]) == 0
  with Image.open(tmp_path / 'panels' / 'curves.png') as two, Image.open(tmp_path / 'curves.png') as one:
    assert two.size[0] > 1.3 * one.size[0]  # two panels side by side


def test_report_of_a_run(evaluated, tmp_path):
  """``analyze report``: the page names the configuration, links every picture it wrote, and
  its re-evaluation table has a row per best genome and placement.  Here the placement has no
  randomness (Exp-0's one robot at the origin, facing +x), so the page warns that its two
  evaluations per controller are one scene replayed."""
  run, _, _, _ = evaluated
  still = ['--set', 'scene.placement.heading_spread=0', '--set', 'scene.placement.jitter=0']
  assert analyze.main(['report', str(run), '--evaluations', '2', *still, '--out', str(tmp_path)]) == 0
  page = (tmp_path / 'report.md').read_text()
  for needle in ('ch4-exp0', '## Re-evaluation', '### pairwise', 'mjxswarm analyze report'):
    assert needle in page, needle
  assert '**Warning:** all 2 evaluations gave equal rows for 2 of 2 (controller, condition) pairs' in page
  for png in ('curves.png', 'box.png', 'trajectories.png', 'heat_map.png'):
    assert f']({png})' in page and (tmp_path / png).stat().st_size > 1000, png
  t = table.read_csv(tmp_path / 'evaluation.csv')
  assert table.rows(t) == 2 * 2 and sorted(set(t['controller'])) == [f'{run.name}:0', f'{run.name}:1']


# --------------------------------------------------------------------------- choosing controllers


def _labels(*argv):
  args = analyze.parser().parse_args(['evaluate', *argv, '--out', 'unused'])
  return [label for s in analyze.load_sources(args) for label in s.labels]


def test_sources_pick_trials_by_index_or_by_their_metrics(evaluated, tmp_path):
  """``RUN:T,...`` picks trials; ``--best-by COLUMN`` the trial (or a PPO run's seed) whose
  COLUMN is highest on average over the last 20 % of the run, not over all of it."""
  run = evaluated[0]
  assert _labels(f'{run}:1') == [f'{run.name}:1']
  assert _labels(f'{run}:1,0', '--population') == [f'{run.name}:{t}:{i}' for t in (1, 0) for i in (0, 1)]
  assert _labels(str(run), '--best-by', 'best_so_far') == [f'{run.name}:1']  # best_so_far = g + t
  evo, ppo = tmp_path / 'evo', tmp_path / 'ppo'
  evo.mkdir()
  ppo.mkdir()
  # trial/seed 0 is ahead over the first 80 % of the run, 1 over its last 20 % (x >= 8 of 0..10)
  rows = [(x, who, 10.0 - x if who == 0 else float(x)) for x in range(11) for who in (0, 1)]
  (evo / 'metrics.csv').write_text('generation,trial,best\n' + ''.join(f'{x},{w},{v}\n' for x, w, v in rows))
  (ppo / 'metrics.csv').write_text('update,seed,info_r1\n' + ''.join(f'{x},{w},{v}\n' for x, w, v in rows))
  assert analyze.best_by(evo, 'best', [0, 1]) == 1 and analyze.best_by(ppo, 'info_r1', [0, 1]) == 1
  assert analyze.best_by(evo, 'best', [0]) == 0
  with pytest.raises(ValueError, match='no such column'):
    analyze.best_by(ppo, 'r1', [0, 1])
  with pytest.raises(ValueError, match='trials'):
    _labels(f'{run}:2')


def test_sources_of_a_run_of_several_settings_pick_the_best_seed_of_each(tmp_path):
  """A PPO run of settings A and D (2 seeds each: trainings 0-3): ``RUN:S`` picks trainings,
  ``--best-by`` the best of each setting; the evaluation labels each with its setting and
  evaluates it with that setting's reward."""
  run = tmp_path / 'ad'
  recipe = recipes.Recipe('train', 'ch7-line', 'A,D', TINY_PPO, trials=2)
  recipe.save(run)
  rows = [(u, s, 'AD'[s // 2], [1, 3, 2, 0][s] * u) for u in range(5) for s in range(4)]
  (run / 'metrics.csv').write_text(
    'update,seed,setting,info_r1\n' + ''.join(f'{u},{s},{x},{v}\n' for u, s, x, v in rows)
  )
  assert _labels(f'{run}:3,0') == ['ad:3', 'ad:0']
  assert _labels(str(run), '--best-by', 'info_r1') == ['ad:1', 'ad:2']  # A's best is 1, D's 2
  assert _labels(f'{run}:0,1', '--best-by', 'info_r1') == ['ad:1']
  with pytest.raises(ValueError, match='seeds'):
    _labels(f'{run}:4')
  config = recipe.config()
  assert config.training_settings == ('A', 'A', 'D', 'D')
  with pytest.raises(ValueError, match=r"trains settings A,D; give settings=, one of \['A', 'D'\] per policy"):
    evaluate.reevaluate_policies(config, ['x'], *[{'w': np.zeros((1, 1))}] * 2)
  with pytest.raises(ValueError, match=r"settings\[...\]='B'; allowed: \['A', 'D'\]"):
    evaluate.reevaluate_policies(config, ['x'], *[{'w': np.zeros((1, 1))}] * 2, settings=['B'])


# --------------------------------------------------------------------------- recordings


@pytest.fixture(scope='module')
def recorded(evaluated, tmp_path_factory):
  """``analyze record`` of the hand-made run's best trial among 0..1 (its best_fitness.npy
  favours trial 1): 30 steps from key 1.  Returns (run, recording path)."""
  run = evaluated[0]
  np.save(run / 'best_fitness.npy', np.array([1.0, 2.0], np.float32))
  out = tmp_path_factory.mktemp('record') / 'rec.npz'
  assert analyze.main(['record', str(run), '--among', '0:2', '--steps', '30', '--seed', '1', '--out', str(out)]) == 0
  return run, out


def test_record_saves_the_replay_with_its_recipe(recorded):
  run, path = recorded
  z = np.load(path)
  assert int(z['trial']) == 1 and int(z['seed']) == 1 and int(z['steps']) == 30 and str(z['label']) == f'{run.name}:1'
  np.testing.assert_array_equal(z['genome'], np.load(run / 'best_genomes.npy')[1])
  assert recipes.Recipe(**json.loads(str(z['recipe']))) == RECIPE
  sc = scene_lib.build_scene(RECIPE.config().stages[-1].scene)
  assert z['qpos'].shape == (31, sc.model.nq) and z['leds'].shape == (31, sc.robots, 2)
  terms = json.loads(str(z['terms']))
  assert int(z['flags']) == 0 and np.isfinite(terms['total'])
  root = sc.index.root_qpos[0]
  assert np.abs(z['qpos'][-1, root : root + 2] - z['qpos'][0, root : root + 2]).max() > 0.01  # it walked


def test_record_replays_the_placement_of_an_evaluation_row(recorded, evaluated, tmp_path, capsys):
  """``--evaluation K --evaluations N`` replays row K of ``analyze evaluate --seed SEED
  --evaluations N``: the replay of trial 1's best (controller run:1:0) scores that row's total,
  and not the other placement's; a half-given or out-of-range pair is refused by name."""
  run, _, t, _ = evaluated
  one = table.where(t, condition='fitness.k1=1', controller=f'{run.name}:1:0')
  assert list(one['evaluation']) == [0, 1] and one['total'][0] != one['total'][1]
  out = tmp_path / 'row1.npz'
  argv = ['record', str(run), '--trial', '1', '--set', 'fitness.k1=1', '--out', str(out)]
  assert analyze.main([*argv, '--evaluation', '1', '--evaluations', '2']) == 0
  z = np.load(out)
  assert json.loads(str(z['terms']))['total'] == pytest.approx(float(one['total'][1]), rel=1e-5)
  assert list(z['evaluation']) == [1, 2]
  capsys.readouterr()
  for extra, needle in [
    (['--evaluation', '1'], '--evaluation K and --evaluations N go together'),
    (['--evaluation', '2', '--evaluations', '2'], r'--evaluation 2; allowed 0..1'),
  ]:
    assert analyze.main([*argv, *extra]) == 2
    assert needle in capsys.readouterr().err


def test_figures_of_a_recording_drawn_from_its_recipe(recorded, tmp_path, capsys):
  """The scene comes from the recording's recipe (C MuJoCo only); recordings.csv has the
  path's end and the torso's steadiness as ``torso`` computes them from the recorded qpos.
  A recording without a recipe needs ``--preset``, and one of another scene is refused."""
  _, path = recorded
  z = np.load(path)
  assert analyze.main(['figures', '--recording', str(path), '--marks', '10,20', '--out', str(tmp_path)]) == 0
  for name in ('rec_trajectories.png', 'rec_heat_map.png', 'torso.png'):
    assert (tmp_path / name).stat().st_size > 1000, name
  t = table.read_csv(tmp_path / 'recordings.csv')
  root = int(scene_lib.build_scene(RECIPE.config().stages[-1].scene).index.root_qpos[0])
  stats = torso.torso_stats(z['qpos'], root)
  assert table.rows(t) == 1 and t['flipped'][0] == 0 and t['on_back_at_end'][0] == 0 and t['flags'][0] == 0
  for k in ('x_end', 'y_end', 'pitch_sd_deg', 'roll_sd_deg'):
    assert t[k][0] == pytest.approx(stats[k]), k
  # --last K: only the last K control steps (and the state before them) are drawn and measured
  assert analyze.main(['figures', '--recording', str(path), '--last', '5', '--out', str(tmp_path / 'last')]) == 0
  late = table.read_csv(tmp_path / 'last' / 'recordings.csv')
  assert late['pitch_sd_deg'][0] == pytest.approx(torso.torso_stats(z['qpos'][-6:], root)['pitch_sd_deg'])
  assert t['total'][0] == pytest.approx(json.loads(str(z['terms']))['total'])
  bare = tmp_path / 'bare.npz'
  np.savez(bare, qpos=z['qpos'], leds=z['leds'])
  assert analyze.main(['figures', '--recording', str(bare), '--out', str(tmp_path / 'b')]) == 2
  assert 'holds no recipe; name its config with --preset' in capsys.readouterr().err
  config = ['--preset', 'ch4-exp0', '--setting', '0-C'] + [a for o in RECIPE.overrides for a in ('--set', o)]
  assert analyze.main(['figures', '--recording', str(bare), *config, '--out', str(tmp_path / 'b')]) == 0
  assert (tmp_path / 'b' / 'bare_trajectories.png').is_file()
  # a robot rolled 120 degrees over its side (about its front, body +y) from step 5 on
  rolled = np.array(z['qpos'])
  half = np.radians(120.0) / 2
  rolled[5:, root + 3 : root + 7] = [np.cos(half), 0.0, np.sin(half), 0.0]
  np.savez(tmp_path / 'rolled.npz', qpos=rolled, leds=z['leds'])
  assert analyze.main(['figures', '--recording', str(tmp_path / 'rolled.npz'), *config,
                       '--out', str(tmp_path / 'r')]) == 0
  r = table.read_csv(tmp_path / 'r' / 'recordings.csv')
  assert r['flipped'][0] == 1 and r['on_back_at_end'][0] == 1 and r['first_overturn_step'][0] == 5
  assert r['overturned_by'][0] == 'roll' and t['overturned_by'][0] == ''
  assert r['median_abs_roll_deg'][0] == pytest.approx(120.0, abs=1e-3)
  other = ['--preset', 'ch4-exp0', '--setting', '0-C', '--set', 'scene.robots=2']
  assert analyze.main(['figures', '--recording', str(bare), *other, '--out', str(tmp_path / 'c')]) == 2
  assert "its config's scene has nq" in capsys.readouterr().err


def test_video_of_a_recording(recorded, tmp_path):
  """An image strip (a frame every 10 of 31 steps: 4 frames, 3 a row, the last row padded), an
  mp4 with its GIF (every second frame), and ``--start``/``--stop`` as a window of steps."""
  from PIL import Image

  _, path = recorded
  render.choose_gl_backend()
  draw = ['video', '--recording', str(path), '--size', '64x48']
  try:
    rc = analyze.main([*draw, '--every', '10', '--per-row', '3', '--out', str(tmp_path / 'strip.png')])
  except Exception as e:  # no EGL/OSMesa on this machine: say so, do not pass silently
    pytest.skip(f'no offscreen OpenGL here ({type(e).__name__}: {e})')
  assert rc == 0
  assert Image.open(tmp_path / 'strip.png').size == (3 * 64 + 2 * 4, 2 * 48 + 4)  # 4-pixel gaps
  assert analyze.main([*draw, '--every', '2', '--gif', '--out', str(tmp_path / 'v.mp4')]) == 0
  assert (tmp_path / 'v.mp4').stat().st_size > 1000
  assert Image.open(tmp_path / 'v.gif').n_frames == 8  # 16 frames (steps 0, 2, ..., 30), every second
  window = ['--start', '5', '--stop', '25', '--every', '10', '--per-row', '2']
  assert analyze.main([*draw, *window, '--out', str(tmp_path / 'w.png')]) == 0  # steps 5 and 15
  assert Image.open(tmp_path / 'w.png').size == (2 * 64 + 4, 48)


def test_record_video_and_figures_refuse_bad_input(recorded, tmp_path, capsys):
  """Each refused before anything compiles or draws, naming the argument."""
  run, rec = recorded
  run, rec, out = str(run), str(rec), str(tmp_path / 'o')
  cases = [
    (['record', run, '--out', out + '.txt'], 'a recording is an .npz file'),
    (['record', run, '--among', '1:1', '--out', out + '.npz'], "--among '1:1'"),
    (['record', run, '--trial', '5', '--out', out + '.npz'], '--trial 5; allowed 0..1'),
    (['record', str(tmp_path / 'g.npy'), '--out', out + '.npz'], 'needs --preset'),
    (['video', run, '--recording', rec, '--out', out + '.mp4'], 'one of them'),
    (['video', '--out', out + '.mp4'], 'one of them'),
    (['video', '--recording', rec, '--steps', '5', '--out', out + '.mp4'], 'drawn as it was recorded'),
    (['video', '--recording', rec, '--out', out + '.avi'], "suffix '.avi'"),
    (['video', '--recording', rec, '--size', '64', '--out', out + '.mp4'], "--size '64'"),
    (['video', '--recording', rec, '--start', '40', '--out', out + '.mp4'], '--start 40'),
    (['figures', '--out', out], 'nothing to draw'),
    (['figures', '--recording', rec, '--marks', '10,x', '--out', out], "--marks '10,x'"),
    (['figures', '--series', rec, '--out', out], 'not a series'),
    (['evaluate', run, '--series', '--out', out], '--series'),
    (['evaluate', run, '--best-by', 'nope', '--out', out], 'no such column'),
  ]
  np.save(tmp_path / 'g.npy', np.zeros(3, np.float32))
  for argv, needle in cases:
    assert analyze.main(argv) == 2, argv
    assert needle in capsys.readouterr().err, argv
  with pytest.raises(SystemExit):
    analyze.main(['record', run, '--trial', '0', '--among', '0:1', '--out', out + '.npz'])
  assert sorted(p.name for p in tmp_path.iterdir()) == ['g.npy']  # nothing written


# --------------------------------------------------------------------------- PPO runs

TINY_PPO = (
  'robots=2',
  'episode_steps=6',
  'ppo.horizon=4',
  'ppo.actors=2',
  'ppo.total_steps=16',
  'ppo.epochs=1',
  'ppo.minibatch_size=8',
  'physics.impl=jax',
  'chunk=2',
)


@pytest.fixture(scope='module')
def ppo_run(tmp_path_factory):
  """A tiny ch7-line run directory (2 robots, 6-step episodes, 2 seeds, 2 updates) with its
  recipe, as ``mjxswarm train`` writes it."""
  from mjxswarm.rl import train

  run = tmp_path_factory.mktemp('ppo') / 'ch7'
  recipe = recipes.Recipe('train', 'ch7-line', 'D', TINY_PPO, trials=2)
  recipe.save(run)
  train.train(recipe.config(), run, progress=False)
  return run


@pytest.mark.slow
def test_evaluate_a_ppo_run_with_its_factor_series(ppo_run, tmp_path):
  """``--best-by`` keeps one seed; its table's final factors and return are those of the
  saved series, which ``figures --series`` draws over the run's field."""
  out = tmp_path / 'eval'
  argv = ['evaluate', str(ppo_run), '--best-by', 'reward', '--evaluations', '2', '--seed', '3', '--series']
  assert analyze.main([*argv, '--out', str(out)]) == 0
  best = analyze.best_by(ppo_run, 'reward', [0, 1])
  t = table.read_csv(out / 'evaluation.csv')
  assert table.rows(t) == 2 and set(t['controller']) == {f'ch7:{best}'}
  z = np.load(out / 'series' / f'ch7_{best}.npz')
  assert z['xy'].shape == (2, 6, 2, 2) and z['mean_x'].shape == (2, 6) and int(z['seed']) == 3
  for f in evaluate.FACTORS:
    np.testing.assert_allclose(t[f], z[f][:, -1], rtol=1e-6)
  np.testing.assert_allclose(t['return'], z['reward'].sum(axis=1), rtol=1e-5)
  assert recipes.Recipe(**json.loads(str(z['recipe']))).config() == recipes.Recipe.load(ppo_run).config()
  meta = json.loads((out / 'evaluation.json').read_text())
  assert meta['series'] == [dict(file=f'series/ch7_{best}.npz', controller=f'ch7:{best}', condition='base')]
  assert meta['nonfinite_factor_rows'] == 0
  fig = tmp_path / 'fig'
  assert analyze.main(['figures', '--series', str(out / 'series' / f'ch7_{best}.npz'), '--out', str(fig)]) == 0
  for name in ('factors.png', f'ch7_{best}_trajectories.png', f'ch7_{best}_heat_map.png'):
    assert (fig / name).stat().st_size > 1000, name


@pytest.mark.slow
def test_record_of_a_ppo_policy_is_the_episode_the_evaluation_measures(ppo_run, tmp_path, capsys):
  """``analyze record`` of a PPO run: one episode of a seed's policy, qpos and LEDs from the
  reset on, its robots' paths those of the same placement's re-evaluation; recordings of it
  draw (figures --recording) without a genome."""
  from mjxswarm.rl import evaluation, train

  config = recipes.Recipe.load(ppo_run).config()
  net, stats, _ = train.load_policy(config, ppo_run)
  one = jax.tree.map(lambda x: x[1], (net, stats))
  key = jax.random.split(jax.random.key(3), 2)[0]  # evaluate's first episode of placement seed 3
  series = evaluation.evaluate_policy(config, *one, jax.random.key(3), episodes=2)
  rec = evaluation.record_policy(config, *one, key)
  sc = scene_lib.build_scene(config.task.scene)
  steps = config.task.episode_steps
  assert rec['qpos'].shape == (steps + 1, sc.model.nq) and rec['leds'].shape == (steps + 1, sc.robots, 2)
  for k in ('reward', 'r1', 'r2'):  # the same episode: the same rewards at every step
    np.testing.assert_allclose(rec[k], series[k][0], rtol=1e-4, atol=1e-7, err_msg=k)
  # the series holds the torso bodies' xpos, computed before a step's last substep integrates
  # (MuJoCo's order): within one substep (dt 1/60 s) of the recorded qpos
  xy = torso.torso_xy(rec['qpos'][1:], sc.index.root_qpos)  # (robots, T, 2)
  np.testing.assert_allclose(xy.transpose(1, 0, 2), series['xy'][0], atol=5e-3)
  path = tmp_path / 'p.npz'
  argv = ['record', str(ppo_run), '--trial', '1', '--seed', '3', '--out', str(path)]
  assert analyze.main(argv) == 0
  z = np.load(path)
  assert 'genome' not in z and int(z['trial']) == 1 and str(z['label']) == 'ch7:1' and int(z['flags']) == 0
  assert z['qpos'].shape == rec['qpos'].shape and set(json.loads(str(z['terms']))) == {'return', 'r1', 'r2'}
  assert analyze.main(['figures', '--recording', str(path), '--out', str(tmp_path / 'f')]) == 0
  assert (tmp_path / 'f' / 'p_trajectories.png').stat().st_size > 1000
  capsys.readouterr()
  assert analyze.main(['record', str(ppo_run), '--trial', '2', '--out', str(path)]) == 2
  assert '--trial 2: the run has 2 trainings; allowed 0..1' in capsys.readouterr().err


@pytest.mark.slow
def test_untrained_policies_are_where_the_run_started_and_load_from_any_backend(ppo_run, tmp_path, monkeypatch):
  """``train.initial_policy`` is the net each seed's training started from; ``load_policy``
  reads the saved policy alone, so a checkpoint whose physics state has other arrays (the
  other backend's) still gives it."""
  from mjxswarm.rl import train

  config = recipes.Recipe.load(ppo_run).config()
  start = train.Programs(config).task(config.task)[2]['init'](
    jax.random.split(jax.random.key(config.seed), config.seeds)
  )
  net0, stats0 = train.initial_policy(config)
  for a, b in zip(jax.tree.leaves((start.net, start.obs_stats)), jax.tree.leaves((net0, stats0))):
    # the same init in another compiled program: equal up to XLA's float rounding
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-7)
  net, stats, update = train.load_policy(config, ppo_run)
  state = train.load_run(config, ppo_run)
  assert update == config.ppo.updates
  for a, b in zip(jax.tree.leaves((state.net, state.obs_stats)), jax.tree.leaves((net, stats))):
    np.testing.assert_array_equal(a, b)
  assert not np.allclose(jax.tree.leaves(net)[0], jax.tree.leaves(net0)[0])  # trained: the weights moved
  other = tmp_path / 'other'  # the same policy before another backend's physics state
  other.mkdir()
  runio.save_checkpoint(other, (state.net, state.opt_state, state.obs_stats, {'q': np.zeros((7, 3))}), update=update)
  for a, b in zip(jax.tree.leaves(net), jax.tree.leaves(train.load_policy(config, other)[0])):
    np.testing.assert_array_equal(a, b)
  with pytest.raises(ValueError, match='arrays, the configuration needs'):
    train.load_run(config, other)
  # two policies in one program score as each alone (one per call), on the same placements; the
  # program's env is sized for all its scenes (Warp's contact budget is a total over the batch)
  built = []
  from mjxswarm.rl import evaluation

  real_env = evaluation.swarm_env.SwarmEnv
  monkeypatch.setattr(evaluation, 'EVALUATION_PROGRAMS', {})  # programs built here, not earlier in the module
  monkeypatch.setattr(
    evaluation.swarm_env, 'SwarmEnv', lambda task, actors: built.append(actors) or real_env(task, actors)
  )
  both = evaluate.reevaluate_policies(config, ['a', 'b'], net, stats, episodes=2, seed=3, updates=[5, 6])
  alone = evaluate.reevaluate_policies(config, ['a', 'b'], net, stats, episodes=2, seed=3, updates=[5, 6], batch=1)
  assert built == [4, 2]  # 2 policies x 2 episodes, then 1 x 2
  for s, ((tab, series), (tab1, _)) in enumerate(zip(both, alone)):
    np.testing.assert_allclose(tab['return'], tab1['return'], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(tab['mean_x'], tab1['mean_x'], rtol=1e-5, atol=1e-6)
    assert list(tab['controller']) == ['ab'[s]] * 2 and list(tab['update']) == [5 + s] * 2
    assert series['xy'].shape == (2, config.task.episode_steps, 2, 2)
  assert not np.allclose(both[0][0]['return'], both[1][0]['return'])  # two policies, two scores
  with pytest.raises(ValueError, match='updates has 1 values for 2 labels'):
    evaluate.reevaluate_policies(config, ['a', 'b'], net, stats, episodes=2, updates=[5])


@pytest.mark.slow
def test_the_ch7_reevaluation_recipe_compares_trained_with_untrained(ppo_run, tmp_path):
  """scripts/experiments/ch7_reevaluate.sh on a tiny run: the table of both policies of every
  seed (``evaluate --untrained``: labelled, with their update and seed), the pooled and
  per-seed tests of each factor (``compare --value ... --group update [--by trial]``), the
  box plots, the best seed's figures."""
  import shutil
  import subprocess

  run = tmp_path / 'ch7'
  shutil.copytree(ppo_run, run)
  root = pathlib.Path(__file__).resolve().parents[1]
  r = subprocess.run(
    ['bash', str(root / 'scripts/experiments/ch7_reevaluate.sh'), str(run)],
    env={**os.environ, 'CH7_EPISODES': '2'},
    capture_output=True,
    text=True,
    cwd=root,
  )
  assert r.returncode == 0, r.stderr[-2000:]
  t = table.read_csv(run / 'eval' / 'evaluation.csv')  # evaluate --untrained: both policies, labelled
  assert list(t['controller']) == [
    c for c in ('ch7:0', 'ch7:1', 'ch7:0:untrained', 'ch7:1:untrained') for _ in range(2)
  ]
  updates = recipes.Recipe.load(run).config().ppo.updates
  assert list(t['update']) == [updates] * 4 + [0] * 4 and list(t['trial']) == [0, 0, 1, 1] * 2
  assert not np.allclose(t['return'][:4], t['return'][4:])
  for v in ('n_largest_cluster', 'mean_x', 'd_major', 'd_minor', 'return'):
    assert table.rows(table.read_csv(run / 'eval' / 'stats' / f'{v}_pairwise.csv')) == 1, v
    assert table.rows(table.read_csv(run / 'eval' / 'stats_per_seed' / f'{v}_pairwise.csv')) == 2, v
    assert (run / 'eval' / 'box' / f'evaluation_{v}_box.png').stat().st_size > 1000, v
  best = analyze.best_by(run, 'info_r1', [0, 1])
  figs = sorted(p.name for p in (run / 'eval' / 'fig').glob('*.png'))
  assert figs == sorted(
    ['factors.png', *(f'ch7_{best}{u}_{k}.png' for u in ('', '_untrained') for k in ('trajectories', 'heat_map'))]
  )


@pytest.mark.slow
def test_report_of_a_ppo_run(ppo_run, tmp_path):
  """``analyze report`` of a PPO run: every seed re-evaluated, the best one's factors over
  time, paths and heat map linked from the page."""
  assert analyze.main(['report', str(ppo_run), '--evaluations', '2', '--out', str(tmp_path)]) == 0
  page = (tmp_path / 'report.md').read_text()
  for needle in ('ch7-line D', '| seeds | 2 |', '## Re-evaluation', '### pairwise', 'mjxswarm analyze report'):
    assert needle in page, needle
  for png in ('curves.png', 'box.png', 'factors.png', 'policy_trajectories.png', 'policy_heat_map.png'):
    assert f']({png})' in page and (tmp_path / png).stat().st_size > 1000, png
  t = table.read_csv(tmp_path / 'evaluation.csv')
  assert table.rows(t) == 2 * 2 and sorted(set(t['controller'])) == ['ch7:0', 'ch7:1']
  assert np.load(tmp_path / 'series.npz')['mean_x'].shape == (2, 6)


def test_initial_adds_generation_0_drawn_again_from_the_runs_seed(tmp_path, capsys):
  """A one-generation run: its best-so-far genome is one of the generation-0 individuals that
  ``seeding.initial_population`` draws again from the run's seed, so they are the ones the run
  evaluated; ``--initial K`` re-tests K of them next to the evolved ones, each row with its
  generation (0, or the generations the run had done)."""
  from mjxswarm.evo import evolve

  recipe = dataclasses.replace(RECIPE, overrides=RECIPE.overrides + ('generations=1',))
  config = recipe.config()
  run = tmp_path / 'run'
  evolve.evolve(config, run, progress=False)
  recipe.save(run)
  first = seeding.initial_population(config)
  best = np.load(run / 'best_genomes.npy')
  assert first.shape == (2, 2, best.shape[-1])
  for t in range(2):
    assert any(np.array_equal(best[t], g) for g in first[t]), f'trial {t}: the best is not of generation 0'
  assert not np.array_equal(first[0], first[1])  # each trial draws its own
  out = tmp_path / 'eval'
  assert (
    analyze.main(['evaluate', str(run), '--initial', '2', '--evaluations', '2', '--batch', '3', '--out', str(out)]) == 0
  )
  t = table.read_csv(out / 'evaluation.csv')
  assert list(t)[:4] == ['controller', 'trial', 'generation', 'condition']
  gen_of = dict(zip(t['controller'], t['generation']))
  assert gen_of == {'run:0': 1, 'run:1': 1, 'run:0:initial:0': 0, 'run:0:initial:1': 0,
                    'run:1:initial:0': 0, 'run:1:initial:1': 0}  # fmt: skip
  # the initial draw that became the best scores as the best does on the same placements
  for tr in range(2):
    i = next(i for i, g in enumerate(first[tr]) if np.array_equal(best[tr], g))
    score = lambda c: t['total'][t['controller'] == c]
    np.testing.assert_array_equal(score(f'run:{tr}'), score(f'run:{tr}:initial:{i}'))
  # refused: more than the population, with --top, a run begun from a population
  assert analyze.main(['evaluate', str(run), '--initial', '3', '--out', str(out)]) == 2
  err = capsys.readouterr().err
  assert '--initial 3: ' in err and 'allowed 1..2' in err
  with pytest.raises(SystemExit):
    analyze.main(['evaluate', str(run), '--initial', '1', '--top', '1', '--out', str(out)])
  assert 'not allowed with --top' in capsys.readouterr().err
  (run / 'recipe.json').write_text(json.dumps(dict(json.loads((run / 'recipe.json').read_text()), seeded=False)))
  assert analyze.main(['evaluate', str(run), '--initial', '1', '--out', str(out)]) == 2
  assert 'began from --init-from' in capsys.readouterr().err


def test_evaluations_that_replay_one_scene_are_reported(evaluated):
  """A placement without randomness gives K equal rows, which a test must not count as K
  samples: ``identical_evaluations`` names such pairs; equal scores at different end
  positions (a robot that never scores) are not such a pair."""
  t = {
    'controller': np.array(['a', 'a', 'b', 'b', 'c', 'c']),
    'condition': np.array(['base'] * 6),
    'evaluation': np.array([0, 1, 0, 1, 0, 1]),
    'total': np.array([2.0, 2.0, 0.0, 0.0, np.nan, np.nan]),
    'x_final': np.array([1.5, 1.5, 0.1, 0.3, 0.2, 0.2]),
  }
  assert evaluating.identical_evaluations(t) == [
    dict(controller='a', condition='base'),
    dict(controller='c', condition='base'),
  ]
  _, _, _, meta = evaluated  # the fixture's placements have a heading spread: no pair replays one scene
  assert meta['identical_evaluations'] == []
  same = dict(flagged_rows=1, identical_evaluations=evaluating.identical_evaluations(t))
  warnings = evaluating.evaluation_warnings(t, same)
  assert len(warnings) == 2 and warnings[0].startswith('1 of 6 evaluations flagged by the physics')
  assert warnings[1].startswith('all 2 evaluations gave equal rows for 2 of 3 (controller, condition) pairs')
  assert evaluating.evaluation_warnings(t, dict(flagged_rows=0, identical_evaluations=[])) == []
