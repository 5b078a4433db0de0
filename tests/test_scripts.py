"""scripts/evaluate_genomes.py: genome rows, errors before compiling, and a tiny evaluation."""
import importlib.util
import json
import pathlib

import jax.numpy as jnp
import numpy as np
import pytest

from mjxswarm.evo import configs, seeding
from mjxswarm.experiments import presets

ROOT = pathlib.Path(__file__).parents[1]


def _script(name):
  spec = importlib.util.spec_from_file_location(name, ROOT / 'scripts' / f'{name}.py')
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  return mod


EVAL = _script('evaluate_genomes')


def test_evaluate_genomes_rows(tmp_path):
  rows = np.arange(15, dtype=np.float32).reshape(3, 5)
  np.save(tmp_path / 'g.npy', rows)
  np.save(tmp_path / 'one.npy', rows[0])
  got = EVAL.load_rows(f'{tmp_path}/g.npy:0,2')
  assert [label.rsplit(':', 1)[1] for label, _ in got] == ['0', '2']
  np.testing.assert_array_equal(got[1][1], rows[2])
  assert len(EVAL.load_rows(f'{tmp_path}/g.npy')) == 3
  assert len(EVAL.load_rows(f'{tmp_path}/one.npy')) == 1
  with pytest.raises(SystemExit, match=r"row '3': allowed 0\.\.2"):
    EVAL.load_rows(f'{tmp_path}/g.npy:3')
  with pytest.raises(SystemExit, match=r'a row needs a \(rows, genome\) array'):
    EVAL.load_rows(f'{tmp_path}/one.npy:0')
  with pytest.raises(SystemExit, match=r'shape \(5,\).*\(9360,\)'):
    EVAL.main(['ch4-exp0', '--genomes', f'{tmp_path}/one.npy'])
  with pytest.raises(SystemExit):
    EVAL.main(['ch4-exp0', '--genomes', f'{tmp_path}/one.npy', '--evaluations', '0'])


def _hand_run(run_dir, config, theta):
  """A run directory holding a final population ``theta`` (trials, population, dim), as an
  evolution's checkpoint and config.json would (no evolution runs)."""
  from mjxswarm import runio
  state = seeding.population_from_genomes(config, theta[:, 0])
  runio.save_tree(run_dir / 'checkpoint.msgpack', state.replace(theta=jnp.asarray(theta)))
  (run_dir / 'config.json').write_text(json.dumps(runio.as_json(config.facts())))


def test_evaluate_genomes_tests_every_genome_on_the_same_placements(tmp_path):
  """A run's final population, re-tested in calls of 3 genomes: equal genomes get identical
  terms on each of the M placements whichever call they fall in (the last one is padded),
  different ones differ, and the placements differ from each other."""
  config = configs.apply_overrides(presets.preset('ch4-exp0', '0-C'),
                                  ['trials=2', 'population=2', 'parents=1'])
  g = seeding.tripod_genome(config)
  h = 0.8 * g  # a smaller-stepping gait
  run = tmp_path / 'run'
  run.mkdir()
  _hand_run(run, config, np.stack([[g, h], [h, g]]).astype(np.float32))
  np.testing.assert_array_equal(seeding.final_population(run, config)[1, 0], h.astype(np.float32))
  out = tmp_path / 'e.jsonl'
  EVAL.main(['ch4-exp0', '--setting', '0-C', '--set', 'steps=20', '--set', 'physics.impl=jax',
             '--set', 'scene.placement.heading_spread=1.0', '--population', str(run),
             '--evaluations', '2', '--batch', '3', '--out', str(out)])
  lines = [json.loads(line) for line in out.read_text().splitlines()]
  assert [l['genome'] for l in lines] == [f'{run}:{t}:{i}' for t in (0, 1) for i in (0, 1)]
  a, b, c, d = lines  # g, h, h, g; d is alone in the second, padded call
  assert a['total_each'] == d['total_each'] and b['total_each'] == c['total_each']
  assert a['total_each'] != b['total_each'] and len(a['total_each']) == 2
  assert a['total_each'][0] != a['total_each'][1]
  assert a['physics_ok'] == 1.0 and np.isfinite(a['total'])
  assert 'fitness_1' in a and 'fitness_1_sd' in a
  with pytest.raises(SystemExit, match=r'trial 2; allowed 0\.\.1'):
    EVAL.population_rows(f'{run}:2', config)
  with pytest.raises(SystemExit, match='--population'):
    EVAL.population_rows(str(tmp_path / 'none'), config)
  saved = json.loads((run / 'config.json').read_text())
  (run / 'config.json').write_text(json.dumps(dict(saved, strategy='ga')))
  with pytest.raises(SystemExit, match="strategy 'ga'; this configuration has 'es'"):
    EVAL.population_rows(str(run), config)
