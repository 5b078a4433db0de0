"""The evolution engine end to end on a tiny CPU scene: improvement, determinism, resume,
vmap over trials, NaN ranking, stages, presets against the thesis tables, CLI errors."""
from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json

import jax
import jax.numpy as jp
import mujoco
import numpy as np
import pytest

from mjxswarm.evo import evolve, strategies
from mjxswarm.evo import configs, program, seeding
from mjxswarm.analysis import torso
from mjxswarm.experiments import ch4, presets


def tiny_config(**kw) -> configs.EvolveConfig:
  stage = dataclasses.replace(ch4._exp0_stage('0-A'), generations=12, steps=40)  # pylint: disable=protected-access
  base = dict(name='tiny', stages=(stage,), controller='mlp', controller_kwargs=(('hidden', (16,)),),
              population=12, parents=4,
              strategy_params=strategies.ESParams(sigma_init=0.1, sigma_max=0.3),
              trials=2, chunk=4, seed=0)
  base.update(kw)
  return configs.EvolveConfig(**base)


EV = evolve.Evolver(tiny_config())
"""The compiled programs of tiny_config's shape, shared by this file's runs."""


@pytest.fixture(scope='module')
def run_a(tmp_path_factory):
  out = tmp_path_factory.mktemp('run_a')
  return EV.run(tiny_config(), out, progress=False), out


def read_csv(path):
  with open(path) as f:
    return list(csv.DictReader(f))


def test_short_evolution_improves_walking(run_a):
  result, out = run_a
  m = result.metrics[0]
  x_mean = m['terms']['x_final']['mean']           # (generations, trials)
  assert x_mean.shape == (12, 2)
  # averaged over the two trials: the population's mean x over the last three generations
  # exceeds that of the first three (seed 0 gives about +0.1 m; a broken selection ~0)
  assert x_mean[-3:].mean() > x_mean[:3].mean() + 0.03, x_mean
  total_mean = m['strategy']['mean']
  assert total_mean[-3:].mean() > total_mean[:3].mean()
  # the run directory holds what the CLI promises
  for name in ('config.json', 'metrics.csv', 'checkpoint.msgpack', 'checkpoint.json',
               'best_genomes.npy', 'fitness.png', 'summary.json'):
    assert (out / name).exists(), name
  rows = read_csv(out / 'metrics.csv')
  assert len(rows) == 12 * 2
  for col in ('best', 'mean', 'std', 'f1_mean', 'f1_std', 'f1_best', 'delta3_mean', 'x_final_best'):
    assert col in rows[0]
  assert np.load(out / 'best_genomes.npy').shape == (2, result.states[0].theta.shape[-1])
  # the one stage program (3 chunks of 4 generations) was compiled once, and its time is recorded;
  # the rate is that of the later two chunks, the first chunk's excess is the warm-up, and
  # compilation, warm-up and the 12 generations at that rate fit in the call's wall time
  summary = json.loads((out / 'summary.json').read_text())
  compile_s = summary['compile_s']
  assert len(compile_s) == 1 and compile_s[0] > 0, compile_s
  assert summary['warmup_s'] >= 0 and summary['generation_s'] > 0, summary
  assert compile_s[0] + summary['warmup_s'] + 12 * summary['generation_s'] <= summary['wall_s'], summary


def test_same_seed_same_run_and_resume_equals_uninterrupted(run_a, tmp_path):
  result, out_a = run_a
  again = EV.run(tiny_config(), tmp_path / 'b', progress=False)
  jax.tree.map(np.testing.assert_array_equal, result.metrics, again.metrics)
  # stop after 4 generations (one chunk), resume, compare with the uninterrupted run
  out_c = tmp_path / 'c'
  part = EV.run(tiny_config(), out_c, progress=False, stop_after=4)
  assert json.loads((out_c / 'checkpoint.json').read_text()) == dict(stage=0, generation=4)
  summary = json.loads((out_c / 'summary.json').read_text())
  assert (summary['generations_done'], summary['generations']) == (4, 12)
  assert summary['environment']['physics_backend'] == 'jax'
  assert summary['environment']['versions']['mujoco'] == mujoco.__version__
  assert summary['compile_s'] == []  # the Evolver kept run_a's program: nothing compiled again
  assert summary['warmup_s'] == 0.0  # nor run for the first time: no warm-up
  # a time limit is a deadline checked before each chunk: 0 s still runs one chunk
  out_d = tmp_path / 'd'
  EV.run(tiny_config(), out_d, progress=False, time_limit_s=0.0)
  assert json.loads((out_d / 'checkpoint.json').read_text()) == dict(stage=0, generation=4)
  assert len(read_csv(out_c / 'metrics.csv')) == 4 * 2
  rest = EV.run(tiny_config(), out_c, progress=False, resume=True)
  jax.tree.map(np.testing.assert_array_equal, jax.device_get(result.states[0]), jax.device_get(rest.states[0]))
  assert read_csv(out_c / 'metrics.csv') == read_csv(out_a / 'metrics.csv')
  del part
  # a different seed gives a different run
  other = EV.run(tiny_config(seed=1), None, progress=False)
  assert not np.array_equal(other.metrics[0]['strategy']['best'], result.metrics[0]['strategy']['best'])


