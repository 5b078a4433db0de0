"""The Ch7 swarm task under PPO on a tiny CPU scene: env protocol, episodes, training runs,
resume equals uninterrupted, same seed same run, the ch7-line preset."""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import os

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm import runio
from mjxswarm.sim import physics
from mjxswarm.rl import evaluation, ppo, rewards, swarm_env, train
from mjxswarm.experiments import ch7


def tiny_task(**kw):
  base = dict(scene=swarm_env.ch7_scene(2), episode_steps=6, setting='D')
  base.update(kw)
  return swarm_env.SwarmTask(**base)


def _physics(impl):
  return dataclasses.replace(physics.PhysicsConfig(), impl=impl)


WARP = pytest.param('warp', marks=[pytest.mark.slow, pytest.mark.warp, pytest.mark.skipif(
    not physics.warp_available(), reason='warp-lang not installed')])


@pytest.mark.parametrize('impl', ['jax', WARP])
def test_swarm_env_protocol_and_episodes(impl):
  """An ended episode restarts from exactly the start ``prepare`` drew (obs, qpos, reward
  kernel), keeping the episode counter, and its next step is the start's own next step; until
  then the episode goes on.  ``advance`` (the evaluation's step) never restarts.  Under both
  physics backends (Warp's batch-shared contact buffers once leaked a tracer on restart)."""
  env = swarm_env.SwarmEnv(tiny_task(physics=_physics(impl)), actors=1)
  state, obs = jax.jit(env.reset)(jax.random.key(0))
  assert obs.shape == (2, 68)
  np.testing.assert_array_equal(state.start.obs, obs)   # reset: the pool holds its own start
  state = jax.jit(env.prepare)(state, jax.random.key(9))
  start = state.start
  assert not np.allclose(start.env.data.qpos, state.env.data.qpos)   # a different start
  step, advance = jax.jit(env.step), jax.jit(env.advance)
  act = jp.full((2, 14), 0.3)
  for t in range(1, 8):
    before = state
    state, obs, reward, done, info = step(state, act, jax.random.key(t))
    assert reward.shape == (2,) and np.isfinite(np.asarray(reward)).all()
    assert bool(done) == (t == 6), t
    if t == 6:
      assert bool(info['truncated']) and int(state.episode) == 1 and int(state.t) == 0
      assert info['final_obs'].shape == (2, 68)
      assert not np.allclose(info['final_obs'], start.obs)
      np.testing.assert_array_equal(obs, start.obs)
      np.testing.assert_array_equal(state.env.data.qpos, start.env.data.qpos)
      jax.tree.map(np.testing.assert_array_equal, state.reward, start.reward)
      ended, e_obs, e_reward, e_done, _ = advance(before, act)
      assert bool(e_done) and int(ended.t) == 6 and int(ended.episode) == 1
      assert not np.allclose(ended.env.data.qpos, start.env.data.qpos)
      np.testing.assert_allclose(e_obs, info['final_obs'], rtol=1e-5, atol=1e-6)
      np.testing.assert_allclose(e_reward, reward, rtol=1e-5, atol=1e-6)
      # the restarted episode's first step equals stepping the start itself
      nxt = advance(state, act)
      ref = advance(state.replace(env=start.env), act)
      np.testing.assert_allclose(nxt[0].env.data.qpos, ref[0].env.data.qpos, rtol=1e-5, atol=1e-6)
      np.testing.assert_allclose(nxt[1], ref[1], rtol=1e-5, atol=1e-6)
    else:
      assert int(state.t) == t % 6 and not np.allclose(state.env.data.qpos, start.env.data.qpos)
  assert int(state.t) == 1 and int(state.episode) == 1   # the new episode is under way
  assert float(info['flagged']) == 0.0


TINY = ppo.PPOConfig(horizon=4, actors=2, total_steps=24, epochs=1, minibatch_size=8,
                     auto_reset=False)


def tiny_config(**kw):
  base = dict(name='tiny', task=tiny_task(), ppo=TINY, seeds=2, chunk=1, seed=1)
  base.update(kw)
  return train.TrainConfig(**base)


