"""PPO core (mjxswarm/rl/ppo.py, Ch7 §7.3.2 Eq 7.2-7.4, Table B.2) against hand computations.

GAE and the clipped surrogate against plain-Python loops and literal numbers; the Gaussian
against scipy; the observation normaliser against numpy; then training: PPO learns the
built-in pendulum swing-up past a return that random actions never reach, the same key
gives the same run, and vmap over seeds equals a loop; restarts come from the pool drawn
at the rollout start (``PPOConfig.reset_pool``).  Four training programs are compiled (a
short learning run, a tiny run for determinism and vmap, and the pool on and off on a toy
env): about a minute on a 2-core CPU.
"""
import dataclasses
import math

import jax
import jax.numpy as jp
import numpy as np
import pytest
from scipy import stats

from mjxswarm.rl import pendulum, ppo


# ---------------------------------------------------------------------------- estimators
def gae_loop(rewards, values, dones, last_value, gamma, lam):
  T, B = rewards.shape
  adv = np.zeros((T, B))
  for b in range(B):
    running = 0.0
    for t in reversed(range(T)):
      next_v = last_value[b] if t == T - 1 else values[t + 1, b]
      if dones[t, b]:
        next_v, running = 0.0, 0.0
      delta = rewards[t, b] + gamma * next_v - values[t, b]
      running = delta + gamma * lam * running
      adv[t, b] = running
  return adv, adv + values


