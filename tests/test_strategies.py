"""GA and (μ,λ)-ES (mjxswarm/evo/strategies.py): they optimise, one generation equals a hand
computation in numpy, non-finite fitness never wins, σ respects its bounds, and the
functions vmap over trials and over Params.

Every random number the strategies draw is reproduced here from the key-split recipe
written in their docstrings; offspring and selection are then recomputed in plain numpy.
"""
import math

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.evo import strategies as st


def sphere(x):
  return -jp.sum(x ** 2, axis=-1)


def rastrigin(x):
  return -(10.0 * x.shape[-1] + jp.sum(x ** 2 - 10.0 * jp.cos(2.0 * jp.pi * x), axis=-1))


def make_run(strategy, objective, generations):
  """jitted ``run(key, params, mode) -> (best true fitness per generation, final state)``.

  mode 0 tells the true fitness; 1 tells its negative (a strategy that selects the worst);
  2 tells noise (no selection).  The last two show that the thresholds discriminate.
  """
  def run(key, params, mode):
    k_init, key = jax.random.split(key)
    state = strategy.init(k_init, params, 3.0 * jp.ones(strategy.config.dim))

    def generation(state, key):
      k_ask, k_tell, k_noise = jax.random.split(key, 3)
      genomes, state = strategy.ask(k_ask, state, params)
      true = objective(genomes)
      told = jp.where(mode == 0, true,
                      jp.where(mode == 1, -true, jax.random.normal(k_noise, true.shape)))
      state, _ = strategy.tell(k_tell, genomes, told, state, params)
      return state, true.max()

    state, best = jax.lax.scan(generation, state, jax.random.split(key, generations))
    return best, state
  return jax.jit(jax.vmap(run, in_axes=(0, None, None)))


TRIALS = jax.random.split(jax.random.key(7), 8)


# ---------------------------------------------------------------------------- optimisation
def test_es_solves_sphere():
  es = st.make_es(st.ESConfig(dim=10, mu=5, lam=32))
  params = st.ESParams(sigma_init=0.5, sigma_min=1e-6, sigma_max=2.0)
  run = make_run(es, sphere, 100)
  best, state = run(TRIALS, params, 0)
  assert float(sphere(3.0 * jp.ones(10))) == -90.0
  assert (best[:, -1] > -0.5).all(), best[:, -1]
  np.testing.assert_array_equal(state.generation, 100)
  # best-so-far is the running max of what was told
  np.testing.assert_allclose(state.best_fitness, best.max(axis=1), rtol=1e-6)
  for mode in (1, 2):
    broken, _ = run(TRIALS, params, mode)
    assert (broken[:, -1] < -5.0).all(), (mode, broken[:, -1])


def test_ga_solves_sphere():
  ga = st.make_ga(st.GAConfig(dim=10, population=32, tournament=2, elite=1))
  params = st.GAParams(sigma=0.3)
  run = make_run(ga, sphere, 80)
  best, _ = run(TRIALS, params, 0)
  assert (best[:, -1] > -2.0).all(), best[:, -1]
  for mode in (1, 2):
    broken, _ = run(TRIALS, params, mode)
    assert (broken[:, -1] < -20.0).all(), (mode, broken[:, -1])


def test_es_rastrigin():
  """5-D Rastrigin from 3·ones (itself a local optimum, f = -45; global optimum 0)."""
  es = st.make_es(st.ESConfig(dim=5, mu=10, lam=64))
  params = st.ESParams(sigma_init=2.0, sigma_min=1e-6, sigma_max=2.0)
  best, state = make_run(es, rastrigin, 150)(TRIALS, params, 0)
  final = np.asarray(state.best_fitness)
  assert np.median(final) > -10.0 and final.min() > -30.0, final