def test_ch7_line_preset():
  c = ch7.ch7_line('D')
  f = c.facts()
  assert (f['obs_size'], f['robots'], f['actors'], f['horizon'], f['episode_steps']) == (68, 10, 16, 128, 5000)
  assert f['total_steps'] == 16_000_000 and f['seeds'] == 10
  assert c.ppo.lr == 3e-4 and c.ppo.epochs == 10 and c.ppo.gamma == 0.995 and c.ppo.clip_eps == 0.05
  assert c.task.scene.placement.layout == 'line'
  assert f['ppo']['auto_reset'] is False and f['ppo']['reset_pool'] is True  # printed by `info`
  d2 = ch7.ch7_line('D2')
  assert d2.rough_task is not None and d2.task.scene.arena.name == 'flat'  # no walls in Ch7
  assert d2.rough_task.scene.arena.name == 'rough' and d2.switch_update == int(np.ceil(70 * 5000 / 128))
  assert ch7.ch7_line('D1').task.scene.arena.name == 'rough'
  with pytest.raises(ValueError, match="allowed: \\['A', 'B', 'C', 'D', 'D1', 'D2'\\]"):
    ch7.ch7_line('E')


@pytest.mark.parametrize('args,needle', [
    (['ch7-line', '--setting', 'E'], "allowed: ['A', 'B', 'C', 'D', 'D1', 'D2']"),
    (['ch7-line', '--set', 'ppo.bogus=1'], "no field 'bogus'"),
    (['ch7-line', '--set', 'ppo.minibatch_size=1000'], 'minibatch_size'),
    (['ch4-exp0'], "preset 'ch4-exp0' is for `mjxswarm evolve`; allowed: ['ch7-line']"),
    (['ch7-line', '--setting', 'A,E'], "--setting='A,E': unknown setting 'E'; allowed in a list: ['A', 'B', 'C', 'D']"),
    (['ch7-line', '--setting', 'A,D1'], "--setting='A,D1': 'D1' cannot train beside other settings"),
    (['ch7-line', '--setting', 'B,B'], "--setting='B,B': B given twice; allowed: each of ['A', 'B', 'C', 'D'] once"),
    (['ch7-line', '--setting', 'A,B', '--set', 'reward.use_gate=1'], 'reward_params.use_gate=1.0; allowed with'),
])
def test_train_cli_rejects_bad_input(args, needle, tmp_path, capsys, monkeypatch):
  """`mjxswarm train` exits 2 naming the bad argument before anything trains (called in this
  process; the installed entry point itself is tested in test_cli.py)."""
  from mjxswarm import cli

  def no_training(*a, **k):
    raise AssertionError(f'bad input {args} reached train.train')

  monkeypatch.setattr(train, 'train', no_training)
  for var in ('MUJOCO_GL', 'PYOPENGL_PLATFORM'):  # main() may set them for the process
    if var in os.environ:
      monkeypatch.setenv(var, os.environ[var])
    else:
      monkeypatch.delenv(var, raising=False)
  with pytest.raises(SystemExit) as exit_:
    cli.main(['train', *args, '--out', str(tmp_path / 'x')])
  err = capsys.readouterr().err
  assert exit_.value.code == 2, err
  assert needle in err
  assert not (tmp_path / 'x').exists()