def test_gae_equals_python_loop():
  rng = np.random.default_rng(0)
  T, B = 7, 3
  rewards = rng.normal(size=(T, B))
  values = rng.normal(size=(T, B))
  last = rng.normal(size=B)
  dones = np.zeros((T, B), bool)
  dones[3, 0] = True           # an episode ends mid-rollout
  dones[[1, 5], 1] = True      # two do
  dones[T - 1, 2] = True       # one ends on the last step: last_value must not leak in
  adv, target = ppo.gae(jp.asarray(rewards), jp.asarray(values), jp.asarray(dones),
                        jp.asarray(last), 0.9, 0.8)
  ref_adv, ref_target = gae_loop(rewards, values, dones, last, 0.9, 0.8)
  np.testing.assert_allclose(np.asarray(adv), ref_adv, rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(np.asarray(target), ref_target, rtol=1e-5, atol=1e-6)
  # by hand at the cut: Â_3 of column 0 is just r_3 - V_3
  assert float(adv[3, 0]) == pytest.approx(rewards[3, 0] - values[3, 0], rel=1e-5)


def test_clipped_surrogate_literal_numbers():
  eps = 0.2
  ratio = np.array([0.5, 0.5, 0.9, 0.9, 1.5, 1.5, 1.1, 1.1])
  adv = np.array([2.0, -2.0, 2.0, -2.0, 2.0, -2.0, 2.0, -2.0])
  # min(r A, clip(r, 0.8, 1.2) A) by hand
  expected = np.array([1.0, -1.6, 1.8, -1.8, 2.4, -3.0, 2.2, -2.2])
  old = np.log(np.full(8, 0.3))
  new = old + np.log(ratio)
  got = ppo.clipped_surrogate(jp.asarray(new), jp.asarray(old), jp.asarray(adv), eps)
  assert float(got) == pytest.approx(expected.mean(), rel=1e-5)
  # single samples, one per case
  for r, a, e in zip(ratio, adv, expected):
    one = ppo.clipped_surrogate(jp.log(jp.array([r])), jp.zeros(1), jp.array([a]), eps)
    assert float(one) == pytest.approx(e, rel=1e-5)


def test_loss_terms_combine_eq_7_4():
  eps, c1, c2 = 0.05, 0.5, 0.01
  p = ppo.PPOParams(clip_eps=eps, vf_coef=c1, ent_coef=c2)
  ratio = np.array([0.9, 1.0, 1.02, 1.2])
  adv = np.array([1.0, -0.5, 0.3, 2.0])
  values = np.array([0.1, 0.4, -1.0, 2.0])
  targets = np.array([0.0, 1.0, -1.0, 0.0])
  entropy = 1.3
  t = ppo.loss_terms(jp.log(jp.asarray(ratio)), jp.zeros(4), jp.asarray(adv),
                     jp.asarray(values), jp.asarray(targets), jp.asarray(entropy), p)
  clipped = np.clip(ratio, 1 - eps, 1 + eps)
  l_clip = np.mean([min(r * a, c * a) for r, c, a in zip(ratio, clipped, adv)])
  l_vf = np.mean((values - targets) ** 2)
  assert float(t['policy_loss']) == pytest.approx(-l_clip, rel=1e-5)
  assert float(t['value_loss']) == pytest.approx(l_vf, rel=1e-5)
  assert float(t['loss']) == pytest.approx(-l_clip + c1 * l_vf - c2 * entropy, rel=1e-5)
  assert float(t['clip_fraction']) == pytest.approx(0.5)  # 0.9 and 1.2 are outside ±5 %
  kl = np.mean((ratio - 1) - np.log(ratio))
  assert float(t['approx_kl']) == pytest.approx(kl, rel=1e-4)


def test_gaussian_against_scipy():
  rng = np.random.default_rng(1)
  x, mean = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
  log_std = rng.normal(size=3) * 0.5
  ref = stats.norm.logpdf(x, mean, np.exp(log_std)).sum(-1)
  got = ppo.gaussian_log_prob(jp.asarray(x), jp.asarray(mean), jp.asarray(log_std))
  np.testing.assert_allclose(np.asarray(got), ref, rtol=1e-5)
  ent = stats.norm.entropy(0, np.exp(log_std)).sum()
  assert float(ppo.gaussian_entropy(jp.asarray(log_std))) == pytest.approx(ent, rel=1e-5)


def test_obs_stats_pool_batches():
  rng = np.random.default_rng(2)
  batches = [rng.normal(3.0, 2.0, size=(n, 4)) for n in (5, 17, 64)]
  s = ppo.obs_stats_init(4)
  for b in batches:
    s = ppo.obs_stats_update(s, jp.asarray(b, jp.float32))
  allx = np.concatenate(batches)
  np.testing.assert_allclose(np.asarray(s.mean), allx.mean(0), rtol=1e-5)
  np.testing.assert_allclose(np.asarray(s.var), allx.var(0), rtol=1e-4)
  assert float(s.count) == len(allx)


def test_pendulum_step_matches_gym_formula():
  env = pendulum.Pendulum(agents=2)
  s = pendulum.PendulumState(theta=jp.array([0.3, 3.0]), omega=jp.array([-0.5, 7.9]),
                        t=jp.zeros((), jp.int32))
  s2, obs, r, done, info = env.step(s, jp.array([[0.4], [1.0]]), jax.random.key(0))
  for i, (th, om, a) in enumerate([(0.3, -0.5, 0.4), (3.0, 7.9, 1.0)]):
    u = 2.0 * a
    wrapped = ((th + math.pi) % (2 * math.pi)) - math.pi
    cost = wrapped ** 2 + 0.1 * om ** 2 + 0.001 * u ** 2
    new_om = min(max(om + (3 * 10 / 2 * math.sin(th) + 3.0 * u) * 0.05, -8), 8)
    new_th = th + new_om * 0.05
    assert float(r[i]) == pytest.approx(-cost, rel=1e-5)
    assert float(s2.omega[i]) == pytest.approx(new_om, rel=1e-5)
    np.testing.assert_allclose(np.asarray(obs[i]), [math.cos(new_th), math.sin(new_th), new_om],
                               rtol=1e-5, atol=1e-6)
  assert not bool(done) and not bool(info['truncated'])


def test_learning_samples_follow_selected_agent():
  rng = np.random.default_rng(3)
  T, actors, agents = 5, 2, 3
  obs = rng.normal(size=(T, actors, agents, 2))
  logp = rng.normal(size=(T, actors, agents))
  done = rng.random((T, actors)) < 0.3
  sel = rng.integers(0, agents, size=(T, actors))
  last_value = rng.normal(size=(actors, agents))
  last_sel = rng.integers(0, agents, size=actors)
  args = ([jp.asarray(obs), jp.asarray(logp)], jp.asarray(done), jp.asarray(sel),
          jp.asarray(last_value), jp.asarray(last_sel))
  (o, lp), d, last = ppo.learning_samples(*args, 'one')
  for t in range(T):
    for a in range(actors):
      np.testing.assert_array_equal(np.asarray(o[t, a]), obs[t, a, sel[t, a]].astype(np.float32))
      assert float(lp[t, a]) == pytest.approx(logp[t, a, sel[t, a]])
  np.testing.assert_array_equal(np.asarray(d), done)
  np.testing.assert_allclose(np.asarray(last), last_value[np.arange(actors), last_sel], rtol=1e-6)
  (o, lp), d, last = ppo.learning_samples(*args, 'all')
  for t in range(T):
    for a in range(actors):
      for g in range(agents):
        assert float(lp[t, a * agents + g]) == pytest.approx(logp[t, a, g])
        assert bool(d[t, a * agents + g]) == done[t, a]
        np.testing.assert_allclose(np.asarray(o[t, a * agents + g]), obs[t, a, g], rtol=1e-6)
  np.testing.assert_allclose(np.asarray(last), last_value.reshape(-1), rtol=1e-6)


def test_orthogonal_init():
  for shape in [(3, 64), (64, 64), (68, 64), (64, 1)]:
    w = np.asarray(ppo.orthogonal(0.5)(jax.random.key(1), shape), np.float64)
    gram = w.T @ w if shape[0] >= shape[1] else w @ w.T
    np.testing.assert_allclose(gram, 0.25 * np.eye(len(gram)), atol=1e-5)
  a = ppo.orthogonal()(jax.random.key(1), (8, 8))
  b = ppo.orthogonal()(jax.random.key(2), (8, 8))
  assert not np.allclose(a, b)


# ---------------------------------------------------------------------------- config
@pytest.mark.parametrize('field, value', [
    ('horizon', 0), ('agent_sampling', 'random'), ('gamma', 1.5), ('clip_eps', 0.0),
    ('hidden', (64,)), ('activation', 'gelu'), ('total_steps', 10)])
def test_config_validation_names_field(field, value):
  with pytest.raises(ValueError, match=field):
    ppo.PPOConfig(**{field: value})


def test_table_b2_defaults():
  c = ppo.PPOConfig()
  assert (c.horizon, c.lr, c.epochs, c.minibatch_size, c.gamma, c.gae_lambda, c.actors,
          c.clip_eps, c.total_steps) == (128, 3e-4, 10, 1024, 0.995, 0.97, 16, 0.05, 16_000_000)
  assert c.updates == 16_000_000 // (128 * 16)


def test_minibatch_must_divide_batch():
  c = ppo.PPOConfig(horizon=10, actors=2, total_steps=20, minibatch_size=7)
  with pytest.raises(ValueError, match='minibatch_size'):
    ppo.make_train(c, pendulum.Pendulum())


# ---------------------------------------------------------------------------- training
LEARN = ppo.PPOConfig(horizon=64, actors=8, total_steps=60_000, epochs=10, minibatch_size=256,
                      lr=1e-3, gamma=0.95, gae_lambda=0.95, clip_eps=0.2, agent_sampling='all')
"""Pendulum settings (not Table B.2's, which are for 5000-step swarm episodes): 60k env
steps × 2 pendulums; about 15 s of training on a 2-core CPU."""
THRESHOLD = -800.0


def random_batch_means(env, episodes=512, per_batch=8, seed=7):
  """Mean-over-agents returns of uniform random actions, averaged over batches of episodes."""
  def episode(key):
    k0, k1 = jax.random.split(key)
    s, _ = env.reset(k0)

    def body(c, k):
      s, ret = c
      a = jax.random.uniform(k, (env.agents, 1), minval=-1.0, maxval=1.0)
      s, _, r, _, _ = env.step(s, a, k)
      return (s, ret + r), None

    (_, ret), _ = jax.lax.scan(body, (s, jp.zeros(env.agents)), jax.random.split(k1, env.max_steps))
    return ret.mean()

  ret = jax.jit(jax.vmap(episode))(jax.random.split(jax.random.key(seed), episodes))
  return np.asarray(ret).reshape(-1, per_batch).mean(1)


def test_ppo_learns_pendulum():
  env = pendulum.Pendulum(agents=2)
  _, metrics = jax.jit(ppo.make_train(LEARN, env))(jax.random.key(0))
  ret = np.asarray(metrics['episode_return'])
  finished = ret[np.isfinite(ret)]
  assert len(finished) >= 10
  # the same number of episodes per value (8 actors × 2 pendulums) as below
  random = random_batch_means(env)
  assert random.max() < THRESHOLD - 100          # random actions never get close
  assert finished[:2].mean() < THRESHOLD         # neither does the untrained policy
  assert finished[-3:].mean() > THRESHOLD
  assert np.isfinite(np.asarray(metrics['value_loss'])).all()
  assert (np.asarray(metrics['approx_kl']) >= -1e-6).all()


TINY = ppo.PPOConfig(horizon=8, actors=4, total_steps=64, epochs=2, minibatch_size=16,
                     agent_sampling='one')


@pytest.fixture(scope='module')
def tiny():
  env = pendulum.Pendulum(agents=3, max_steps=5)  # episodes end inside the rollout
  return env, jax.jit(ppo.make_train(TINY, env))


def _leaves(tree):
  return [np.asarray(x) for x in jax.tree.leaves(tree) if not jax.dtypes.issubdtype(
      getattr(x, 'dtype', np.float32), jax.dtypes.prng_key)]


def test_same_key_same_training(tiny):
  _, train = tiny
  a_state, a_m = train(jax.random.key(3))
  b_state, b_m = train(jax.random.key(3))
  for x, y in zip(_leaves((a_state.net, a_m)), _leaves((b_state.net, b_m))):
    np.testing.assert_array_equal(x, y)
  c_state, _ = train(jax.random.key(4))
  assert not all(np.array_equal(x, y) for x, y in zip(_leaves(a_state.net), _leaves(c_state.net)))
  assert np.asarray(a_m['episodes']).sum() > 0          # episodes did finish and were counted
  assert int(a_state.update) == TINY.updates == 2


def test_vmap_over_seeds_equals_loop(tiny):
  _, train = tiny
  keys = jax.random.split(jax.random.key(5), 2)
  v_state, v_m = jax.jit(jax.vmap(train))(keys)
  for i in range(2):
    state, m = train(keys[i])
    for x, y in zip(_leaves((v_state.net, v_m)), _leaves((state.net, m))):
      np.testing.assert_allclose(x[i], y, rtol=1e-4, atol=1e-5)


def test_policy_actions_in_range(tiny):
  env, train = tiny
  state, _ = train(jax.random.key(6))
  act = ppo.make_policy(TINY, env.action_size)
  obs = jp.asarray(np.random.default_rng(0).normal(size=(50, 3)) * 10, jp.float32)
  for key in (None, jax.random.key(0)):
    a = np.asarray(act(state.net, state.obs_stats, obs, key))
    assert a.shape == (50, 1) and (np.abs(a) <= 1).all()


def test_chunked_updates_equal_one_training(tiny):
  """Trainer.run in two chunks (with the state in between, as a checkpoint holds it) gives
  the same parameters and metrics as one train() over all updates."""
  env, train = tiny
  whole_state, whole = train(jax.random.key(5))
  trainer = ppo.make_trainer(TINY, env)
  run = jax.jit(trainer.run, static_argnums=1)
  state = jax.jit(trainer.init)(jax.random.key(5))
  state, m1 = run(state, 1)
  state, m2 = run(state, trainer.updates - 1)
  jax.tree.map(lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6),
               whole_state.net, state.net)
  np.testing.assert_allclose(np.concatenate([m1['policy_loss'], m2['policy_loss']]),
                             whole['policy_loss'], rtol=1e-5, atol=1e-7)