def _with_generations(n: int) -> configs.EvolveConfig:
  config = tiny_config()
  return dataclasses.replace(config, stages=(dataclasses.replace(config.stages[0], generations=n),))


def test_resume_may_change_the_generation_budget(run_a, tmp_path):
  """A run stopped at generation 4 of 12 resumed with 8 generations ends at 8, bit for bit the
  first 8 generations of the uninterrupted 12; resumed again with 12 it continues to 12 and
  equals the uninterrupted run.  A budget below the generation reached is refused, naming it."""
  result, out_a = run_a
  out = tmp_path / 'run'
  EV.run(tiny_config(), out, progress=False, stop_after=4)
  with pytest.raises(ValueError, match='generations 2 is below the 4 that .* has reached; allowed: 4 or more'):
    EV.run(_with_generations(2), out, progress=False, resume=True)
  before = json.loads((out / 'summary.json').read_text())
  EV.run(_with_generations(4), out, progress=False, resume=True)  # ends the run where it stands
  summary = json.loads((out / 'summary.json').read_text())
  assert (summary['generations_done'], summary['generations']) == (4, 4)
  assert summary['generation_s'] == before['generation_s']  # nothing ran: the last timings stay
  EV.run(_with_generations(8), out, progress=False, resume=True)
  summary = json.loads((out / 'summary.json').read_text())
  assert (summary['generations_done'], summary['generations']) == (8, 8)
  assert json.loads((out / 'config.json').read_text())['generations'] == 8
  assert read_csv(out / 'metrics.csv') == read_csv(out_a / 'metrics.csv')[: 8 * 2]
  rest = EV.run(tiny_config(), out, progress=False, resume=True)
  assert read_csv(out / 'metrics.csv') == read_csv(out_a / 'metrics.csv')
  jax.tree.map(np.testing.assert_array_equal, jax.device_get(result.states[0]), jax.device_get(rest.states[0]))


def test_resume_refuses_a_different_config(run_a):
  _, out = run_a
  with pytest.raises(ValueError, match='differs from this configuration'):
    evolve.evolve(tiny_config(population=10), out, resume=True, progress=False)


@pytest.fixture(scope='module')
def one_generation():
  config = tiny_config()
  prog = EV.stage(0)[0]
  params = configs.default_params(config)
  return config, prog, params, jax.jit(prog.generation)


def test_vmap_over_trials_equals_a_loop(run_a, one_generation):
  result, _ = run_a
  config, prog, params, gen = one_generation
  key = jax.random.key(config.seed)
  states = jax.jit(prog.init)(key, params)
  for t in range(config.trials):
    state = jax.tree.map(lambda x: x[t], states)
    for g in range(2):
      state, metrics = gen(state, prog.generation_key(key, t, g), params)
      np.testing.assert_allclose(np.asarray(metrics['strategy']['best']),
                                 result.metrics[0]['strategy']['best'][g, t], rtol=1e-6)
      np.testing.assert_allclose(np.asarray(metrics['terms']['x_final']['mean']),
                                 result.metrics[0]['terms']['x_final']['mean'][g, t], atol=2e-4)


def test_nan_individual_ranks_worst(one_generation):
  config, prog, params, gen = one_generation
  key = jax.random.key(0)
  state = jax.tree.map(lambda x: x[0], jax.jit(prog.init)(key, params))
  # individual 0 has a NaN weight: its actions, physics and fitness are NaN
  state = state.replace(theta=state.theta.at[0, 5].set(jp.nan))
  new, metrics = gen(state, prog.generation_key(key, 0, 0), params)
  assert int(metrics['strategy']['nonfinite']) >= 1
  assert np.isfinite(float(metrics['strategy']['best_so_far']))
  assert np.isfinite(np.asarray(new.theta)).all()          # never chosen as a parent
  assert np.isfinite(np.asarray(new.best_genome)).all()
  assert float(metrics['terms']['physics_ok']['mean']) < 1.0  # the physics flag saw it