# ---------------------------------------------------------------------------- hand computations
def test_es_generation_by_hand():
  lam, mu, n = 5, 2, 3
  es = st.make_es(st.ESConfig(dim=n, mu=mu, lam=lam))
  params = st.ESParams(c=0.5, c_prime=2.5, sigma_init=0.1, sigma_init_spread=0.05,
                       sigma_min=0.07, sigma_max=0.2, init_scale=1.0)
  mean = np.array([1.0, -2.0, 0.5])
  k0, k1 = jax.random.key(3), jax.random.key(4)

  # Algorithm 2 lines 8-11 (+ our initial sampling)
  state = es.init(k0, params, mean)
  k_sigma, k_theta = jax.random.split(k0)
  u = np.asarray(jax.random.uniform(k_sigma, (lam, n), minval=-1.0, maxval=1.0), np.float64)
  sigma0 = np.clip(0.1 + 0.05 * u, 0.07, 0.2)
  theta0 = mean + sigma0 * np.asarray(jax.random.normal(k_theta, (lam, n)), np.float64)
  genomes, state = es.ask(jax.random.key(99), state, params)
  np.testing.assert_allclose(genomes, theta0, rtol=1e-6, atol=1e-7)
  np.testing.assert_allclose(state.sigma, sigma0, rtol=1e-6)

  fitness = np.array([0.3, 2.0, -1.0, 1.5, 0.7])
  new, metrics = es.tell(k1, genomes, jp.asarray(fitness, jp.float32), state, params)

  tau = 0.5 / math.sqrt(2.0 * math.sqrt(n))
  tau_p = 2.5 / math.sqrt(2.0 * n)
  k_parent, k_global, k_local, k_theta = jax.random.split(k1, 4)
  choice = np.asarray(jax.random.randint(k_parent, (lam,), 0, mu))
  g = np.asarray(jax.random.normal(k_global, (lam, 1)), np.float64)
  loc = np.asarray(jax.random.normal(k_local, (lam, n)), np.float64)
  z = np.asarray(jax.random.normal(k_theta, (lam, n)), np.float64)
  parents = sorted(range(lam), key=lambda i: -fitness[i])[:mu]   # line 14
  assert parents == [1, 3]
  theta1, sigma1 = np.zeros((lam, n)), np.zeros((lam, n))
  for i in range(lam):
    p = parents[choice[i]]                                         # line 15
    for j in range(n):
      s = sigma0[p, j] * math.exp(tau_p * g[i, 0]) * math.exp(tau * loc[i, j])  # line 16
      sigma1[i, j] = min(max(s, 0.07), 0.2)
      theta1[i, j] = theta0[p, j] + sigma1[i, j] * z[i, j]        # line 17
  assert len(set(choice.tolist())) == 2  # both parents used: the draw matters
  assert ((sigma1 == 0.07) | (sigma1 == 0.2)).any()  # the clip matters
  np.testing.assert_allclose(new.sigma, sigma1, rtol=1e-5)
  np.testing.assert_allclose(new.theta, theta1, rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(new.best_genome, theta0[1], rtol=1e-6)
  np.testing.assert_allclose(new.best_sigma, sigma0[1], rtol=1e-6)
  assert int(new.generation) == 1
  expect = dict(best=2.0, mean=fitness.mean(), std=fitness.std(), min=-1.0, nonfinite=0,
                best_so_far=2.0, sigma_mean=sigma0.mean())
  for name, value in expect.items():
    assert float(metrics[name]) == pytest.approx(value, rel=1e-5), name


def test_ga_generation_by_hand():
  P, n, K, sigma = 6, 3, 2, 0.1
  ga = st.make_ga(st.GAConfig(dim=n, population=P, tournament=K, elite=1))
  params = st.GAParams(sigma=sigma, init_scale=1.0)
  mean = np.array([0.5, 0.0, -1.0])
  k0, k1 = jax.random.key(11), jax.random.key(12)

  state = ga.init(k0, params, mean)
  pop0 = mean + sigma * np.asarray(jax.random.normal(k0, (P, n)), np.float64)
  genomes, state = ga.ask(jax.random.key(0), state, params)
  np.testing.assert_allclose(genomes, pop0, rtol=1e-6, atol=1e-7)

  fitness = np.array([0.1, -0.4, 0.9, 0.3, 0.8, -0.2])
  new, metrics = ga.tell(k1, genomes, jp.asarray(fitness, jp.float32), state, params)

  k_tournament, k_mutation = jax.random.split(k1)
  cand = np.asarray(jax.random.randint(k_tournament, (P - 1, K), 0, P))
  eps = np.asarray(jax.random.normal(k_mutation, (P - 1, n)), np.float64)
  expect = np.zeros((P, n))
  expect[0] = pop0[int(np.argmax(fitness))]  # the elite, unchanged
  decided = False
  for j in range(P - 1):
    a, b = cand[j]
    winner = a if fitness[a] >= fitness[b] else b
    decided |= fitness[a] < fitness[b]  # a tournament where the second drawn wins
    expect[1 + j] = pop0[winner] + sigma * eps[j]  # Eq 3.1
  assert decided
  np.testing.assert_allclose(new.population, expect, rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(new.best_genome, pop0[2], rtol=1e-6)
  assert float(metrics['best']) == pytest.approx(0.9)
  assert float(metrics['min']) == pytest.approx(-0.4)
  assert float(metrics['mean']) == pytest.approx(fitness.mean(), rel=1e-5)
  assert float(metrics['std']) == pytest.approx(fitness.std(), rel=1e-5)
  assert float(metrics['best_so_far']) == pytest.approx(0.9)


# ---------------------------------------------------------------------------- non-finite fitness
def _ga_parents(new, k_tell, sigma, elite):
  """Parents of the GA's offspring: offspring minus the mutation drawn by the key recipe."""
  _, k_mutation = jax.random.split(k_tell)
  eps = np.asarray(jax.random.normal(k_mutation, new.population[elite:].shape))
  return np.asarray(new.population[elite:]) - sigma * eps


def _es_parents(new, k_tell):
  """Parent θ of each ES offspring: θ' - σ' ⊙ z with z drawn by the key recipe."""
  k_theta = jax.random.split(k_tell, 4)[3]
  z = np.asarray(jax.random.normal(k_theta, new.theta.shape))
  return np.asarray(new.theta) - np.asarray(new.sigma) * z


def _rows_in(rows, table, tol=1e-4):
  """For each row, the index of the equal row of table (or -1)."""
  d = np.abs(rows[:, None, :] - table[None, :, :]).max(-1)
  return np.where(d.min(1) < tol, d.argmin(1), -1)


def test_ga_nonfinite_ranks_worst():
  P, n, sigma = 8, 4, 0.05
  ga = st.make_ga(st.GAConfig(dim=n, population=P, tournament=2, elite=2))
  params = st.GAParams(sigma=sigma, init_scale=20.0)  # spread-out genomes: parents identifiable
  state = ga.init(jax.random.key(0), params, np.zeros(n))
  genomes, state = ga.ask(jax.random.key(1), state, params)
  fitness = np.asarray(sphere(genomes))
  order = np.argsort(-fitness)
  b = order[0]
  bad = fitness.copy()
  bad[b] = np.nan
  bad[order[-1]] = np.inf  # +inf is not a winner either
  key = jax.random.key(2)
  new, m = ga.tell(key, genomes, jp.asarray(bad), state, params)
  g = np.asarray(genomes)
  np.testing.assert_allclose(new.population[0], g[order[1]], rtol=1e-6)  # elite: best finite
  np.testing.assert_allclose(new.population[1], g[order[2]], rtol=1e-6)
  src = _rows_in(_ga_parents(new, key, sigma, 2), g)
  assert (src >= 0).all() and not np.isin(src, [b, order[-1]]).any(), src
  assert float(m['best_so_far']) == pytest.approx(fitness[order[1]], rel=1e-6)
  np.testing.assert_allclose(new.best_genome, g[order[1]])
  assert int(m['nonfinite']) == 2 and float(m['best']) == pytest.approx(fitness[order[1]], rel=1e-6)

  # a generation whose only "better" values are NaN/inf keeps the record
  record, record_genome = float(new.best_fitness), np.asarray(new.best_genome)
  genomes2, new = ga.ask(jax.random.key(3), new, params)
  worse = np.full(P, record - 1.0, np.float32)
  worse[0], worse[1] = np.nan, np.inf
  new2, m2 = ga.tell(jax.random.key(4), genomes2, jp.asarray(worse), new, params)
  assert float(new2.best_fitness) == record and float(m2['best_so_far']) == record
  np.testing.assert_array_equal(new2.best_genome, record_genome)

  # all non-finite: no crash, record kept, every slot bred from the best-so-far genome
  key = jax.random.key(5)
  new3, m3 = ga.tell(key, genomes2, jp.full(P, jp.nan), new2, params)
  assert float(new3.best_fitness) == record and int(m3['nonfinite']) == P
  assert np.isnan(float(m3['best'])) and np.isnan(float(m3['mean']))
  np.testing.assert_allclose(new3.population[:2], np.broadcast_to(record_genome, (2, n)))
  np.testing.assert_allclose(_ga_parents(new3, key, sigma, 2),
                             np.broadcast_to(record_genome, (P - 2, n)), atol=1e-5)


def test_es_nonfinite_ranks_worst():
  lam, mu, n = 6, 2, 4
  es = st.make_es(st.ESConfig(dim=n, mu=mu, lam=lam))
  params = st.ESParams(sigma_init=0.05, sigma_min=0.01, sigma_max=0.1, init_scale=20.0)
  state = es.init(jax.random.key(0), params, np.zeros(n))
  genomes, state = es.ask(jax.random.key(1), state, params)
  g = np.asarray(genomes)
  fitness = np.asarray(sphere(genomes))
  order = np.argsort(-fitness)
  bad = fitness.copy()
  bad[order[0]] = np.nan
  bad[order[-1]] = np.inf  # +inf is a diverged rollout too, not a champion
  key = jax.random.key(2)
  new, m = es.tell(key, genomes, jp.asarray(bad), state, params)
  src = _rows_in(_es_parents(new, key), g)
  assert set(src.tolist()) <= {order[1], order[2]}, src  # the best two finite ones only
  assert float(m['best_so_far']) == pytest.approx(fitness[order[1]], rel=1e-6)
  np.testing.assert_allclose(new.best_genome, g[order[1]])

  # only one finite individual (< μ): it is the only parent
  one = np.full(lam, np.nan)
  one[order[3]] = fitness[order[3]]
  one[order[4]] = -np.inf
  new1, _ = es.tell(key, genomes, jp.asarray(one), state, params)
  np.testing.assert_array_equal(_rows_in(_es_parents(new1, key), g), order[3])

  # all NaN before any finite value: no crash, no best, finite offspring
  none, m0 = es.tell(key, genomes, jp.full(lam, jp.nan), state, params)
  assert float(none.best_fitness) == -np.inf and int(m0['nonfinite']) == lam
  assert np.isfinite(np.asarray(none.theta)).all() and np.isfinite(np.asarray(none.sigma)).all()

  # all NaN after a record: record kept, offspring bred from the best-so-far (θ, σ)
  genomes2, new = es.ask(key, new, params)
  key3 = jax.random.key(3)
  new3, m3 = es.tell(key3, genomes2, jp.full(lam, jp.nan), new, params)
  assert float(new3.best_fitness) == float(new.best_fitness)
  np.testing.assert_array_equal(new3.best_genome, new.best_genome)
  np.testing.assert_allclose(_es_parents(new3, key3), np.broadcast_to(new.best_genome, (lam, n)),
                             atol=1e-5)
  assert np.isnan(float(m3['best']))


# ---------------------------------------------------------------------------- σ and τ
def test_tau_formulas_n9360():
  p = st.es_params_ch4()
  assert float(st.tau(p, 9360)) == pytest.approx(0.5 / (2.0 * 9360 ** 0.5) ** 0.5, rel=1e-12)
  assert float(st.tau_prime(p, 9360)) == pytest.approx(2.5 / (2.0 * 9360) ** 0.5, rel=1e-12)
  assert float(st.tau(p, 9360)) == pytest.approx(0.0359448, abs=1e-7)
  assert float(st.tau_prime(p, 9360)) == pytest.approx(0.0182720, abs=1e-7)


def test_sigma_stays_in_bounds():
  lo, hi = 0.01, 0.05
  es = st.make_es(st.ESConfig(dim=4, mu=3, lam=12))
  params = st.ESParams(c=3.0, c_prime=3.0, sigma_init=0.03, sigma_min=lo, sigma_max=hi)

  @jax.jit
  def run(key):
    state = es.init(key, params, jp.zeros(4))

    def generation(state, key):
      k_ask, k_tell = jax.random.split(key)
      genomes, state = es.ask(k_ask, state, params)
      state, m = es.tell(k_tell, genomes, sphere(genomes), state, params)
      return state, (state.sigma.min(), state.sigma.max(), m['sigma_mean'])

    return jax.lax.scan(generation, state, jax.random.split(key, 20))[1]

  smin, smax, smean = (np.asarray(v) for v in run(jax.random.key(0)))
  assert smin.min() >= np.float32(lo) and smax.max() <= np.float32(hi)
  # the clip was exercised at both ends
  assert (smin == np.float32(lo)).any() and (smax == np.float32(hi)).any()
  assert ((smean >= lo) & (smean <= hi)).all()


def test_ch5_initial_sigma_uniform():
  config = st.es_config_ch5(4002)
  assert (config.mu, config.lam, config.dim) == (64, 192, 4002)
  state = st.make_es(config).init(jax.random.key(0), st.es_params_ch5(), jp.zeros(4002))
  s = np.asarray(state.sigma)
  assert s.shape == (192, 4002)
  assert s.min() >= 0.004 - 1e-7 and s.max() <= 0.006 + 1e-7
  assert s.min() < 0.0041 and s.max() > 0.0059 and abs(s.mean() - 0.005) < 1e-5
  s4 = np.asarray(st.make_es(st.es_config_ch4(10)).init(jax.random.key(0), st.es_params_ch4(),
                                                       jp.zeros(10)).sigma)
  np.testing.assert_array_equal(s4, np.float32(0.005))


def test_presets():
  c3 = st.ga_config_ch3(9360)
  assert (c3.dim, c3.population, c3.tournament, c3.elite) == (9360, 50, 2, 1)
  c4 = st.es_config_ch4(9360)
  assert (c4.mu, c4.lam) == (20, 64)
  p = st.es_params_ch4()
  assert (p.c, p.c_prime, p.sigma_init, p.sigma_min, p.sigma_max) == (0.5, 2.5, 0.005, 0.0005, 0.15)
  assert st.GAParams().sigma == 0.02


# ---------------------------------------------------------------------------- vmap, keys
def _short_run(strategy, generations=4):
  def run(key, params):
    k_init, key = jax.random.split(key)
    state = strategy.init(k_init, params, jp.ones(strategy.config.dim))

    def generation(state, key):
      k_ask, k_tell = jax.random.split(key)
      genomes, state = strategy.ask(k_ask, state, params)
      return strategy.tell(k_tell, genomes, sphere(genomes), state, params)

    return jax.lax.scan(generation, state, jax.random.split(key, generations))
  return run


def _assert_trees_close(a, b):
  jax.tree.map(lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-7), a, b)


ES_SMALL = st.make_es(st.ESConfig(dim=4, mu=3, lam=8))
ES_PARAMS = st.ESParams(sigma_init=0.1, sigma_max=0.15)


def test_vmap_over_trials_equals_loop():
  run = _short_run(ES_SMALL)
  keys = jax.random.split(jax.random.key(5), 3)
  batched = jax.jit(jax.vmap(run, in_axes=(0, None)))(keys, ES_PARAMS)
  single = jax.jit(run)
  for t in range(3):
    _assert_trees_close(jax.tree.map(lambda x: x[t], batched), single(keys[t], ES_PARAMS))
  assert not np.allclose(batched[0].theta[0], batched[0].theta[1])

  ga = st.make_ga(st.GAConfig(dim=4, population=8))
  run = _short_run(ga)
  batched = jax.jit(jax.vmap(run, in_axes=(0, None)))(keys, st.GAParams(sigma=0.1))
  for t in range(3):
    _assert_trees_close(jax.tree.map(lambda x: x[t], batched),
                        jax.jit(run)(keys[t], st.GAParams(sigma=0.1)))


def test_vmap_over_params_equals_separate_runs():
  run = jax.jit(_short_run(ES_SMALL))
  variants = [ES_PARAMS.replace(sigma_init=0.05, sigma_max=0.05), ES_PARAMS.replace(sigma_max=0.5)]
  stacked = jax.tree.map(lambda *v: jp.stack([jp.asarray(x, jp.float32) for x in v]), *variants)
  key = jax.random.key(6)
  swept = jax.jit(jax.vmap(_short_run(ES_SMALL), in_axes=(None, 0)))(key, stacked)
  for i, p in enumerate(variants):
    _assert_trees_close(jax.tree.map(lambda x: x[i], swept), run(key, p))
  # σ_max really binds in the first variant only
  assert float(swept[0].sigma[0].max()) <= 0.05 + 1e-7 < float(swept[0].sigma[1].max())


def test_same_key_same_result():
  run = jax.jit(_short_run(ES_SMALL))
  a, b = run(jax.random.key(8), ES_PARAMS), run(jax.random.key(8), ES_PARAMS)
  jax.tree.map(np.testing.assert_array_equal, a, b)
  c = run(jax.random.key(9), ES_PARAMS)
  assert not np.array_equal(a[0].theta, c[0].theta)


# ---------------------------------------------------------------------------- configs
@pytest.mark.parametrize('make, field', [
    (lambda: st.ESConfig(dim=4, mu=10, lam=5), 'ESConfig.mu'),
    (lambda: st.ESConfig(dim=4, mu=5, lam=5), 'ESConfig.mu'),
    (lambda: st.ESConfig(dim=0), 'ESConfig.dim'),
    (lambda: st.ESConfig(dim=4, mu=2.5), 'ESConfig.mu'),
    (lambda: st.GAConfig(dim=4, population=0), 'GAConfig.population'),
    (lambda: st.GAConfig(dim=4, population=4, tournament=5), 'GAConfig.tournament'),
    (lambda: st.GAConfig(dim=4, population=4, elite=4), 'GAConfig.elite'),
    (lambda: st.GAConfig(dim=4, population=4, elite=-1), 'GAConfig.elite'),
    (lambda: st.GAConfig(dim=True), 'GAConfig.dim'),
])
def test_bad_config_raises(make, field):
  with pytest.raises(ValueError, match=field):
    make()


def test_init_checks_mean_shape():
  with pytest.raises(ValueError, match='expected'):
    ES_SMALL.init(jax.random.key(0), ES_PARAMS, jp.zeros(5))