class Tagged:
  """Episodes of ``length`` steps; one agent sees (its episode's random tag, steps so far)."""
  action_size = 1

  def __init__(self, length: int):
    self.length = length

  def _obs(self, s):
    return jp.stack([s['tag'], s['t'].astype(jp.float32)])[None]

  def reset(self, key):
    s = dict(tag=jax.random.uniform(key), t=jp.zeros((), jp.int32))
    return s, self._obs(s)

  def step(self, s, action, key):
    del action, key
    s = dict(tag=s['tag'], t=s['t'] + 1)
    done = s['t'] >= self.length
    return s, self._obs(s), jp.zeros(1), done, {'truncated': done}


@pytest.mark.parametrize('pool', [True, False])
def test_reset_pool_restarts_from_the_rollout_start(pool):
  """2-step episodes, horizon 8: every actor restarts 4 times per rollout.  With the pool all
  of them start from the one start drawn before the rollout (the start the rollout ends in),
  so the rollout's observations (which the normaliser pools exactly) hold the first
  episode's tag twice and that start's tag six times; drawn every step, they do not."""
  config = dataclasses.replace(TINY, reset_pool=pool)
  trainer = ppo.make_trainer(config, Tagged(2))
  run = jax.jit(trainer.run, static_argnums=1)
  s0 = jax.jit(trainer.init)(jax.random.key(0))
  s1, m1 = run(s0, 1)
  s2, _ = run(s1, 1)
  assert int(m1['episodes'][0]) == 4 * TINY.actors
  tag0, tag1, tag2 = (np.asarray(s.obs[:, 0, 0]) for s in (s0, s1, s2))
  assert (np.asarray(s1.obs[:, 0, 1]) == 0).all()          # the rollout ended on a restart
  assert len(set(tag0) | set(tag1) | set(tag2)) == 3 * TINY.actors
  after_one = np.mean(2 * tag0 + 6 * tag1) / 8
  after_two = np.mean(2 * tag0 + 8 * tag1 + 6 * tag2) / 16   # update 2 starts on update 1's
  got = (float(s1.obs_stats.mean[0]), float(s2.obs_stats.mean[0]))
  if pool:
    np.testing.assert_allclose(got, (after_one, after_two), rtol=1e-5)
  else:
    assert not np.allclose(got, (after_one, after_two), rtol=1e-3)
