"""Ch7 per-step rewards (mjxswarm.rl.rewards) against the thesis formulas written out in Python.

The reference below re-implements Eq 7.5-7.8 and App. A.2 (Eq A.5-A.11) with loops over
robots, joints and steps: at every step t it slices the last T_r1 = 50 thesis timesteps
τ = t-49..t out of a history padded with the printed pre-episode values (v = 0,
roll/pitch = b, I_pb = b_pb, θ̇ = 0; θ = the reset angles, the module's documented
choice) and evaluates the printed sums on that slice.  Trajectories have 3 robots and
80 steps, so the window wraps; every kernel runs through ``lax.scan``.
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.rl import rewards as R
from mjxswarm.measures.stepinfo import DeltaCurve, StepInfo

N, T, J, W = 3, 80, 12, 50
DT = 1.0 / 30.0
RANGE = np.array([[-0.7, 0.7], [-0.5, 0.8]] * 6)  # (12, 2) lo, hi

REWARD = R.ch7_reward()
WAIT = R.ch7_reward(R.RewardConfig(window_start='wait'))
DISP = R.ch7_reward(R.RewardConfig(velocity='displacement'))
run = jax.jit(R.rollout, static_argnums=0)

# Eq A.8 curves that move with χ over a 50-step window (Table B.3's δ4 and δ5 saturate:
# χ4 <= 26 and χ5 <= 50 keep them at a + b).
SENSITIVE = dict(
    posture=DeltaCurve(c4=1.0, c5=0.02, gamma=1.5, a=0.7, b=0.3),
    height=DeltaCurve(c4=1.2, c5=0.05, gamma=2.0, a=0.66, b=0.34),
    reversal=DeltaCurve(c4=1.0, c5=0.5, gamma=1.0, a=1.0, b=0.0))


# ---------------------------------------------------------------------------- trajectories
def trajectory(seed=0):
  """Numpy dict (T leading) + reference dict: robot 0 walks forward at v_max with equal
  joint swings, robot 1 is random, robot 2 sweeps v_x from backwards to 2.5 v_max."""
  rng = np.random.default_rng(seed)
  t = np.arange(1, T + 1)
  vel = np.zeros((T, N, 3))
  front = np.zeros((T, N, 3))
  vel[:, 0, 0] = 0.024 / DT
  front[:, 0, 0] = 1.0
  vel[:, 1] = rng.normal(0.0, 0.5, (T, 3))
  f = rng.normal(size=(T, 3))
  front[:, 1] = f / np.linalg.norm(f, axis=-1, keepdims=True)
  vel[:, 2, 0] = np.linspace(-0.01, 0.06, T) / DT
  vel[:, 2, 1] = 0.2
  front[:, 2, 1] = 1.0
  vel[10, 1] = 0.0                        # at rest: no direction
  angle = np.zeros((T, N, J))
  phase = np.linspace(0, np.pi, J)
  angle[:, 0] = 0.3 * np.sin(2 * np.pi * t[:, None] / 20 + phase)
  angle[:, 1] = rng.uniform(RANGE[:, 0], RANGE[:, 1], (T, J))
  angle[:, 2] = 0.1 * np.sin(2 * np.pi * t[:, None] / 7 + phase) * np.linspace(0.2, 1, J)
  jvel = np.zeros((T, N, J))
  jvel[:, 0] = 0.3 * 2 * np.pi / 20 / DT * np.cos(2 * np.pi * t[:, None] / 20 + phase)
  jvel[:, 1] = rng.normal(0.0, 1.0, (T, J))
  jvel[:, 2] = rng.normal(0.0, 1.0, (T, J))
  jvel[rng.uniform(size=jvel.shape) < 0.15] = 0.0   # exact zeros exercise the sign rule
  roll = np.stack([0.01 * np.sin(t / 5), rng.normal(0, 0.5, T), rng.normal(0, 0.2, T)], -1)
  pitch = np.stack([np.zeros(T), rng.normal(0, 0.5, T), rng.normal(0, 0.2, T)], -1)
  ir = np.stack([np.full(T, 0.5224), rng.uniform(0, 1, T), rng.uniform(0.3, 0.7, T)], -1)
  pos = np.cumsum(vel * DT, axis=0)
  d = dict(pos=pos, vel=vel, front=front, roll=roll, pitch=pitch, ir_bottom=ir,
           joint_angle=angle, joint_range=np.broadcast_to(RANGE, (T, J, 2)).copy(),
           joint_vel=jvel, sees_led_front=rng.uniform(size=(T, N)) < 0.6,
           climbs=np.zeros((T, N), np.int32), target=np.full((T, N), -1, np.int32),
           step=t.astype(np.int32))
  ref = dict(pos=np.zeros((N, 3)), vel=np.zeros((N, 3)), front=front[0], roll=np.zeros(N),
             pitch=np.zeros(N), ir_bottom=np.full(N, 0.5224),
             joint_angle=rng.uniform(-0.1, 0.1, (N, J)), joint_range=RANGE.copy(),
             joint_vel=np.zeros((N, J)), sees_led_front=np.zeros(N, bool),
             climbs=np.zeros(N, np.int32), target=np.full(N, -1, np.int32),
             step=np.zeros((), np.int32))
  return d, ref


def info(d) -> StepInfo:
  return StepInfo(**{k: jp.asarray(v) for k, v in d.items()})


def at(d, t) -> StepInfo:
  return StepInfo(**{k: jp.asarray(v[t]) for k, v in d.items()})


def terms_of(reward, d, ref, p, episode=0):
  return jax.device_get(run(reward, info(d), info(ref), p, jp.asarray(episode, jp.int32)))


# ---------------------------------------------------------------------------- reference
def ref_sign(x, eps):
  return 1 if x > eps else (-1 if x < -eps else 0)


def ref_curve(chi, c):
  return min(c.c4 / (1.0 + c.c5 * chi ** c.gamma), 1.0) * c.a + c.b


def reference(d, ref, p, setting='D', episode=0, velocity='instant', wait=False):
  """Per-step terms {name: (T, N)} from the printed formulas over explicit window slices."""
  W = p.window
  out = {k: np.zeros((T, N)) for k in ('v_x', 'f_vx', 'delta1', 'delta2', 'delta3', 'delta4',
                                       'delta5', 'chi3', 'chi5', 'r1', 'r2', 'g', 'reward')}
  for i in range(N):
    # History indexed by thesis time τ = k - W for k in 0..W+T: τ <= 0 is the padding.
    vs, fronts, thetas, rolls, pitches, irs, dots = [], [], [], [], [], [], []
    for k in range(W + T + 1):
      tau = k - W
      if tau <= 0:
        vs.append(np.zeros(3))
        fronts.append(np.array([1.0, 0.0, 0.0]))
        thetas.append(ref['joint_angle'][i])
        rolls.append(p.b_roll)
        pitches.append(p.b_pitch)
        irs.append(p.b_pb)
        dots.append(ref['joint_vel'][i] if tau == 0 else np.zeros(J))
      else:
        s = tau - 1
        if velocity == 'instant':
          vs.append(d['vel'][s, i] * DT)
        else:
          prev = d['pos'][s - 1, i] if s > 0 else ref['pos'][i]
          vs.append(d['pos'][s, i] - prev)
        fronts.append(d['front'][s, i])
        thetas.append(d['joint_angle'][s, i])
        rolls.append(d['roll'][s, i])
        pitches.append(d['pitch'][s, i])
        irs.append(d['ir_bottom'][s, i])
        dots.append(d['joint_vel'][s, i])
    # f_s(θ̇_τ, θ̇_{τ-1}) per joint, with the documented zero-sign rule (keep direction).
    flips = np.zeros((W + T + 1, J))
    for j in range(J):
      direction = 0
      for k in range(W + T + 1):
        sgn = ref_sign(dots[k][j], p.sign_eps)
        if sgn != 0:
          if direction != 0 and sgn != direction:
            flips[k, j] = 1.0
          direction = sgn
    for t in range(1, T + 1):
      window = range(t + W - W + 1, t + W + 1)   # k of τ = t-W+1 .. t
      assert len(window) == W
      d1 = 0.0
      for k in window:
        v, f = vs[k], fronts[k]
        sp = math.sqrt(sum(c * c for c in v))
        fn = math.sqrt(sum(c * c for c in f))
        cos = sum(a * b for a, b in zip(f, v)) / (fn * sp) if sp > p.v_eps * DT else 0.0
        d1 += max(cos, 0.0)
      d1 *= p.k_forward
      phi = [sum(abs(thetas[k][j] - thetas[k - 1][j]) / (RANGE[j, 1] - RANGE[j, 0])
                 for k in window) for j in range(J)]
      norm = math.sqrt(sum(x * x for x in phi))
      d2 = (p.k_legs * norm / (norm + p.c) * (sum(phi) / (norm * math.sqrt(J))) ** p.beta
            if norm > 0 else 0.0)
      chi3 = sum(abs(p.b_roll - rolls[k]) + abs(p.b_pitch - pitches[k]) for k in window)
      chi4 = sum(abs(p.b_pb - irs[k]) for k in window)
      chi5 = sum(flips[k, j] for j in range(J) for k in window) / J
      d3, d4, d5 = ref_curve(chi3, p.posture), ref_curve(chi4, p.height), ref_curve(chi5, p.reversal)
      vx = vs[t + W][0]
      fv = min(p.v_max, p.a * vx, p.a * (2 * p.v_max - vx))
      r1 = p.k1 * fv * d1 * d2 * d3 * d4 * d5
      if wait and t <= W:
        r1 = 0.0
      r2 = p.k2 * float(d['sees_led_front'][t - 1, i])
      g = 1.0 if r1 >= p.alpha else 0.0
      if setting == 'A':
        r = r1
      elif setting == 'B':
        r = r1 + r2
      elif setting == 'C':
        r = r1 if episode < p.e_r_change else r1 + r2
      else:
        r = r1 + g * r2
      for name, val in (('v_x', vx), ('f_vx', fv), ('delta1', d1), ('delta2', d2),
                        ('delta3', d3), ('delta4', d4), ('delta5', d5), ('chi3', chi3),
                        ('chi5', chi5), ('r1', r1), ('r2', r2), ('g', g), ('reward', r)):
        out[name][t - 1, i] = val
  return out


def assert_terms(got, want, names=None, rtol=2e-5, atol=1e-7):
  for name in names or want:
    np.testing.assert_allclose(got[name], want[name], rtol=rtol, atol=atol, err_msg=name)


# ---------------------------------------------------------------------------- tests
def test_table_b3_defaults():
  p = R.RewardParams()
  assert (p.k1, p.a, p.v_max, p.k2, p.e_r_change, p.alpha) == (1.0, 1.25, 0.024, 0.3, 50, 0.04)
  assert (p.k_forward, p.window, p.k_legs, p.c, p.beta) == (0.02, 50, 1.0, 2.0, 4.0)
  assert p.posture == DeltaCurve(10.0, 1.5e-2, 2.0, 0.7, 0.9)
  assert p.height == DeltaCurve(300.0, 0.2, 2.0, 0.66, 0.94)
  assert p.reversal == DeltaCurve(4.0e11, 8.0e-6, 6.0, 1.1, 0.9)
  assert p.b_pb == 0.5224


def test_f_vx_trapezoid():
  # Hand values of Eq 7.6 with a = 1.25, v_max = 0.024 (m/step).
  cases = {-0.01: -0.0125, 0.0: 0.0, 0.01: 0.0125, 0.0192: 0.024, 0.024: 0.024,
           0.0288: 0.024, 0.03: 0.0225, 0.048: 0.0, 0.06: -0.015}
  d, ref = trajectory()
  p = R.RewardParams()
  for vx, want in cases.items():
    dd = {k: v.copy() for k, v in d.items()}
    dd['vel'][:, :, 0] = vx / DT
    got = terms_of(REWARD, dd, ref, p)
    np.testing.assert_allclose(got['v_x'], vx, atol=1e-8)
    np.testing.assert_allclose(got['f_vx'], want, atol=1e-7, err_msg=str(vx))
  assert R.f_vx(jp.asarray(0.03), p) < R.f_vx(jp.asarray(0.024), p)


@pytest.mark.parametrize('sensitive', [False, True])
def test_windowed_terms_match_printed_formulas(sensitive):
  d, ref = trajectory()
  p = R.reward_params('D', **(SENSITIVE if sensitive else {}))
  got = terms_of(REWARD, d, ref, p)
  want = reference(d, ref, p)
  assert_terms(got, want)
  # The trajectory exercises what it should: the window fills then slides, the gate both
  # opens and stays shut, and δ3-δ5 move with χ under the sensitive curves.
  assert want['delta1'][W - 1, 0] == pytest.approx(1.0)       # full window, straight ahead
  assert want['delta1'][W // 2, 0] < 0.6                        # still half padding
  if not sensitive:
    assert want['g'].min() == 0.0 and want['g'].max() == 1.0
  else:
    for k in (3, 4, 5):
      assert np.ptp(want[f'delta{k}']) > 0.05, k
  # r1 = K1 f_vx Π δ (Eq 7.5) from the kernel's own terms.
  prod = np.prod([got[f'delta{k}'] for k in range(1, 6)], axis=0)
  np.testing.assert_allclose(got['r1'], p.k1 * got['f_vx'] * prod, rtol=1e-5, atol=1e-9)


def test_window_is_last_50_steps_only():
  # Whatever happened more than T_r1 steps ago no longer counts: two trajectories that
  # agree on their last 50 steps (and their step before, for the differences) agree on δ.
  d, ref = trajectory(1)
  e = {k: v.copy() for k, v in d.items()}
  cut = T - W - 1
  e['roll'][:cut] += 2.0
  e['ir_bottom'][:cut] = 0.0
  e['vel'][:cut] *= -1.0
  e['joint_angle'][:cut] += 0.3
  p = R.reward_params('D', **SENSITIVE)
  a, b = terms_of(REWARD, d, ref, p), terms_of(REWARD, e, ref, p)
  names = ['delta1', 'delta3', 'delta4', 'chi3']
  for k in names:
    np.testing.assert_allclose(a[k][-1], b[k][-1], rtol=1e-5, err_msg=k)
    assert not np.allclose(a[k][cut], b[k][cut]), k
  np.testing.assert_allclose(a['delta2'][-1], b['delta2'][-1], rtol=1e-5)


def test_reversals_are_literal_f_s_without_zero_velocities():
  # With no exact zero the sign rule is the printed f_s = [sign θ̇_τ != sign θ̇_{τ-1}].
  d, ref = trajectory(2)
  d['joint_vel'] = np.where(d['joint_vel'] == 0.0, 0.5, d['joint_vel'])
  ref['joint_vel'] = np.full((N, J), 0.1)
  got = terms_of(REWARD, d, ref, R.RewardParams())
  seq = np.concatenate([ref['joint_vel'][None], d['joint_vel']])   # τ = 0..T
  flips = (np.sign(seq[1:]) != np.sign(seq[:-1])).astype(float)     # (T, N, J), τ = 1..T
  for t in (10, W, T):
    want = flips[max(0, t - W):t].sum(axis=(0, 2)) / J
    np.testing.assert_allclose(got['chi5'][t - 1], want, rtol=1e-6)


@pytest.mark.parametrize('setting', R.SETTINGS)
def test_settings(setting):
  d, ref = trajectory()
  p = R.reward_params(setting)
  for episode in ((p.e_r_change - 1, p.e_r_change, p.e_r_change + 1) if setting == 'C' else (3,)):
    got = terms_of(REWARD, d, ref, p, episode)
    want = reference(d, ref, p, setting, episode)
    assert_terms(got, want, ['r1', 'r2', 'g', 'reward'])
    r1, r2 = got['r1'], got['r2']
    if setting == 'A' or (setting == 'C' and episode < 50):
      np.testing.assert_array_equal(got['reward'], r1)
    elif setting in ('B', 'C'):
      np.testing.assert_allclose(got['reward'], r1 + r2, rtol=1e-6)
    else:
      np.testing.assert_allclose(got['reward'], r1 + (r1 >= 0.04) * r2, rtol=1e-6)
  if setting == 'D':
    # The gate really cuts r2 somewhere and lets it through somewhere else.
    shut, open_ = (got['r1'] < 0.04) & (got['r2'] > 0), (got['r1'] >= 0.04) & (got['r2'] > 0)
    assert shut.any() and open_.any()
    np.testing.assert_array_equal(got['reward'][shut], got['r1'][shut])


def test_setting_c_switch_is_traced_inside_scan():
  d, ref = trajectory()
  p = R.reward_params('C')
  infos, reference0 = info(d), info(ref)

  def episodes(p):
    def body(_, ep):
      return None, R.rollout(REWARD, infos, reference0, p, ep)['reward'].sum()
    return jax.lax.scan(body, None, jp.arange(48, 53))[1]

  got = np.asarray(jax.jit(episodes)(p))
  r1 = reference(d, ref, p, 'A')['r1'].sum()
  both = reference(d, ref, p, 'B')['reward'].sum()
  np.testing.assert_allclose(got, [r1, r1, both, both, both], rtol=1e-5)


def test_terrain_schedule():
  assert bool(R.terrain_is_rough('D1', 0)) and not bool(R.terrain_is_rough('D', 500))
  assert not bool(R.terrain_is_rough('D2', R.E_TERRAIN_CHANGE - 1))
  assert bool(R.terrain_is_rough('D2', R.E_TERRAIN_CHANGE))
  assert R.E_TERRAIN_CHANGE == 70
  for name in ('D1', 'D2'):
    assert R.reward_params(name) == R.reward_params('D')


def test_wait_and_displacement_options():
  d, ref = trajectory(3)
  p = R.reward_params('D')
  got = terms_of(WAIT, d, ref, p)
  assert_terms(got, reference(d, ref, p, wait=True), ['r1', 'reward', 'delta1'])
  assert np.all(got['r1'][:W] == 0.0) and np.any(got['r1'][W:] != 0.0)
  d['pos'] = d['pos'] + np.random.default_rng(4).normal(0, 0.003, d['pos'].shape)
  got = terms_of(DISP, d, ref, p)
  assert_terms(got, reference(d, ref, p, velocity='displacement'),
               ['v_x', 'f_vx', 'delta1', 'r1', 'reward'])


def test_scan_equals_python_loop():
  d, ref = trajectory()
  p = R.reward_params('D', **SENSITIVE)
  scanned = terms_of(REWARD, d, ref, p, 7)
  step = jax.jit(REWARD.step)
  state = R.init(N, info(ref), p)
  for t in range(T):
    state, reward, terms = step(state, at(d, t), p, jp.asarray(7, jp.int32))
    np.testing.assert_allclose(np.asarray(reward), scanned['reward'][t], rtol=1e-6, atol=1e-9)
    for k in ('r1', 'delta2', 'delta5'):
      np.testing.assert_allclose(np.asarray(terms[k]), scanned[k][t], rtol=1e-6, atol=1e-9)
  assert int(state.t) == T and state.forward.shape == (W, N)


def test_vmap_over_params_and_scenes():
  (d0, ref0), (d1, ref1) = trajectory(0), trajectory(5)
  pa = R.reward_params('A', k1=2.0)
  pd = R.reward_params('D', **SENSITIVE)
  stack = lambda *xs: jax.tree.map(lambda *a: jp.stack([jp.asarray(v) for v in a]), *xs)
  ep = jp.asarray(3, jp.int32)
  one_run = lambda infos, refs, p, episode: R.rollout(REWARD, infos, refs, p, episode)
  v = jax.jit(jax.vmap(jax.vmap(one_run, (None, None, 0, None)), (0, 0, None, None)))
  got = jax.device_get(v(stack(info(d0), info(d1)), stack(info(ref0), info(ref1)),
                         stack(pa, pd), ep))
  for s, (d, ref) in enumerate([(d0, ref0), (d1, ref1)]):
    for k, p in enumerate([pa, pd]):
      one = terms_of(REWARD, d, ref, p, 3)
      np.testing.assert_allclose(got['reward'][s, k], one['reward'], rtol=1e-6, atol=1e-9)
  assert not np.allclose(got['reward'][:, 0], got['reward'][:, 1])


def test_nan_input_poisons_the_reward():
  d, ref = trajectory()
  d['vel'][20, 1, 0] = np.nan
  got = terms_of(REWARD, d, ref, R.reward_params('D'))
  assert np.all(np.isfinite(got['reward'][:20]))
  # Every robot of the scene, every later step, including after the NaN left the window.
  assert np.all(np.isnan(got['reward'][20:])) and np.all(np.isnan(got['r1'][-1]))
  assert not got['valid'][20:].any() and got['valid'][:20].all()
  d, ref = trajectory()
  ref['joint_angle'][0, 3] = np.inf
  got = terms_of(REWARD, d, ref, R.reward_params('B'))
  assert not np.isfinite(got['reward']).any()


def test_validation():
  with pytest.raises(ValueError, match='setting.*allowed'):
    R.reward_params('E')
  with pytest.raises(ValueError, match='allowed fields'):
    R.reward_params('A', k_3=1.0)
  with pytest.raises(ValueError, match='window_start.*allowed'):
    R.RewardConfig(window_start='fill')
  with pytest.raises(ValueError, match='velocity.*allowed'):
    R.RewardConfig(velocity='mean')
  with pytest.raises(ValueError, match='terrain_is_rough'):
    R.terrain_is_rough("D'", 0)
  d, ref = trajectory()
  state = R.init(N, info(ref), R.RewardParams(window=5))
  assert state.joint_move.shape == (5, N, J)
  with pytest.raises(ValueError, match='window'):
    R.step(state, at(d, 0), R.RewardParams(), 0)
  with pytest.raises(ValueError, match='window'):
    R.init(N, info(ref), R.RewardParams(window=0))


def test_short_window_wraps_many_times():
  # T_r1 = 5 over 80 steps: the ring buffer wraps 16 times and still equals the slices.
  d, ref = trajectory(6)
  p = R.reward_params('B', window=5, k_forward=0.2, **SENSITIVE)
  assert_terms(terms_of(REWARD, d, ref, p), reference(d, ref, p, 'B'))


def test_gate_boundary_and_combine():
  # Eq 7.8 at its threshold (x >= α opens) and each setting's combination, by hand.
  r1 = jp.asarray([0.0399, 0.04, 0.05, -0.01], jp.float32)
  r2 = jp.asarray([0.3, 0.3, 0.3, 0.3], jp.float32)
  np.testing.assert_array_equal(R.gate(r1, 0.04), [0.0, 1.0, 1.0, 0.0])
  want = {'A': [0.0399, 0.04, 0.05, -0.01], 'B': [0.3399, 0.34, 0.35, 0.29],
          'D': [0.0399, 0.34, 0.35, -0.01]}
  for setting, values in want.items():
    got, _ = R.combine(r1, r2, R.reward_params(setting), 0)
    np.testing.assert_allclose(got, values, rtol=1e-6, err_msg=setting)
  for episode, values in ((49, want['A']), (50, want['B'])):
    got, _ = R.combine(r1, r2, R.reward_params('C'), episode)
    np.testing.assert_allclose(got, values, rtol=1e-6, err_msg=str(episode))
  assert np.isnan(R.gate(jp.asarray(np.nan), 0.04))


def test_trainings_of_several_settings_reward_as_their_settings():
  """The stacked per-training params of a run of settings A-D (``train.training_reward_params``,
  vmapped like the trainings): A's trainings weight r2 by 0, B's by 1, C's by 0 before
  E_r_change, D's by the gate g(r1); each training's terms equal its single setting's."""
  import dataclasses
  from mjxswarm.experiments import ch7
  from mjxswarm.rl import train
  d, ref = trajectory()
  c = ch7.ch7_line('A,B,C,D')  # the task's constants (k2 here) are every setting's
  c = dataclasses.replace(c, seeds=2, task=dataclasses.replace(c.task, reward_params=R.reward_params('A', k2=0.5)))
  stacked = train.training_reward_params(c)
  assert jax.tree.leaves(stacked)[0].shape == (8,)
  many = jax.jit(jax.vmap(lambda q: R.rollout(REWARD, info(d), info(ref), q, jp.asarray(3, jp.int32))))
  got = jax.device_get(many(stacked))
  for i, s in enumerate(c.training_settings):
    one = terms_of(REWARD, d, ref, R.reward_params(s, k2=0.5), 3)
    np.testing.assert_allclose(got['reward'][i], one['reward'], rtol=1e-6, atol=1e-9, err_msg=s)
    w, r1 = got['r2_weight'][i], got['r1'][i]
    if s in ('A', 'C'):
      np.testing.assert_array_equal(w, 0.0)
      np.testing.assert_array_equal(got['reward'][i], r1)
    elif s == 'B':
      np.testing.assert_array_equal(w, 1.0)
    else:
      np.testing.assert_array_equal(w, (r1 >= 0.04).astype(np.float32))
      assert (w == 0).any() and (w == 1).any()  # the gate shuts r2 somewhere, opens it elsewhere