def test_train_and_info_take_a_comma_list_of_settings(tmp_path, capsys, monkeypatch):
  """``--setting A,B --seeds 2`` is one run of 2 × 2 trainings (its recipe keeps the list);
  ``info --setting A,B --json`` shows the settings and each one's reward params."""
  from mjxswarm import cli
  from mjxswarm.experiments import recipes

  seen = []

  def fake_train(config, out, **kw):
    seen.append(config)
    raise KeyboardInterrupt  # stops before anything compiles; the CLI says where the run stands

  monkeypatch.setattr(train, 'train', fake_train)
  for var in ('MUJOCO_GL', 'PYOPENGL_PLATFORM'):
    if var in os.environ:
      monkeypatch.setenv(var, os.environ[var])
    else:
      monkeypatch.delenv(var, raising=False)
  out = tmp_path / 'ab'
  assert cli.main(['train', 'ch7-line', '--setting', 'A,B', '--seeds', '2', '--out', str(out)]) == cli.INTERRUPTED
  (config,) = seen
  assert config.settings == ('A', 'B') and config.seeds == 2 and config.trainings == 4
  assert recipes.Recipe.load(out).setting == 'A,B' and recipes.Recipe.load(out).config() == config
  capsys.readouterr()
  assert cli.main(['info', 'ch7-line', '--setting', 'A,B', '--json']) == 0
  facts = json.loads(capsys.readouterr().out)
  assert facts['setting'] == 'A,B' and facts['settings'] == ['A', 'B'] and facts['trainings'] == 20
  assert {s: facts['reward_params'][s]['use_r2'] for s in 'AB'} == {'A': 0.0, 'B': 1.0}
  assert cli.main(['info', '--list']) == 0
  assert 'default D; A,B,C,D as a comma list' in capsys.readouterr().out


def _second_task():
  """The flat field with the corridor's line of robots: D''s second task in these tests (the
  switch mechanism does not depend on the terrain, and a height field triples the compile time)."""
  from mjxswarm.sim import arenas, scene
  return tiny_task(scene=scene.SceneConfig(arena=arenas.Flat(), robots=2,
                                           placement=swarm_env.ch7_scene(2).placement))


@pytest.fixture(scope='module')
def switch_run(tmp_path_factory):
  """The uninterrupted tiny D''-style run (corridor, then the flat field) into a run directory:
  (config, programs, final state, metrics, run directory); its compiled ``programs`` serve
  every other train() call with this config."""
  # 6-step episodes, horizon 4: episode 1 ends within update 1, so the switch is update 2 of 3
  config = tiny_config(rough_task=_second_task(), switch_episode=1)
  programs = train.Programs(config)
  out = tmp_path_factory.mktemp('switch') / 'a'
  state, metrics = train.train(config, out, progress=False, programs=programs)
  return config, programs, state, metrics, out


def test_evaluate_policy_factors(switch_run):
  """evaluate_policy records whole episodes without restarts (the last step ends on the time
  limit inside the loop) and the swarm factors of the recorded positions; a longer
  evaluation than the episode is refused.  The policy is seed 0 of the tiny run."""
  from mjxswarm.measures import swarm_metrics
  config, _, trained, _, _ = switch_run
  net, obs_stats = (jax.tree.map(lambda x: x[0], t) for t in (trained.net, trained.obs_stats))
  # on config.task, the corridor (not rough): the whole 6-step episode, whose last step ends
  # it on the time limit, inside the loop
  res = evaluation.evaluate_policy(config, net, obs_stats, jax.random.key(1), episodes=2)
  assert res['xy'].shape == (2, 6, 2, 2) and res['mean_x'].shape == (2, 6)
  assert not res['flagged'].any()
  # ...and is recorded as it ended, not as a restart (a fresh start is up to 0.1 m away)
  assert np.abs(res['xy'][:, 5] - res['xy'][:, 4]).max() < 0.02
  # the factors are those of the recorded positions
  f = swarm_metrics.swarm_factors(jp.asarray(res['xy'][1, 3]))
  np.testing.assert_allclose(res['n_largest_cluster'][1, 3], f.n_largest_cluster)
  np.testing.assert_allclose(res['d_major'][1, 3], f.d_major, rtol=1e-5)
  # robots 1 m apart on a line: one cluster of 2 (link 4.5 m), major diameter about 1 m
  assert (res['n_largest_cluster'] == 2).all()
  assert np.all(np.abs(res['d_major'] - 1.0) < 0.4)
  with pytest.raises(ValueError, match='at most the episode length'):
    evaluation.evaluate_policy(config, net, obs_stats, jax.random.key(1), episodes=1, steps=7)
  # seed 1's policy reuses seed 0's compiled program (the parameters are its arguments)
  programs = len(evaluation.EVALUATION_PROGRAMS)
  net1, stats1 = (jax.tree.map(lambda x: x[1], t) for t in (trained.net, trained.obs_stats))
  res1 = evaluation.evaluate_policy(config, net1, stats1, jax.random.key(1), episodes=2)
  assert len(evaluation.EVALUATION_PROGRAMS) == programs
  assert not np.array_equal(res1['xy'], res['xy'])