@pytest.mark.slow
def test_two_stages_continue_the_population(tmp_path, monkeypatch):
  from mjxswarm import runio

  s0 = dataclasses.replace(ch4._exp0_stage('0-A'), generations=3, steps=25)  # pylint: disable=protected-access
  s1 = dataclasses.replace(ch4._exp0_stage('0-B'), name='second', generations=2, steps=50)  # pylint: disable=protected-access
  config = tiny_config(stages=(s0, s1), chunk=3)
  asked, more = [], runio.Runner.more
  monkeypatch.setattr(runio.Runner, 'more', lambda self, *a: asked.append(a) or more(self, *a))
  result = evolve.evolve(config, tmp_path, progress=False)
  # the deadline's view of each chunk: the second stage's first one does 2 x 50 control steps
  # per scene against the last one's 3 x 25, and has its program still to compile
  assert [(pytest.approx(scale), compiles) for scale, compiles in asked] == [(1.0, True), (4 / 3, True)]
  assert [int(x) for x in np.asarray(result.states[1].generation)] == [5, 5]  # counter carries on
  m1 = result.metrics[1]['strategy']
  # the second stage's best-so-far starts afresh (its fitness is not comparable)
  np.testing.assert_array_equal(m1['best_so_far'][0], m1['best'][0])
  rows = read_csv(tmp_path / 'metrics.csv')
  assert sorted({(int(r['stage']), int(r['generation'])) for r in rows}) == \
      [(0, 0), (0, 1), (0, 2), (1, 3), (1, 4)]


# ----------------------------------------------------------------------------- presets, CLI
def run_cli(*argv):
  """``mjxswarm.cli.main(argv)`` in this process (a subprocess per call costs ~7 s of imports;
  the subprocess entry point itself is tested in test_cli.py): (code, out, err)."""
  from mjxswarm import cli
  out, err = io.StringIO(), io.StringIO()
  with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
    try:
      code = cli.main(list(argv))
    except SystemExit as e:
      code = e.code
  return code, out.getvalue(), err.getvalue()


def test_cli_resume_of_a_run_begun_from_a_genome_keeps_its_stages(tmp_path):
  """A run begun with --init-genome/--init-from has only the preset's later stages; --resume
  alone rebuilds that configuration (from the run's config.json), not the seeded one, which
  check_resume would refuse.  (The end-to-end resume is test_same_seed_same_run_...; this
  checks the choice of stages without compiling.)"""
  import argparse
  from mjxswarm import cli, runio
  args = argparse.Namespace(out=str(tmp_path), preset='ch4-exp1', setting='1-A')
  assert cli._begun_seeded(args, presets)                  # no config.json: the preset as is
  (tmp_path / 'checkpoint.json').write_text('{}')
  for seeded in (False, True):
    config = presets.preset('ch4-exp1', '1-A', seeded=seeded)
    (tmp_path / 'config.json').write_text(json.dumps(runio.as_json(config.facts())))
    assert cli._begun_seeded(args, presets) == seeded
    assert len(config.stages) == (2 if seeded else 1)
    # the configuration --resume now builds is the one the run began with
    runio.check_resume(tmp_path, runio.as_json(
        presets.preset('ch4-exp1', '1-A', seeded=cli._begun_seeded(args, presets)).facts()), True)


def test_cli_resume_continues_the_recipe_the_run_was_begun_with(tmp_path):
  """--resume rebuilds the run's configuration from its recipe.json, so a staged run begun
  with per-stage generations and a reduced T resumes without repeating them (the preset's
  1000-generation stages would be refused by the resume check); this command's items come
  after the recipe's, so they win; another preset or setting is refused.  No compile."""
  from mjxswarm.experiments import recipes
  begun = ('stage0.generations=10', 'stage1.generations=10', 'stage2.generations=20', 'steps=40')
  recipes.Recipe('evolve', 'ch5-path', '3', begun, seeded=False).save(tmp_path)
  config = recipes.Recipe('evolve', 'ch5-path', '3', seeded=False).resumed(tmp_path).config()
  assert [st.generations for st in config.stages] == [10, 10, 20] and config.stages[-1].steps == 40
  later = recipes.Recipe('evolve', 'ch5-path', '3', ('steps=30',), seeded=False).resumed(tmp_path)
  assert later.config().stages[-1].steps == 30 and later.overrides[:4] == begun
  fresh = recipes.Recipe('evolve', 'ch5-path', '3', seeded=False)
  assert fresh.resumed(tmp_path / 'elsewhere') == fresh  # no recipe.json there: this one alone
  with pytest.raises(ValueError, match=r'was begun as ch5-path --setting 3; this command names ch5-path --setting 2'):
    recipes.Recipe('evolve', 'ch5-path', '2', seeded=False).resumed(tmp_path)
  # --generations N of a run begun with per-stage lengths is the new total: the last stage gets
  # what the earlier ones leave
  longer = recipes.Recipe('evolve', 'ch5-path', '3', ('generations=60',), seeded=False).resumed(tmp_path, 60)
  assert [st.generations for st in longer.config().stages] == [10, 10, 40] and longer.config().generations == 60
  with pytest.raises(ValueError, match=r'--generations: 20 does not reach the last stage.*allowed: more than 20'):
    recipes.Recipe('evolve', 'ch5-path', '3', ('generations=20',), seeded=False).resumed(tmp_path, 20)
  # a run begun with --generations N (every stage N) resumes with the same N as it began
  recipes.Recipe('evolve', 'ch5-path', '3', ('generations=5', 'steps=40'), seeded=False).save(tmp_path)
  same = recipes.Recipe('evolve', 'ch5-path', '3', ('generations=5',), seeded=False).resumed(tmp_path, 5)
  assert [st.generations for st in same.config().stages] == [5, 5, 5]


