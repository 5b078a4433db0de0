"""scripts/evaluate_genomes.py: genome rows, errors before compiling, and a tiny evaluation."""
import importlib.util
import json
import pathlib

import numpy as np
import pytest

from mjxswarm import evolve, presets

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
  with pytest.raises(SystemExit, match=r'row 3; allowed 0\.\.2'):
    EVAL.load_rows(f'{tmp_path}/g.npy:3')
  with pytest.raises(SystemExit, match='holds one genome'):
    EVAL.load_rows(f'{tmp_path}/one.npy:0')
  with pytest.raises(SystemExit, match=r'shape \(5,\).*\(9360,\)'):
    EVAL.main(['ch4-exp0', '--genomes', f'{tmp_path}/one.npy'])
  with pytest.raises(SystemExit):
    EVAL.main(['ch4-exp0', '--genomes', f'{tmp_path}/one.npy', '--evaluations', '0'])


def test_evaluate_genomes_tests_every_genome_on_the_same_placements(tmp_path, capsys):
  """Two copies of one genome get identical terms on each of the M placements, and the
  placements differ from each other (the robot starts elsewhere, so the path differs)."""
  config = presets.preset('ch4-exp0', '0-C')
  np.save(tmp_path / 'seed.npy', np.stack([evolve.tripod_genome(config)] * 2))
  out = tmp_path / 'e.jsonl'
  EVAL.main(['ch4-exp0', '--setting', '0-C', '--set', 'steps=20', '--set', 'physics.impl=jax',
             '--set', 'scene.placement.heading_spread=1.0', '--genomes', f'{tmp_path}/seed.npy',
             '--evaluations', '2', '--out', str(out)])
  a, b = [json.loads(line) for line in out.read_text().splitlines()]
  assert a['total_each'] == b['total_each'] and len(a['total_each']) == 2
  assert a['total_each'][0] != a['total_each'][1]
  assert a['physics_ok'] == 1.0 and np.isfinite(a['total'])
  assert 'fitness_1' in a and 'fitness_1_sd' in a