def test_train_resume_equals_uninterrupted_across_the_task_switch(switch_run, tmp_path):
  """Same seed, same run; a run stopped after update 1 or exactly at D''s task switch
  (update 2 of 3) resumes to the uninterrupted result, metrics.csv included.  After the
  switch the second task runs with the policy, optimiser and obs statistics carried over."""
  config, programs, full_state, full, run_a = switch_run
  second = config.rough_task
  assert config.switch_update == 2 and TINY.updates == 3
  assert full['policy_loss'].shape == (2, TINY.updates)
  assert np.isfinite(full['policy_loss']).all() and np.isfinite(full['reward']).all()
  _, again = train.train(config, None, progress=False, programs=programs)
  np.testing.assert_array_equal(full['policy_loss'], again['policy_loss'])
  a = (run_a / 'metrics.csv').read_text()
  assert a.count('\n') == 1 + 2 * TINY.updates
  rows = list(csv.DictReader(io.StringIO(a)))  # env steps per seed after each update
  assert [int(r['env_steps']) for r in rows] == [(int(r['update']) + 1) * 4 * 2 for r in rows]
  summary = json.loads((run_a / 'summary.json').read_text())
  assert summary['updates_done'] == 3 and summary['env_steps_this_call'] == 3 * 4 * 2 * 2
  assert summary['updates'] == 3 and summary['environment']['physics_backend'] == 'jax'
  assert (run_a / 'training.png').stat().st_size > 10_000  # the learning curves
  assert summary['env_steps_per_s_after_first_chunk'] == pytest.approx(
      2 * summary['env_steps_per_s_per_seed_after_first_chunk']) and summary['first_chunk_s'] > 0
  for stop in (1, 2):
    out = tmp_path / f'stop{stop}'
    # stop 1 by the time limit (a deadline of 0 s still runs one chunk), stop 2 by the count
    limit = dict(time_limit_s=0.0) if stop == 1 else dict(stop_after=stop)
    train.train(config, out, progress=False, programs=programs, **limit)
    assert json.loads((out / 'checkpoint.json').read_text()) == dict(update=stop)
    rest_state, _ = train.train(config, out, progress=False, resume=True, programs=programs)
    jax.tree.map(np.testing.assert_array_equal, full_state.net, rest_state.net)
    assert (out / 'metrics.csv').read_text() == a
  # the final env state is the second scene's (the corridor's walls are gone)
  assert rest_state.env_state.env.data.geom_xpos.shape[-2] == swarm_env.SwarmEnv(second).scene.model.ngeom


@pytest.mark.slow
@pytest.mark.warp
@pytest.mark.skipif(not physics.warp_available(), reason='warp-lang not installed')
def test_train_on_warp_physics_vmapped_over_seeds():
  """The whole PPO program on the Warp backend, two seeds vmapped, with an episode restart
  inside the second rollout: it traces (this once leaked a tracer out of Warp's FFI call),
  runs, and its metrics are finite with the finished episode counted."""
  config = tiny_config(task=tiny_task(physics=_physics('warp')))
  _, m = train.train(config, None, progress=False, stop_after=2)
  assert m['policy_loss'].shape == (2, 2)
  assert np.isfinite(m['policy_loss']).all() and np.isfinite(m['reward']).all()
  np.testing.assert_array_equal(m['episodes'][:, 1], 2)   # both actors' 6-step episodes end in update 2