def info(*args):
  code, out, err = run_cli('info', *args, '--json')
  assert code in (0, None), err
  return json.loads(out)


def test_ch4_presets_match_tables_4_1_and_b_1():
  table_4_1 = dict(parents=20, population=64, sigma_init=0.005, sigma_min=0.0005, sigma_max=0.15,
                   generations=1000, c=0.5, c_prime=2.5)
  table_b_1 = {  # parameter: (Exp-0, Exp-1)
      'steps': (5000, 5000), 'robots': (1, 10), 'c1': (1.0, 1.0), 'c2': (1e-3, 0.01),
      'x_target': ([1000, 0, 0], [1000, 0, 0]), 'alpha': (0.5, 0.5), 'x_limit': (80.0, 80.0),
      'k_forward': (1.0, 1.0), 'k_legs': (1.0, 1.0), 'c3': (200.0, 200.0), 'beta': (4.0, 4.0),
      'posture': ({'c4': 10.0, 'c5': 1.5e-4, 'gamma': 2.0, 'a': 0.7, 'b': 0.9},) * 2,
      'height': ({'c4': 300.0, 'c5': 2e-3, 'gamma': 2.0, 'a': 0.66, 'b': 0.94},) * 2,
      'reversal': ({'c4': 4e11, 'c5': 8e-8, 'gamma': 6.0, 'a': 1.1, 'b': 0.9},) * 2,
      'rho': (0.6, 0.6), 'follow_x': (None, 40.0), 'evaluations': (1, 1), 'k1': (3190.7, 3190.7),
      'k2': (0.0, 4e-4),
  }
  for col, (name, setting) in enumerate((('ch4-exp0', '0-C'), ('ch4-exp1', '1-B'))):
    d = info(name, '--setting', setting)
    assert d['obs_size'] == 56 and d['genome_size'] == 9360
    assert d['population'] == table_4_1['population'] and d['parents'] == table_4_1['parents']
    sp = d['strategy_params']
    for k in ('sigma_init', 'sigma_min', 'sigma_max', 'c', 'c_prime'):
      assert sp[k] == pytest.approx(table_4_1[k]), k
    stage = d['stages'][-1]
    # 1-B: 1100, "to equalize the computational cost" with 1-A/1-C's 0-C stage (§4.3.2)
    assert stage['generations'] == table_4_1['generations'] + (100 if setting == '1-B' else 0)
    fp = stage['fitness_params']
    flat = dict(fp, **fp['delta'], steps=stage['steps'], robots=stage['robots'],
                evaluations=stage['evaluations'])
    for k, v in table_b_1.items():
      if v[col] is not None:
        assert flat[k] == pytest.approx(v[col]), (name, k)
    assert d['robots'] == table_b_1['robots'][col]
  # 1-A runs Exp-0 setting 0-C first and continues from its population; 1-C has K_2 = 0
  d = info('ch4-exp1', '--setting', '1-A')
  assert [s['name'] for s in d['stages']] == ['exp0-0-C', 'exp1-1-A']
  assert info('ch4-exp1', '--setting', '1-C')['stages'][-1]['fitness_params']['k2'] == 0.0
  assert info('ch4-exp0', '--setting', '0-A')['stages'][0]['fitness_params']['use_gate'] == 0.0


@pytest.mark.parametrize('args,needle', [
    (['ch4-exp0', '--set', 'bogus=1'], 'bogus'),
    (['ch4-exp0', '--setting', '0-X'], "allowed: ['0-A', '0-B', '0-C']"),
    (['ch4-exp0', '--set', 'es.sigma_maxx=0.1'], 'sigma_max'),
    (['ch4-exp0', '--set', 'population=10'], 'mu < lam'),
    (['nope'], 'unknown preset'),
])
def test_evolve_cli_rejects_bad_input_before_compiling(args, needle, tmp_path):
  code, _, err = run_cli('evolve', *args, '--out', str(tmp_path / 'x'))
  assert code == 2, err
  assert needle in err
  assert not (tmp_path / 'x').exists()


