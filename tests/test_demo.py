"""The built-in demo (``mjxswarm demo``, mjxswarm/experiments/demo.py): the ``demo`` preset
through the evolution engine, end to end, plus a physics check that the hand-set tripod of
its controller really walks.

Three XLA compiles dominate (one generation chunk, one replay for the gait strip, one
tripod replay).
"""
import csv
import json

import numpy as np
import pytest

from mjxswarm.evo import controllers, evolve
from mjxswarm.evo import program
from mjxswarm.experiments import demo, presets

TINY = dict(generations=3, population=6, parents=2, steps=40, seed=1)
TINY_ARGS = ['--generations', '3', '--population', '6', '--parents', '2', '--steps', '40',
             '--seed', '1', '--quiet']


@pytest.fixture(scope='module')
def tiny_out(tmp_path_factory):
  """``mjxswarm demo`` with a tiny config, through ``main(argv)``; returns the run folder."""
  out = tmp_path_factory.mktemp('demo') / 'run'
  assert demo.main(TINY_ARGS + ['--out', str(out)]) == 0
  return out


def _read_metrics(out):
  with open(out / 'metrics.csv') as f:
    rows = list(csv.DictReader(f))
  return {k: np.asarray([float(r[k]) for r in rows]) for k in ('generation', 'best', 'mean', 'best_so_far',
                                                              'nonfinite', 'forward_best')}


def test_preset_is_an_engine_config():
  """The demo is a registered evolve preset on the shared controller, fitness and ES."""
  config = presets.preset('demo')
  assert presets.get('demo').kind == 'evolve'
  assert (config.controller, config.strategy, config.stages[0].fitness) == ('sine', 'es', 'distance')
  assert config.make_controller().genome_size == 37


def test_outputs_exist(tiny_out):
  from PIL import Image
  m = _read_metrics(tiny_out)
  np.testing.assert_array_equal(m['generation'], [0, 1, 2])
  genome = np.load(tiny_out / 'best_genome.npy')
  assert genome.shape == (37,) and np.isfinite(genome).all()
  for name in ('fitness.png', 'gait.png'):
    with Image.open(tiny_out / name) as img:
      assert img.size[0] > 100 and img.size[1] > 100
  summary = json.loads((tiny_out / 'summary.json').read_text())
  assert summary['generations_done'] == 3 and summary['replay']['flags'] == 0
  config = json.loads((tiny_out / 'config.json').read_text())
  assert config['population'] == 6 and config['stages'][0]['steps'] == 40


def test_best_so_far_is_running_max(tiny_out):
  m = _read_metrics(tiny_out)
  assert np.isfinite(m['best']).all() and (m['nonfinite'] == 0).all()
  np.testing.assert_allclose(m['best_so_far'], np.maximum.accumulate(m['best']), rtol=1e-6)
  assert (m['best'] >= m['mean']).all()
  np.testing.assert_allclose(m['forward_best'], m['best'], rtol=1e-6)  # total = forward distance


def test_same_seed_same_result(tiny_out):
  config = demo.make_config(**TINY)
  ev = evolve.Evolver(config)  # one compiled program for both seeds
  a = ev.run(config, progress=False)
  np.testing.assert_array_equal(a.metrics[0]['strategy']['best'][:, 0], _read_metrics(tiny_out)['best'])
  np.testing.assert_array_equal(np.asarray(a.states[0].best_genome)[0], np.load(tiny_out / 'best_genome.npy'))
  other = ev.run(demo.make_config(**{**TINY, 'seed': 2}), progress=False)
  assert not np.array_equal(a.metrics[0]['strategy']['best'], other.metrics[0]['strategy']['best'])


def test_tripod_gait_walks():
  """The hand-set alternating tripod walks > 1 m forward in 3 s on its legs; reversing its
  lift phase walks it back."""
  config = demo.make_config(steps=90)
  replay = program.Replay(config)
  fwd = demo.walk(replay, demo.tripod_genome(config))
  back = demo.walk(replay, demo.tripod_genome(config, controllers.OscillatorConfig(swing=0.55, lift_lead=-0.25)))
  assert fwd['flags'] == 0 and back['flags'] == 0
  assert fwd['terms']['forward'] > 1.0, fwd['terms']
  assert back['terms']['forward'] < -1.0, back['terms']
  assert abs(fwd['terms']['lateral']) < 0.5 * fwd['terms']['forward']  # along +x, not sideways
  assert fwd['torso_z'][0] > 0.07  # the torso stays off the floor: it walks on its legs


@pytest.mark.parametrize('argv, field', [
    (['--parents', '6', '--population', '6'], 'parents'),
    (['--generations', '0'], 'generations'),
    (['--population', '1'], 'population'),
    (['--steps', '-5'], 'steps'),
    (['--seed', '-1'], 'seed'),
    (['--impl', 'cuda'], 'impl'),
    (['--set', 'es.bogus=1'], 'bogus'),
])
def test_bad_arguments_fail_before_compiling(argv, field, capsys):
  with pytest.raises(SystemExit) as e:
    demo.main(argv)
  assert e.value.code == 2
  assert field in capsys.readouterr().err


def test_existing_run_needs_resume(tiny_out, capsys):
  with pytest.raises(SystemExit) as e:
    demo.main(TINY_ARGS + ['--out', str(tiny_out)])
  assert e.value.code == 2 and '--resume' in capsys.readouterr().err


def test_a_run_directory_of_an_older_version_is_refused(tmp_path, capsys):
  """A folder with a metrics.csv but no checkpoint (what the demo of earlier versions wrote) is
  neither appended to nor resumed: both are refused with the reason, before compiling."""
  old = tmp_path / 'demo'
  old.mkdir()
  (old / 'metrics.csv').write_text('generation,best\n1,0.5\n')
  for extra, needle in (([], 'already holds a run'), (['--resume'], 'no checkpoint')):
    with pytest.raises(SystemExit) as e:
      demo.main(TINY_ARGS + ['--out', str(old)] + extra)
    assert e.value.code == 2 and needle in capsys.readouterr().err
  assert (old / 'metrics.csv').read_text() == 'generation,best\n1,0.5\n'