def test_a_checkpoint_leaves_out_the_next_episode_starts(switch_run):
  """A checkpoint holds the state less the swarm's next-episode starts (each update redraws
  them first): the other arrays, and fewer bytes than the whole state (the resume test above
  shows the resumed run is the uninterrupted one)."""
  from flax import serialization

  config, programs, full_state, full, run_a = switch_run
  saved = serialization.msgpack_restore((run_a / 'checkpoint.msgpack').read_bytes())
  whole = jax.tree.leaves(full_state.replace(key=jax.random.key_data(full_state.key)))
  rest = jax.tree.leaves(full_state.replace(key=jax.random.key_data(full_state.key)).replace(
      env_state=full_state.env_state.replace(start=None)))
  assert len(saved) == len(rest) < len(whole)
  start_bytes = sum(x.nbytes for x in jax.tree.leaves(full_state.env_state.start))
  assert sum(np.asarray(x).nbytes for x in saved.values()) == sum(x.nbytes for x in rest)
  assert start_bytes > 0.2 * sum(x.nbytes for x in whole)  # a quarter at this tiny size


# ----------------------------------------------------------------------------- several settings
SINGLE_METRICS = ['update', 'seed', 'env_steps', 'approx_kl', 'clip_fraction', 'entropy', 'episode_return',
                  'episodes', 'grad_norm', 'policy_loss', 'reward', 'value_loss', 'info_flagged', 'info_r1', 'info_r2']
SINGLE_FACTS = ['name', 'setting', 'obs_size', 'robots', 'arena', 'robot', 'physics', 'actors', 'horizon', 'episode_steps',
                'total_steps', 'updates', 'seeds', 'ppo', 'reward_params', 'rough_after_episode']


def test_a_single_setting_run_keeps_its_files_and_state(switch_run):
  """A run of one setting is as it was before several could train together: metrics.csv's
  columns, config.json's facts, no reward params in the env state (the checkpoint holds the
  same arrays: see the checkpoint test above), one training per seed."""
  config, programs, full_state, _, run_a = switch_run
  assert not config.settings and config.trainings == config.seeds == 2
  assert config.training_settings == ('D', 'D') and config.setting_label == 'D'
  with open(run_a / 'metrics.csv') as f:
    assert next(csv.reader(f)) == SINGLE_METRICS
  facts = json.loads((run_a / 'config.json').read_text())
  assert list(facts) == SINGLE_FACTS and facts['setting'] == 'D' and facts['seeds'] == 2
  assert facts['reward_params'] == runio.as_json(runio.plain(config.task.reward_params))
  assert full_state.env_state.reward_params is None
  assert 'training_settings' not in json.loads((run_a / 'summary.json').read_text())
  assert programs.reward_params is None


def multi_config(**kw):
  """B and D side by side, the tiny run's two seeds each (seed 1): trainings 0, 1 are B's seeds
  0, 1 and trainings 2, 3 D's."""
  base = dict(task=tiny_task(setting='B'), settings=('B', 'D'))
  base.update(kw)
  return tiny_config(**base)


@pytest.fixture(scope='module')
def multi_run(tmp_path_factory):
  """(config, programs, final state, metrics, run directory) of the tiny run of settings B and
  D in one program, 2 updates."""
  config = multi_config()
  programs = train.Programs(config)
  out = tmp_path_factory.mktemp('multi') / 'bd'
  state, metrics = train.train(config, out, progress=False, programs=programs, stop_after=2)
  return config, programs, state, metrics, out


def _assert_same_metrics(a, b, what):
  for k in sorted(set(a) - {'info'}):
    np.testing.assert_allclose(a[k], b[k], rtol=1e-5, atol=1e-6 if 'loss' in k else 1e-8, err_msg=f'{what}: {k}')
  for k in a['info']:
    np.testing.assert_allclose(a['info'][k], b['info'][k], rtol=1e-5, atol=1e-8, err_msg=f'{what}: info {k}')