def test_optional_string_fields_take_text_overrides():
  # `evolve --impl warp` becomes `--set physics.impl=warp`; physics.impl defaults to None
  config = configs.apply_overrides(ch4.ch4_exp0('0-C'), ['physics.impl=jax', 'steps=7'])
  assert [s.physics.impl for s in config.stages] == ['jax']
  assert config.stages[0].steps == 7
  with pytest.raises(ValueError, match='impl'):
    configs.apply_overrides(ch4.ch4_exp0('0-C'), ['physics.impl=cuda'])


def test_population_from_genomes_centres_every_trial_on_its_genome(run_a):
  config = tiny_config()
  result, out = run_a
  saved = np.load(out / 'best_genomes.npy')
  dim = config.make_controller().genome_size
  assert saved.shape == (config.trials, dim)
  state = seeding.population_from_genomes(config, saved)
  sigma = strategies.ESParams(sigma_init=0.1, sigma_max=0.3).sigma_init
  theta = np.asarray(state.theta)                      # (trials, λ, dim)
  assert theta.shape == (config.trials, config.population, dim)
  for t in range(config.trials):
    # every individual is the saved genome plus σ_init-sized noise, not the random init
    dev = (theta[t] - saved[t]) / sigma
    assert abs(dev.mean()) < 0.05 and 0.9 < dev.std() < 1.1
    np.testing.assert_array_equal(np.asarray(state.best_genome[t]), saved[t])
  one = seeding.population_from_genomes(config, saved[1])  # one genome for all trials
  np.testing.assert_array_equal(np.asarray(one.best_genome), np.stack([saved[1]] * config.trials))
  # a run started there is better from its first generation than a fresh run's first one
  seeded = EV.run(dataclasses.replace(config, stages=(dataclasses.replace(config.stages[0], generations=4),)),
                         None, progress=False, init_state=one)
  fresh_first = result.metrics[0]['strategy']['best'][0]
  assert np.nanmax(seeded.metrics[0]['strategy']['best'][0]) > np.nanmax(fresh_first)
  with pytest.raises(ValueError, match=r'expected \(%d,\)' % dim):
    seeding.population_from_genomes(config, saved[:, :10])
  with pytest.raises(ValueError, match='3 rows for 2 trials'):
    seeding.population_from_genomes(config, np.concatenate([saved, saved[:1]]))


def test_evolve_cli_rejects_a_bad_init_genome_before_compiling(tmp_path):
  np.save(tmp_path / 'g.npy', np.zeros((2, 5), np.float32))
  np.save(tmp_path / 'h.npy', np.zeros((2, 9360), np.float32))
  for spec, needle in ((f'{tmp_path}/g.npy', 'expected (9360,)'), (f'{tmp_path}/g.npy:7', "row '7': allowed 0..1"),
                       (f'{tmp_path}/g.npy:0,9', "row '0,9': allowed 0..1, or a comma list"),
                       (f'{tmp_path}/h.npy:0,1,0', '3 rows for 5 trials'),
                       (f'{tmp_path}/missing.npy', 'No such file')):
    code, _, err = run_cli('evolve', 'ch4-exp0', '--init-genome', spec, '--out', str(tmp_path / 'x'))
    assert code == 2, err
    assert needle in err and '--init-genome' in err
    assert not (tmp_path / 'x').exists()


# ----------------------------------------------------------------------------- sweeps
def test_sweep_runs_each_trial_with_its_point(run_a, tmp_path):
  """A sweep over K1 vmapped over trials, in the program run_a compiled: trial 0 (K1 as run_a)
  is run_a's trial 0; trial 1 (K1 × 3) evolves exactly as run_a's trial 1, since the ES ranks
  by order, with every fitness × 3; the run directory labels every row."""
  base, out_a = run_a
  k1 = tiny_config().stages[0].fitness_params.k1
  cfg = tiny_config(sweep=(('fitness.k1', (str(k1), str(3 * k1))),))
  assert [p for p, _ in configs.sweep_points(cfg)] == [{'fitness.k1': str(k1)}, {'fitness.k1': str(3 * k1)}]
  assert configs.trial_config(cfg, 1).stages[0].fitness_params.k1 == 3 * k1
  swept = EV.run(cfg, tmp_path / 'sweep', progress=False)
  a, b = base.metrics[0]['strategy'], swept.metrics[0]['strategy']
  for name, scale in (('best', 3.0), ('mean', 3.0), ('sigma_mean', 1.0)):
    np.testing.assert_allclose(b[name][:, 0], a[name][:, 0], rtol=1e-5, err_msg=name)
    np.testing.assert_allclose(b[name][:, 1], scale * a[name][:, 1], rtol=1e-4, err_msg=name)
  np.testing.assert_allclose(swept.metrics[0]['terms']['x_final']['best'],
                             base.metrics[0]['terms']['x_final']['best'], rtol=1e-5)
  rows = read_csv(tmp_path / 'sweep' / 'metrics.csv')
  assert [r['sweep'] for r in rows[:2]] == [f'fitness.k1={k1}', f'fitness.k1={3 * k1}']
  assert 'sweep' not in read_csv(out_a / 'metrics.csv')[0]
  assert (tmp_path / 'sweep' / 'fitness.png').stat().st_size > 10_000  # curves per point
  facts = json.loads((tmp_path / 'sweep' / 'config.json').read_text())
  assert facts['sweep'] == {'fitness.k1': [str(k1), str(3 * k1)]}
  with pytest.raises(ValueError, match='trial_config'):
    program.replay(cfg, np.zeros(swept.states[0].theta.shape[-1]), jax.random.key(0))


