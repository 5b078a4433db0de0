"""The analysis layer end to end at tiny size: conditions, the re-evaluation table of
``mjxswarm analyze evaluate`` (equal controllers score equally on the same placements, the
placements differ, fitness-only conditions share one compiled program, a scene override
really changes the scene), then ``compare`` on that table."""

import dataclasses
import json

import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxswarm import analyze, runio
from mjxswarm.analysis import evaluate, table
from mjxswarm.evo import seeding
from mjxswarm.experiments import presets, recipes
from mjxswarm.sim import arenas, scene as scene_lib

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


def test_compare_reads_the_table(evaluated, tmp_path, capsys):
  _, out, _, _ = evaluated
  rc = analyze.main(
    ['compare', str(out / 'evaluation.csv'), '--value', 'x_final', '--group', 'controller', '--out', str(tmp_path)]
  )
  assert rc == 0
  text = capsys.readouterr().out
  assert '## pairwise' in text and '## kruskal' in text
  pairs = table.read_csv(tmp_path / 'x_final_pairwise.csv')
  assert table.rows(pairs) == 6  # 4 controllers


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


def test_figures_of_a_table_and_of_a_run(evaluated, tmp_path):
  run, out, _, _ = evaluated
  args = ['figures', str(run), str(out / 'evaluation.csv'), '--value', 'x_final', '--group', 'controller']
  assert analyze.main(args + ['--out', str(tmp_path)]) == 0
  for name in ('curves.png', 'evaluation_x_final_box.png'):
    assert (tmp_path / name).stat().st_size > 1000, name


def test_report_of_a_run(evaluated, tmp_path):
  """``analyze report``: the page names the configuration, links every picture it wrote, and
  its re-evaluation table has a row per best genome and placement."""
  run, _, _, _ = evaluated
  assert analyze.main(['report', str(run), '--evaluations', '2', '--out', str(tmp_path)]) == 0
  page = (tmp_path / 'report.md').read_text()
  for needle in ('ch4-exp0', '## Re-evaluation', '### pairwise', 'mjxswarm analyze report'):
    assert needle in page, needle
  for png in ('curves.png', 'box.png', 'trajectories.png', 'heat_map.png'):
    assert f']({png})' in page and (tmp_path / png).stat().st_size > 1000, png
  t = table.read_csv(tmp_path / 'evaluation.csv')
  assert table.rows(t) == 2 * 2 and sorted(set(t['controller'])) == [f'{run.name}:0', f'{run.name}:1']