def test_several_settings_in_one_program_train_as_each_alone(multi_run, switch_run):
  """Setting D's trainings of the B,D program equal the single-setting D run of the same seed
  and seeds (the tiny run above, before its task switch), update by update; B's reward every
  step is r1 + r2 (so its mean per-step reward is r1's plus r2's) while D's gate stays shut at
  r1 < α = 0.04, so the two settings' trainings part where a robot saw an LED.  metrics.csv,
  config.json and summary.json say each training's setting; the checkpoint resumes exactly."""
  config, programs, state, m, out = multi_run
  _, _, _, single, _ = switch_run
  assert config.trainings == 4 and config.training_settings == ('B', 'B', 'D', 'D')
  params = state.env_state.reward_params  # (trainings, actors) per leaf
  np.testing.assert_array_equal(params.use_r2, [[1, 1]] * 4)
  np.testing.assert_array_equal(params.use_gate, [[0, 0], [0, 0], [1, 1], [1, 1]])
  d = jax.tree.map(lambda x: x[2:], m)
  _assert_same_metrics(d, jax.tree.map(lambda x: x[:, :2], single), 'setting D')
  b = jax.tree.map(lambda x: x[:2], m)
  np.testing.assert_allclose(b['reward'], b['info']['r1'] + b['info']['r2'], rtol=1e-5, atol=1e-9)
  np.testing.assert_allclose(d['reward'], d['info']['r1'], rtol=1e-5, atol=1e-9)
  assert (b['info']['r2'] > 0).any()  # LEDs were seen: B's reward differs from D's
  assert not np.allclose(b['reward'], d['reward'])
  rows = list(csv.DictReader(io.StringIO((out / 'metrics.csv').read_text())))
  assert list(rows[0])[:4] == ['update', 'seed', 'setting', 'env_steps'] and list(rows[0])[4:] == SINGLE_METRICS[3:]
  assert [(r['seed'], r['setting']) for r in rows[:4]] == [('0', 'B'), ('1', 'B'), ('2', 'D'), ('3', 'D')]
  np.testing.assert_allclose([float(r['reward']) for r in rows[:4]], m['reward'][:, 0], rtol=1e-6)
  facts = json.loads((out / 'config.json').read_text())
  assert facts['setting'] == 'B,D' and facts['settings'] == ['B', 'D'] and facts['seeds'] == 2
  assert facts['trainings'] == 4 and facts['training_settings'] == ['B', 'B', 'D', 'D']
  assert facts['reward_params']['B']['use_gate'] == 0.0 and facts['reward_params']['D']['use_gate'] == 1.0
  assert json.loads((out / 'summary.json').read_text())['training_settings'] == ['B', 'B', 'D', 'D']
  # stopped after update 1, resumed: the uninterrupted run (reward params restored from the checkpoint)
  part = out.parent / 'part'
  train.train(config, part, progress=False, programs=programs, stop_after=1)
  rest, _ = train.train(config, part, progress=False, resume=True, programs=programs, stop_after=1)
  jax.tree.map(np.testing.assert_array_equal, state.net, rest.net)
  for a, b in zip(jax.tree.leaves(state.env_state.reward_params), jax.tree.leaves(rest.env_state.reward_params)):
    np.testing.assert_array_equal(a, b)
  assert (part / 'metrics.csv').read_text() == (out / 'metrics.csv').read_text()
  with pytest.raises(ValueError, match='settings'):
    train.train(tiny_config(), None, progress=False, programs=programs)


@pytest.mark.slow
def test_a_multi_setting_run_is_reevaluated_with_each_trainings_setting(multi_run):
  """``reevaluate_policies`` with each policy's setting: the table says it, and a policy's
  return is its setting's reward (B: r1 + r2 every step, D: r1 while the gate is shut); B's
  policies rewarded as D instead run the same episodes and lose exactly their r2."""
  from mjxswarm.analysis import evaluate
  config, _, state, _, _ = multi_run
  order = np.array([0, 1, 2, 3, 0, 1])
  settings = [*config.training_settings, 'D', 'D']
  labels = [f'bd:{i}' for i in range(4)] + ['bd:0 as D', 'bd:1 as D']
  pick = lambda x: x[order]
  # the policies with their LEDs lit (mean LED actions 1 > 0.5), so that robots see LEDs and earn r2
  lit = lambda path, x: x.at[..., 12:].add(1.0) if 'bias' in jax.tree_util.keystr(path) and x.shape[-1] == 14 else x
  nets = jax.tree_util.tree_map_with_path(lit, jax.tree.map(pick, state.net))
  res = evaluate.reevaluate_policies(config, labels, nets, jax.tree.map(pick, state.obs_stats), episodes=16, seed=4,
                                     settings=settings)
  steps = config.task.episode_steps
  for (tab, _), setting in zip(res, settings):
    assert list(tab['setting']) == [setting] * 16
    want = tab['r1'] + (tab['r2'] if setting == 'B' else 0.0)
    np.testing.assert_allclose(tab['return'], steps * want, rtol=1e-5, atol=1e-8)
  for (b, _), (as_d, _) in zip(res[:2], res[4:]):  # one policy, two rewards: the same episodes
    np.testing.assert_allclose(as_d['mean_x'], b['mean_x'], rtol=1e-6)
    np.testing.assert_allclose(as_d['return'], b['return'] - steps * b['r2'], rtol=1e-5, atol=1e-6)  # float32 sums
  assert all((t['r2'] > 0).any() for t, _ in res[:2])  # they saw LEDs: B's and D's rewards part