def test_every_sweep_point_starts_from_the_earlier_runs_population(run_a):
  """--init-from into a sweep (Ch4 1-A and 1-C as one program from one 0-C run): point p's
  trial i starts from the earlier run's trial i; other trial counts are refused, naming them."""
  _, out_a = run_a
  k1 = tiny_config().stages[0].fitness_params.k1
  saved = seeding.load_population(out_a, tiny_config())
  cfg = tiny_config(trials=4, sweep=(('fitness.k1', (str(k1), str(3 * k1))),))
  state = seeding.load_population(out_a, cfg)
  theta, sigma = np.asarray(state.theta), np.asarray(state.sigma)
  assert theta.shape[0] == 4
  for p in range(2):
    np.testing.assert_array_equal(theta[2 * p:2 * p + 2], np.asarray(saved.theta))
    np.testing.assert_array_equal(sigma[2 * p:2 * p + 2], np.asarray(saved.sigma))
  assert not np.array_equal(theta[0], theta[1])  # the trials are the earlier run's two
  with pytest.raises(ValueError, match=r'it has 2 trials, this run 6 \(3 per sweep point\)'):
    seeding.load_population(out_a, tiny_config(trials=6, sweep=cfg.sweep))
  with pytest.raises(ValueError, match='it has 2 trials, this run 4;'):
    seeding.load_population(out_a, tiny_config(trials=4))
  # picked trials of the earlier run (one sweep point of it), in the order given
  picked = seeding.load_population(out_a, tiny_config(trials=1), [1])
  np.testing.assert_array_equal(np.asarray(picked.theta)[0], np.asarray(saved.theta)[1])
  two = seeding.load_population(out_a, tiny_config(), [1, 0])
  np.testing.assert_array_equal(np.asarray(two.theta), np.asarray(saved.theta)[::-1])
  with pytest.raises(ValueError, match=r'trials \[2\]; allowed 0..1'):
    seeding.load_population(out_a, tiny_config(), [2])
  from mjxswarm import cli
  assert cli._init_from('runs/a:3,4') == ('runs/a', [3, 4]) and cli._init_from('runs/a') == ('runs/a', None)
  assert cli._init_from('C:/runs/a') == ('C:/runs/a', None)


def test_sweep_of_strategy_params_reaches_each_trials_population():
  """σ_init swept over trials: each trial's first population has its own step sizes, from
  a fresh init and from given genomes alike."""
  cfg = tiny_config(trials=4, sweep=(('es.sigma_init', ('0.05', '0.2')),))
  params = configs.trial_params(cfg)
  assert params.per_trial and params.strategy.sigma_init.shape == (4,)
  prog, cache = evolve.Evolver(cfg).stage(0)
  state = cache['init'](jax.random.key(0), params)
  dim = state.theta.shape[-1]
  fresh = seeding.population_from_genomes(cfg, np.zeros((4, dim)))
  for st in (state, fresh):
    sigma = np.asarray(st.sigma).reshape(4, -1).mean(axis=1)
    np.testing.assert_allclose(sigma, [0.05, 0.05, 0.2, 0.2], rtol=0.05)
  spread = np.asarray(fresh.theta).reshape(4, -1).std(axis=1)  # θ = 0 + σ_init ⊙ N(0, I)
  np.testing.assert_allclose(spread, [0.05, 0.05, 0.2, 0.2], rtol=0.1)


@pytest.mark.parametrize('sweep, trials, match', [
    ((('steps', ('10', '20')),), 2, 'only vary es'),
    ((('fitness.nope', ('1', '2')),), 2, 'nope'),
    ((('es.sigma_init', ('0.1', 'abc')),), 2, 'sigma_init'),
    ((('es.sigma_init', ('0.1', '0.2', '0.3')),), 4, 'multiple of 3'),
    ((('es.sigma_init', ()),), 2, 'at least one value'),
])
def test_sweep_errors_name_the_field_before_compiling(sweep, trials, match):
  with pytest.raises(ValueError, match=match):
    tiny_config(sweep=sweep, trials=trials)


