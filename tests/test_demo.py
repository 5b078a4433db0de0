"""The built-in demo (mjxswarm/experiments/demo.py): a tiny run end to end, determinism, the ES, and a
physics check that a hand-set tripod gait really walks.

Two XLA compiles (one generation, one tripod rollout) dominate the runtime: about a minute
and a half on a 2-core CPU.
"""
import csv
import json

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.experiments import demo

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
  return {k: np.asarray([float(r[k]) for r in rows]) for k in rows[0]}


def test_outputs_exist(tiny_out):
  from PIL import Image
  m = _read_metrics(tiny_out)
  assert list(m) == list(demo.CSV_COLUMNS)
  np.testing.assert_array_equal(m['generation'], [1, 2, 3])
  genome = np.load(tiny_out / 'best_genome.npy')
  assert genome.shape == (demo.GENOME_SIZE,) and np.isfinite(genome).all()
  with Image.open(tiny_out / 'fitness.png') as img:
    assert img.size[0] > 100 and img.size[1] > 100
  summary = json.loads((tiny_out / 'summary.json').read_text())
  assert summary['config']['population'] == 6
  assert summary['final_best_m'] == pytest.approx(m['best_so_far'][-1], abs=1e-5)


def test_best_so_far_is_running_max(tiny_out):
  m = _read_metrics(tiny_out)
  assert np.isfinite(m['best']).all() and (m['invalid'] == 0).all()
  assert (np.diff(m['best_so_far']) >= 0).all()
  np.testing.assert_allclose(m['best_so_far'], np.maximum.accumulate(m['best']), rtol=1e-5)
  assert (m['best'] >= m['mean']).all()


def test_same_seed_same_result(tiny_out):
  config = demo.DemoConfig(**TINY)
  a = demo.run(config, progress=False)  # reuses the generation compiled by the CLI run
  b = demo.run(config, progress=False)
  for k in a.metrics:
    np.testing.assert_array_equal(a.metrics[k], b.metrics[k], err_msg=k)
  np.testing.assert_array_equal(a.best_genome, b.best_genome)
  np.testing.assert_array_equal(a.best_genome, np.load(tiny_out / 'best_genome.npy'))
  np.testing.assert_allclose(a.metrics['best'], _read_metrics(tiny_out)['best'], rtol=1e-5)
  other = demo.run(demo.DemoConfig(**{**TINY, 'seed': 2}), progress=False)
  assert not np.array_equal(a.metrics['best'], other.metrics['best'])


def test_tripod_gait_walks():
  """A hand-set alternating tripod walks > 1 m forward in 3 s; reversing its phase walks back."""
  steps = 90
  env = demo.build_env(demo.DemoConfig(population=2, parents=1, steps=steps))
  evaluate = jax.jit(jax.vmap(demo.make_evaluate(env, steps), in_axes=(0, None)))
  genomes = np.stack([demo.encode(demo.tripod_gait()), demo.encode(demo.tripod_gait(direction=-1))])
  terms = jax.device_get(evaluate(jp.asarray(genomes), jax.random.key(0)))
  assert terms['ok'].all()
  fwd, back = terms['forward']
  assert fwd > 1.0, f'tripod moved only {fwd:.2f} m along +x in 3 s'
  assert back < -1.0, f'reversed tripod moved {back:.2f} m along +x in 3 s'
  assert abs(terms['lateral'][0]) < 0.5 * fwd  # it walks along +x, not sideways


def test_encode_inverts_decode():
  gait = demo.tripod_gait(freq=1.7, swing=0.4, lift=0.2)
  back = jax.device_get(demo.decode(jp.asarray(demo.encode(gait))))
  np.testing.assert_allclose(back.freq, gait.freq, rtol=1e-5)
  np.testing.assert_allclose(back.amplitude, gait.amplitude, rtol=1e-5)
  np.testing.assert_allclose(back.phase, gait.phase, rtol=1e-5)
  g = demo.decode(jp.asarray(np.random.default_rng(0).normal(0, 10, demo.GENOME_SIZE)))
  assert demo.FREQ_RANGE[0] <= float(g.freq) <= demo.FREQ_RANGE[1]
  assert (np.abs(np.asarray(g.offset)) <= demo.OFFSET_MAX).all()


def test_invalid_scenes_rank_last():
  terms = {'forward': jp.array([1.0, jp.nan, 5.0, jp.inf, 2.0]),
           'ok': jp.array([True, True, False, True, True])}
  fitness = demo.fitness_of(terms)
  np.testing.assert_array_equal(np.isfinite(fitness), [True, False, False, False, True])
  assert (fitness[~np.isfinite(fitness)] == -np.inf).all()
  es = demo.make_es(population=5, parents=2, dim=3)
  params = demo.EsParams()
  state = es.init(jax.random.key(0), jp.zeros(3), params)
  genomes = jp.arange(15.0).reshape(5, 3)
  state, _ = es.tell(jax.random.key(1), genomes, jp.array([jp.nan, 1.0, jp.nan, 2.0, -jp.inf]),
                     state, params)
  np.testing.assert_allclose(state.mean, genomes[jp.array([1, 3])].mean(0))


def test_es_solves_sphere():
  dim, optimum = 5, jp.linspace(-1.0, 1.0, 5)
  es = demo.make_es(population=16, parents=4, dim=dim)
  params = demo.EsParams(sigma_init=0.5)

  def generation(state, key):
    k_ask, k_tell = jax.random.split(key)
    genomes, state = es.ask(k_ask, state, params)
    fitness = -((genomes - optimum) ** 2).sum(-1)
    state, _ = es.tell(k_tell, genomes, fitness, state, params)
    return state, None

  k_init, k_run = jax.random.split(jax.random.key(0))
  state = es.init(k_init, jp.zeros(dim), params)
  state, _ = jax.jit(lambda s, k: jax.lax.scan(generation, s, jax.random.split(k, 150)))(state, k_run)
  assert float(jp.linalg.norm(state.mean - optimum)) < 0.05
  assert float(state.sigma) < 0.1  # self-adaptation shrank the step size


@pytest.mark.parametrize('argv, field', [
    (['--parents', '6', '--population', '6'], 'parents'),
    (['--generations', '0'], 'generations'),
    (['--population', '1'], 'population'),
    (['--steps', '-5'], 'steps'),
    (['--seed', '-1'], 'seed'),
    (['--impl', 'cuda'], 'impl'),
])
def test_bad_arguments_fail_before_compiling(argv, field, capsys):
  with pytest.raises(SystemExit) as e:
    demo.main(argv)
  assert e.value.code == 2
  assert field in capsys.readouterr().err


def test_plot_without_matplotlib(tmp_path):
  from PIL import Image
  gens = np.arange(1, 6)
  curves = [('best', np.array([0.1, 0.5, -np.inf, 1.0, 1.2]), '#d62728'),
            ('mean', np.array([0.0, 0.2, 0.4, 0.5, 0.9]), '#1f77b4')]
  demo._plot_pil(gens, curves, tmp_path / 'plot.png')  # pylint: disable=protected-access
  with Image.open(tmp_path / 'plot.png') as img:
    assert img.size == (720, 432)