@pytest.mark.parametrize('settings,needle', [
    (('A', 'D1'), "'D1' cannot train beside other settings (it changes the terrain"),
    (('A', 'D2'), "'D2' cannot train beside other settings"),
    (('A', 'E'), "unknown setting 'E'; allowed in a list: ['A', 'B', 'C', 'D']"),
    (('A', 'A'), "A given twice; allowed: each of ['A', 'B', 'C', 'D'] once"),
    (('A',), "allowed: two or more of ['A', 'B', 'C', 'D']"),
    (['A', 'B'], 'must be a tuple of setting names'),
])
def test_train_config_settings_are_checked(settings, needle):
  """``TrainConfig.settings`` names the field and the allowed values before anything compiles;
  so do the preset (``ch7-line --setting A,D1``) and the task/flag/D″ combinations."""
  with pytest.raises(ValueError) as e:
    multi_config(task=tiny_task(setting=settings[0]), settings=settings)
  assert 'TrainConfig.settings=' in str(e.value) and needle in str(e.value)
  if isinstance(settings, tuple) and len(settings) > 1:
    with pytest.raises(ValueError) as e:
      ch7.ch7_line(','.join(settings))
    assert f"ch7-line --setting='{','.join(settings)}'" in str(e.value) and needle in str(e.value)


def test_train_config_settings_combinations():
  with pytest.raises(ValueError, match=r"TrainConfig.task.setting='D'; allowed: 'B'"):
    multi_config(task=tiny_task(setting='D'))
  with pytest.raises(ValueError, match='TrainConfig.rough_task is set; allowed with TrainConfig.settings: None'):
    multi_config(rough_task=_second_task())
  c = ch7.ch7_line('A,B,C,D')
  with pytest.raises(ValueError, match=r'reward_params.use_r2=1.0; allowed with TrainConfig.settings: 0.0'):
    train.apply_overrides(c, ['reward.use_r2=1'])
  c = train.apply_overrides(c, ['seeds=3', 'reward.k2=0.5'])  # a constant applies to every setting
  assert c.trainings == 12 and c.training_settings == tuple('AAABBBCCCDDD') and c.setting_label == 'A,B,C,D'
  assert all(c.reward_params_of(s) == rewards.reward_params(s, k2=0.5) for s in 'ABCD')
  stacked = train.training_reward_params(c)
  np.testing.assert_array_equal(stacked.use_switch, [0] * 6 + [1] * 3 + [0] * 3)
  np.testing.assert_array_equal(stacked.k2, np.full(12, 0.5, np.float32))
  keys = jax.random.key_data(train._seed_keys(c))  # seed k of every setting: the single-setting run's key
  alone = jax.random.key_data(train._seed_keys(dataclasses.replace(ch7.ch7_line('C'), seeds=3)))
  np.testing.assert_array_equal(keys, np.concatenate([alone] * 4))
  with pytest.raises(ValueError, match=r"setting='D1'; allowed: \['A', 'B', 'C', 'D'\]"):
    c.reward_params_of('D1')