def test_cli_sweep_error_exits_before_compiling(tmp_path):
  code, _, err = run_cli('evolve', 'ch4-exp0', '--setting', '0-C', '--sweep', 'steps=10,20',
                         '--out', str(tmp_path / 'x'), '--no-progress')
  assert code == 2
  assert 'argument --sweep' in err and 'steps' in err
  assert not (tmp_path / 'x').exists()


@pytest.mark.slow
def test_tripod_genome_walks_forward_on_the_flat_field_with_a_steady_torso():
  """The hand-set Elman tripod, in Exp-0's own scene, sensors and controller, walks > 3 m
  along +x in 10 s with the torso within the hand tripod's yardstick (roll SD <= 3.5°, pitch
  SD <= 5.5° after the first 2 s), its torso up and δ1 (walking towards its front) > 0.8."""
  config = configs.apply_overrides(presets.preset('ch4-exp0', '0-C'),
                                  ['trials=1', 'steps=300', 'physics.impl=jax'])
  genome = seeding.tripod_genome(config)
  qpos, _, terms, flags = program.replay(config, genome, jax.random.key(0))
  assert flags == 0
  st = torso.torso_stats(qpos, skip=60)
  assert st['x_end'] > 3.0, st
  assert st['roll_sd_deg'] < 3.5 and st['pitch_sd_deg'] < 5.5, st
  assert np.all(qpos[:, 2] > 0.1)  # the torso stays up on its legs
  assert terms['delta1'] > 0.8      # walking towards its front
  assert terms['total'] > 0.0


@pytest.mark.slow
def test_steering_tripod_genome_turns_to_plus_x_and_lights_its_leds():
  """The steering seed (``steer=0.5, leds=True``, docs/data/elman_tripod_steer_genome.npy),
  started facing 2.5 rad (143°) from +x in Exp-0's scene, turns to within 20° of +x in 5 s,
  stays within 25° and walks along +x, torso up, with both LEDs lit throughout.  (The plain
  seed keeps its start heading: docs/results/ch4.md, Exp-1 from the steering seed.)"""
  config = configs.apply_overrides(presets.preset('ch4-exp0', '0-C'),
                                  ['trials=1', 'steps=240', 'physics.impl=jax',
                                   'scene.placement.heading=2.5'])
  steer = seeding.tripod_genome(config, steer=0.5, leds=True)
  qpos, leds, _, flags = program.replay(config, steer, jax.random.key(0))
  assert flags == 0
  heading = torso.torso_heading(qpos)
  assert heading[0] == pytest.approx(np.degrees(2.5), abs=1.0)
  assert np.abs(heading[150:]).max() < 25.0, np.abs(heading[150:]).max()
  assert qpos[-1, 0] - qpos[150, 0] > 1.0       # 3 s walking along +x
  assert np.all(qpos[:, 2] > 0.1)
  assert leds[1:].all()


def test_tripod_genome_needs_an_elman_network():
  config = dataclasses.replace(presets.preset('ch4-exp0', '0-C'), controller='mlp',
                               controller_kwargs=())
  with pytest.raises(ValueError, match='EvolveConfig.controller'):
    seeding.tripod_genome(config)


def test_torso_roll_pitch_is_the_sensors_definition():
  """Replay statistics use the sensors' roll and pitch (about the robot's front, nose up)."""
  from mjxswarm.sim import sensors
  rng = np.random.default_rng(0)
  quats = rng.normal(size=(50, 4))
  quats /= np.linalg.norm(quats, axis=1, keepdims=True)
  mats = np.stack([np.zeros(9) for _ in quats])
  for m, q in zip(mats, quats):
    mujoco.mju_quat2Mat(m, q)
  want = np.degrees(np.asarray(sensors.roll_pitch_of(mats.reshape(-1, 3, 3))))
  qpos = np.concatenate([np.zeros((50, 3)), quats, np.zeros((50, 12))], axis=1)
  np.testing.assert_allclose(torso.torso_roll_pitch(qpos), want, atol=1e-4)
  # the second robot of a scene: its free joint's qpos starts at 19 (7 + 12 joints of the first)
  two = np.concatenate([np.zeros((50, 19)), qpos], axis=1)
  np.testing.assert_allclose(torso.torso_roll_pitch(two, root=19), want, atol=1e-4)
  assert torso.torso_stats(two, root=19)['roll_sd_deg'] == pytest.approx(want[:, 0].std(), abs=1e-3)
  # a 10° turn about the robot's front (body +y) is roll; about its right (+x), nose up, pitch
  half = np.radians(10.0) / 2
  about_y = np.r_[0, 0, 0, np.cos(half), 0, np.sin(half), 0]
  about_x = np.r_[0, 0, 0, np.cos(half), np.sin(half), 0, 0]
  np.testing.assert_allclose(torso.torso_roll_pitch(np.stack([about_y, about_x])),
                             [[10.0, 0.0], [0.0, 10.0]], atol=1e-6)
  # the front is the body's +y: 90° with no turn, 90° + 30° after a 30° turn about +z
  about_z = np.r_[0, 0, 0, np.cos(np.radians(15)), 0, 0, np.sin(np.radians(15))]
  np.testing.assert_allclose(torso.torso_heading(np.stack([np.r_[0, 0, 0, 1, 0, 0, 0], about_z])),
                             [90.0, 120.0], atol=1e-6)


@pytest.mark.parametrize('name, kw', [('elman_tripod_genome.npy', {}),
                                      ('elman_tripod_steer_genome.npy', dict(steer=0.5, leds=True))])
def test_tripod_genome_is_the_stored_seed(name, kw):
  """seeding.tripod_genome rebuilds the stored seeds from the preset alone:
  docs/data/elman_tripod_genome.npy (the seed of Exp-0 from the hand-set Elman tripod) and
  elman_tripod_steer_genome.npy (the seed of Exp-1 from the steering seed; docs/results/ch4.md)."""
  import pathlib
  stored = np.load(pathlib.Path(__file__).parents[1] / 'docs' / 'data' / name)
  np.testing.assert_allclose(seeding.tripod_genome(presets.preset('ch4-exp0', '0-C'), **kw),
                             stored, rtol=0, atol=1e-6)


def test_without_live_progress_the_run_program_holds_no_host_callback():
  """JAX's persistent compilation cache (``--compile-cache``) skips programs with host
  callbacks: an Evolver built with ``live_progress=False`` (``--no-progress``, or any run with
  ``--compile-cache``) lowers its chunk without one; the live one calls back every generation."""
  params = configs.trial_params(tiny_config())
  key = jax.random.key(0)

  def hlo(live):
    prog, cache = (EV if live else evolve.Evolver(tiny_config(), live_progress=False)).stage(0)
    state = jax.eval_shape(prog.init, key, params)
    return cache['run'].lower(state, jax.numpy.int32(0), 2, key, params).as_text()

  assert 'callback' in hlo(True)
  assert 'callback' not in hlo(False)


def _resumable(run_dir, facts):
  from mjxswarm import runio
  (run_dir / 'checkpoint.json').write_text('{}')
  (run_dir / 'config.json').write_text(json.dumps(runio.as_json(facts)))


def test_resume_refuses_another_robot(tmp_path):
  """config.json records every stage's robot, so resuming a ramp run without the ramp (or
  with another one) is refused, not continued on another body (no compilation)."""
  from mjxswarm import runio
  ramp = configs.apply_overrides(presets.preset('ch3-step', 'C', seeded=False), ['scene.robot.ramp=0.3'])
  bare = presets.preset('ch3-step', 'C', seeded=False)
  assert runio.as_json(ramp.facts())['stages'][0]['robot']['ramp'] == 0.3
  _resumable(tmp_path, ramp.facts())
  runio.check_resume(tmp_path, runio.as_json(ramp.facts()), True)
  with pytest.raises(ValueError, match='differs from this configuration'):
    runio.check_resume(tmp_path, runio.as_json(bare.facts()), True)


def test_resume_of_a_config_without_robot_facts_says_what_it_cannot_check(tmp_path, capsys):
  """A config.json written before the stages' ``robot`` field: the same configuration resumes,
  naming the fields it could not check, and config.json gets them; any other difference is
  still refused."""
  from mjxswarm import runio
  facts = runio.as_json(presets.preset('ch3-step', 'C', seeded=False).facts())
  old = json.loads(json.dumps(facts))
  for stage in old['stages']:
    del stage['robot']
  _resumable(tmp_path, old)
  other = runio.as_json(configs.apply_overrides(presets.preset('ch3-step', 'C', seeded=False), ['steps=100']).facts())
  with pytest.raises(ValueError, match='differs from this configuration'):
    runio.check_resume(tmp_path, other, True)
  runio.check_resume(tmp_path, facts, True)
  assert 'predates the fields stages[0].robot; they are not checked' in capsys.readouterr().err
  assert json.loads((tmp_path / 'config.json').read_text()) == facts
  # the same with a new generation budget (--resume --generations N), as a resume does it
  _resumable(tmp_path, old)
  (tmp_path / 'checkpoint.json').write_text(json.dumps({'stage': 0, 'generation': 40}))
  longer = runio.as_json(configs.apply_overrides(presets.preset('ch3-step', 'C', seeded=False), ['generations=2000']).facts())
  evolve._accept_new_budget(tmp_path, longer)
  runio.check_resume(tmp_path, longer, True)
  err = capsys.readouterr().err
  assert 'continues with 2000 generations (was 1000)' in err and 'predates the fields stages[0].robot' in err
  assert json.loads((tmp_path / 'config.json').read_text()) == longer
