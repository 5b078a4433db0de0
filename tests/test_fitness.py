"""Fitness kernels (mjxswarm.evo.fitness) against the thesis formulas written out in plain Python.

Every reference below re-implements the printed equation (Ch3 Eq 3.2-3.5, Ch4 Eq 4.1-4.7,
App. A.1 Eq A.1-A.4, Ch5 Eq 5.1-5.5) with loops over robots, joints and steps on numpy
arrays, and the kernel runs through ``lax.scan`` over the stacked StepInfo.  Trajectories
are tiny (3 robots, 12 steps) and share one shape, so each kernel compiles once.
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.evo import fitness as F
from mjxswarm.measures.stepinfo import DeltaCurve, StepInfo

N, T, J = 3, 12, 12
RANGE = np.array([[-0.7, 0.7], [-0.5, 0.8]] * 6)  # (12, 2) lo, hi

FIT3 = F.ch3_fitness()
FIT4 = F.ch4_fitness()
FIT5 = F.ch5_fitness()
FIT4_FINAL = F.ch4_fitness(F.FitnessConfig(velocity='final'))
run = jax.jit(F.accumulate, static_argnums=0)

# Eq 4.4 constants under which δ3-δ5 move with χ on 12-step trajectories (the Table B.1
# curves saturate at a + b there).
SENSITIVE = F.DeltaParams(
    c3=2.0, beta=2.0,
    posture=DeltaCurve(c4=1.0, c5=0.5, gamma=1.5, a=0.7, b=0.3),
    height=DeltaCurve(c4=1.2, c5=2.0, gamma=2.0, a=0.66, b=0.34),
    reversal=DeltaCurve(c4=1.0, c5=1.0, gamma=1.0, a=1.0, b=0.0))


# ---------------------------------------------------------------------------- trajectories
def blank():
  """A trajectory dict of numpy arrays (T leading): standing robots facing +x."""
  front = np.zeros((T, N, 3))
  front[..., 0] = 1.0
  return dict(pos=np.zeros((T, N, 3)), vel=np.zeros((T, N, 3)), front=front,
              roll=np.zeros((T, N)), pitch=np.zeros((T, N)), ir_bottom=np.full((T, N), 0.5224),
              joint_angle=np.zeros((T, N, J)), joint_range=np.broadcast_to(RANGE, (T, J, 2)).copy(),
              joint_vel=np.zeros((T, N, J)), sees_led_front=np.zeros((T, N), bool),
              climbs=np.zeros((T, N), np.int32), target=np.full((T, N), -1, np.int32),
              step=np.arange(1, T + 1, dtype=np.int32))


def random_traj(seed=0):
  rng = np.random.default_rng(seed)
  d = blank()
  d['pos'] = np.cumsum(rng.normal(0.3, 0.5, (T, N, 3)), axis=0) * [1.0, 0.3, 0.02] + [0.0, 0.0, 0.15]
  d['vel'] = rng.normal(0.0, 0.5, (T, N, 3))
  d['vel'][3, 1] = 0.0                       # a robot at rest for one step: cosine 0
  f = rng.normal(size=(T, N, 3))
  d['front'] = f / np.linalg.norm(f, axis=-1, keepdims=True)
  d['roll'] = rng.normal(0.0, 0.3, (T, N))
  d['pitch'] = rng.normal(0.0, 0.3, (T, N))
  d['ir_bottom'] = rng.uniform(0.0, 1.0, (T, N))
  d['joint_angle'] = rng.uniform(RANGE[:, 0], RANGE[:, 1], (T, N, J))
  v = rng.normal(0.0, 1.0, (T, N, J))
  v[rng.uniform(size=v.shape) < 0.2] = 0.0   # exact zeros exercise the sign convention
  d['joint_vel'] = v
  d['sees_led_front'] = rng.uniform(size=(T, N)) < 0.6
  d['climbs'] = np.cumsum(rng.uniform(size=(T, N)) < 0.2, axis=0).astype(np.int32)
  d['target'] = rng.integers(-1, 2, (T, N)).astype(np.int32)
  return d


def info(d) -> StepInfo:
  return StepInfo(**{k: jp.asarray(v) for k, v in d.items()})


def at(d, t) -> StepInfo:
  return StepInfo(**{k: jp.asarray(v[t]) for k, v in d.items()})


def scalars(terms):
  return {k: float(v) for k, v in jax.device_get(terms).items()}


# ---------------------------------------------------------------------------- references
def ref_sign(x, eps):
  return 1 if x > eps else (-1 if x < -eps else 0)


def ref_gait(d, dp, velocity='mean', angle0=None):
  """δ1-δ5 as printed (Eq 4.2-4.4, A.1-A.4) plus the module's documented conventions."""
  cos_i, speed_i, delta2_sum, chi3, chi4, chi5 = [], [], 0.0, [], [], []
  for i in range(N):
    cs, sp = [], []
    for t in range(T):
      v, f = d['vel'][t, i], d['front'][t, i]
      s = math.sqrt(sum(c * c for c in v))
      fn = math.sqrt(sum(c * c for c in f))
      cs.append(sum(a * b for a, b in zip(f, v)) / (fn * s) if s > dp.v_eps else 0.0)
      sp.append(s)
    cos_i.append(cs[-1] if velocity == 'final' else sum(cs) / T)
    speed_i.append(sp[-1] if velocity == 'final' else sum(sp) / T)
    phi = []
    for j in range(J):
      lo, hi = RANGE[j]
      prev = d['joint_angle'][0, i, j] if angle0 is None else angle0[i, j]
      total = 0.0
      for t in range(T):
        total += abs(d['joint_angle'][t, i, j] - prev) / (hi - lo)
        prev = d['joint_angle'][t, i, j]
      phi.append(total)
    norm = math.sqrt(sum(p * p for p in phi))
    if norm > 0:
      delta2_sum += norm / (norm + dp.c3) * (sum(phi) / (norm * math.sqrt(J))) ** dp.beta
    chi3.append(sum(abs(dp.b_roll - d['roll'][t, i]) + abs(dp.b_pitch - d['pitch'][t, i])
                    for t in range(T)))
    chi4.append(sum(abs(dp.b_irb - d['ir_bottom'][t, i]) for t in range(T)))
    flips = 0
    for j in range(J):
      direction = 0
      for t in range(T):
        s = ref_sign(d['joint_vel'][t, i, j], dp.sign_eps)
        if s != 0:
          if direction != 0 and s != direction:
            flips += 1
          direction = s
    chi5.append(flips / J)

  def curve(chis, c):
    return sum(min(c.c4 / (1 + c.c5 * x ** c.gamma), 1.0) * c.a + c.b for x in chis) / N

  return dict(delta1=dp.k_forward * max(sum(cos_i) / N, 0.0), delta2=dp.k_legs * delta2_sum / N,
              delta3=curve(chi3, dp.posture), delta4=curve(chi4, dp.height),
              delta5=curve(chi5, dp.reversal), chi3=sum(chi3) / N, chi4=sum(chi4) / N,
              chi5=sum(chi5) / N, speed=speed_i)


def ref_walk(pos, c1, c2, alpha, s, xt):
  """max(Σ_i 1 / (c1 + |x_t - x̃_i|^α) - c2, 0), x̃_i = (min(x_i, S), y_i, z_i)."""
  total = 0.0
  for x, y, z in pos:
    dist = math.sqrt((xt[0] - min(x, s)) ** 2 + (xt[1] - y) ** 2 + (xt[2] - z) ** 2)
    total += 1.0 / (c1 + dist ** alpha)
  return max(total - c2, 0.0)


def ref_follow(d, threshold):
  return sum(1 for t in range(T) for i in range(N)
             if d['sees_led_front'][t, i] and d['pos'][t, i, 0] > threshold)


def ref_ch3(d, p):
  g = ref_gait(d, p.delta)
  f1 = ref_walk(d['pos'][-1], p.c1, p.c2, p.alpha, p.x_limit, p.x_target)
  fit1 = f1 * g['delta1'] * g['delta2']
  fit2 = ref_follow(d, p.follow_x)
  fit3 = sum(int(d['climbs'][-1, i]) + (d['pos'][-1, i, 0] > p.x_step) for i in range(N))
  return dict(g, f1=f1, fitness_1=fit1, fitness_2=fit2, fitness_3=fit3,
              total=p.k1 * fit1 + p.k2 * fit2 + p.k3 * fit3)


def ref_ch4(d, p, velocity='mean'):
  g = ref_gait(d, p.delta, velocity)
  f1 = ref_walk(d['pos'][-1], p.c1, p.c2, p.alpha, p.x_limit, p.x_target)
  x = f1 * g['delta1'] * g['delta2']
  dist = max(p.x_target[0] - p.x_limit, 0.0)
  x_max = p.x_max if p.x_max > 0 else (max(N / (p.c1 + dist ** p.alpha) - p.c2, 0.0)
                                       * p.delta.k_forward * p.delta.k_legs)
  y = g['delta3'] * g['delta4'] * g['delta5']
  gate = y if x >= p.rho * x_max else 1.0
  fit1 = f1 * (g['delta1'] * g['delta2'] if p.use_deltas > 0.5 else 1.0) * (gate if p.use_gate > 0.5 else 1.0)
  fit2 = ref_follow(d, p.follow_x)
  return dict(g, f1=f1, x_max=x_max, gate=gate, fitness_1=fit1, fitness_2=fit2,
              total=p.k1 * fit1 + p.k2 * fit2)


def ref_entries(targets, reference=None):
  """Eq 5.4 with alternation: an entry counts unless into the target visited last."""
  count, area, last = 0, reference, reference
  for t, k in enumerate(targets):
    if t == 0 and reference is None:
      area = last = k
      continue
    if k >= 0 and k != area:
      if k != last:
        count += 1
      last = k
    area = k
  return count


def ref_ch5(d, p, reference=None):
  g = ref_gait(d, p.delta)
  v_bar = sum(g['speed']) / N * p.control_dt
  f_v = min(p.a * v_bar, p.a * (2 * p.v_max - v_bar), p.v_max)
  x = f_v * g['delta1'] * g['delta2']
  gate = g['delta3'] * g['delta4'] * g['delta5'] if x >= p.alpha else 1.0
  fit2 = sum(ref_entries(list(d['target'][:, i]), None if reference is None else reference[i])
             for i in range(N))
  return dict(g, v_bar=v_bar, f_v=f_v, gate=gate, fitness_1=x * gate, fitness_2=fit2,
              total=p.k1 * x * gate + p.k2 * fit2)


def assert_terms(got, want, keys=None, rtol=2e-5, atol=1e-7):
  for k in keys or [k for k in want if k != 'speed']:
    np.testing.assert_allclose(got[k], want[k], rtol=rtol, atol=atol, err_msg=k)


# ---------------------------------------------------------------------------- whole kernels
@pytest.mark.parametrize('seed', [0, 1])
def test_ch3_matches_printed_formulas(seed):
  d = random_traj(seed)
  # S inside the trajectory's x range so that the clamp binds for some robots
  p = F.Ch3Params(x_limit=float(np.median(d['pos'][-1, :, 0])), x_target=(30.0, 0.5, 0.0),
                  c2=0.05, follow_x=1.0, x_step=float(d['pos'][-1, 1, 0]) - 0.01,
                  delta=F.DeltaParams(c3=0.0, beta=1.0))
  got = scalars(run(FIT3, info(d), p))
  assert got['valid'] == 1.0
  assert_terms(got, ref_ch3(d, p), ['f1', 'delta1', 'delta2', 'fitness_1', 'fitness_2',
                                    'fitness_3', 'total'])


@pytest.mark.parametrize('params', [F.Ch4Params(), F.Ch4Params(delta=SENSITIVE, rho=0.0),
                                    F.Ch4Params(delta=SENSITIVE, rho=0.6, x_target=(5.0, 0.0, 0.2),
                                                x_limit=3.0, follow_x=0.5)])
def test_ch4_matches_printed_formulas(params):
  d = random_traj(2)
  d['joint_vel'][:, 2] *= 1e-3  # small jitter still counts with sign_eps = 0
  got = scalars(run(FIT4, info(d), params))
  assert_terms(got, ref_ch4(d, params))


def test_ch5_matches_printed_formulas():
  d = random_traj(3)
  d['vel'] *= 0.8 * 0.024 * 30 / np.linalg.norm(d['vel'], axis=-1, keepdims=True).mean()
  for p in (F.Ch5Params(), F.Ch5Params(delta=SENSITIVE, alpha=0.0)):
    got = scalars(run(FIT5, info(d), p))
    assert_terms(got, ref_ch5(d, p))


def test_scan_equals_python_loop():
  d = random_traj(4)
  for fit, p in ((FIT3, F.ch3_params('env1')), (FIT4, F.Ch4Params(delta=SENSITIVE)),
                 (FIT5, F.Ch5Params(delta=SENSITIVE))):
    acc = fit.init(N)
    for t in range(T):
      acc = fit.update(acc, at(d, t), p)
    loop = scalars(fit.finalize(acc, p))
    scan = scalars(run(fit, info(d), p))
    assert loop.keys() == scan.keys()
    for k in loop:
      np.testing.assert_allclose(scan[k], loop[k], rtol=1e-6, atol=1e-9, err_msg=k)


def test_vmap_over_scenes_equals_each_scene():
  d0, d1 = random_traj(5), random_traj(6)
  both = jax.tree.map(lambda a, b: jp.stack([a, b]), info(d0), info(d1))
  p = F.Ch4Params(delta=SENSITIVE)
  batched = jax.device_get(jax.jit(jax.vmap(lambda i: F.accumulate(FIT4, i, p)))(both))
  for s, d in enumerate((d0, d1)):
    single = scalars(run(FIT4, info(d), p))
    for k in single:
      np.testing.assert_allclose(batched[k][s], single[k], rtol=1e-6, atol=1e-9, err_msg=k)


# ---------------------------------------------------------------------------- single terms
def test_s_clamp_of_fitness_1():
  """x̃_i = (min(x_i, S), y_i, z_i): beyond S, walking further gains nothing (Eq 3.2)."""
  p = F.Ch3Params(x_limit=2.0, x_target=(10.0, 0.0, 0.0), c2=0.0)
  results = []
  for final_x in ((1.5, 2.5, 9.0), (1.5, 5.0, 4.0), (1.0, 5.0, 4.0)):
    d = blank()
    d['pos'][-1, :, 0] = final_x
    results.append(scalars(run(FIT3, info(d), p))['f1'])
  at_s = 1 / (1 + math.sqrt(8.5)) + 2 / (1 + math.sqrt(8.0))  # x = 1.5, then two at S = 2
  np.testing.assert_allclose(results[0], at_s, rtol=1e-6)   # 2.5 and 9.0 both count as S
  np.testing.assert_allclose(results[1], results[0], rtol=1e-6)
  assert results[2] < results[1]                              # below S it still matters


def test_table_3_2_c2_leaves_one_robot_no_fitness_1():
  """Eq 3.2 with Table 3.2's c2 (set for ten robots) is 0 for one robot anywhere up to S, so
  setting D's Env-2 fitness_1 carries no selection; ten robots score, more the further on."""
  p = F.ch3_params('env2')
  walk = lambda x: float(F.walk_base(jp.stack([x, jp.zeros_like(x), jp.zeros_like(x)], -1),
                                     p.c1, p.c2, p.alpha, p.x_limit, p.x_target))
  for x in (-2.0, 0.0, 10.0, 16.5, 45.0, 60.0):
    assert walk(jp.array([x])) == 0.0
  ten = [walk(jp.full(10, x)) for x in (0.0, 10.0, 12.0, 45.0)]
  assert 0.0 < ten[0] < ten[1] < ten[2] < ten[3]
  # about 5e-6 per metre for the ten near x = 0: c2 cancels the start value (pseudo-linear)
  np.testing.assert_allclose(ten[1] - ten[0], 10 / (1 + math.sqrt(9990.0)) - 10 / 101.0, rtol=1e-2)


def test_follow_counted_only_while_beyond_I():
  d = blank()
  d['pos'][:, :, 0] = np.arange(T)[:, None]                  # x = 0, 1, ..., 11
  d['sees_led_front'][:, 0] = True                            # sees an LED at every step
  d['sees_led_front'][::2, 1] = True                          # at t = 0, 2, ..., 10
  p = F.Ch3Params(follow_x=6.5)
  got = scalars(run(FIT3, info(d), p))
  # robot 0: x = 7..11 -> 5 steps; robot 1: t = 8, 10 -> 2; robot 2 never sees one.
  assert got['fitness_2'] == 7.0
  assert scalars(run(FIT4, info(d), F.Ch4Params(follow_x=6.5)))['fitness_2'] == 7.0


def test_delta1_is_cosine_of_front_and_velocity():
  d = blank()
  d['vel'][:, :, 0] = 0.6                                     # all travel along +x
  d['front'][:, 1] = (0.0, 1.0, 0.0)                          # robot 1 walks sideways
  d['front'][:, 2] = (-1.0, 0.0, 0.0)                         # robot 2 walks backwards
  p = F.Ch4Params(delta=F.DeltaParams(k_forward=2.0))
  assert scalars(run(FIT4, info(d), p))['delta1'] == pytest.approx(0.0, abs=1e-7)  # (1+0-1)/3
  d['front'][:, 2] = (0.5, math.sqrt(3) / 2, 0.0)             # 60 deg off: cos = 0.5
  np.testing.assert_allclose(scalars(run(FIT4, info(d), p))['delta1'], 2.0 * 1.5 / 3, rtol=1e-6)
  d['front'][:, :] = (-1.0, 0.0, 0.0)                         # everybody backwards: clamped
  assert scalars(run(FIT4, info(d), p))['delta1'] == 0.0
  d['front'][:, :] = (1.0, 0.0, 0.0)
  d['vel'][:6] = 0.0                                          # at rest for half the time
  np.testing.assert_allclose(scalars(run(FIT4, info(d), p))['delta1'], 2.0 * 0.5, rtol=1e-6)
  final = scalars(run(FIT4_FINAL, info(d), p))['delta1']      # last step only
  np.testing.assert_allclose(final, 2.0, rtol=1e-6)


def test_delta2_rewards_using_legs_equally():
  d = blank()
  span = RANGE[:, 1] - RANGE[:, 0]
  d['joint_angle'][:, 0] = RANGE[:, 0] + 0.05 * span * (np.arange(T) % 2)[:, None]  # all joints
  d['joint_angle'][:, 1, 3] = RANGE[3, 0] + 0.05 * span[3] * (np.arange(T) % 2)      # one joint
  c3, beta = 0.5, 4.0
  p = F.Ch4Params(delta=F.DeltaParams(c3=c3, beta=beta))
  per_joint = 0.05 * (T - 1)                   # φ_i,j: 11 swings of 5 % of the range
  norm0 = per_joint * math.sqrt(12)
  robot0 = norm0 / (norm0 + c3) * 1.0 ** beta  # cos(φ, 1) = 1
  robot1 = per_joint / (per_joint + c3) * (1 / math.sqrt(12)) ** beta
  want = (robot0 + robot1 + 0.0) / 3           # robot 2 never moves: 0
  np.testing.assert_allclose(scalars(run(FIT4, info(d), p))['delta2'], want, rtol=1e-6)


def test_delta5_counts_sign_reversals_exactly():
  """Zero velocity has no direction and keeps the last one; a first move is no reversal."""
  d = blank()
  d['joint_vel'][:, 0, :] = 1.0
  d['joint_vel'][:, 0, 0] = [1, 1, -1, 0, -1, 1, 0, 0, 1, -1, -1, -1]        # 3 reversals
  d['joint_vel'][:, 1, 5] = [0, 0, 0, 1, -1, 1, -1, 1, -1, 1, -1, 1]          # 8 reversals
  d['joint_vel'][:, 2, :] = np.where(np.arange(T) % 2 == 0, 0.3, -0.2)[:, None]  # 11 each
  chi = np.array([3 / 12, 8 / 12, 11.0])
  p = F.Ch4Params(delta=SENSITIVE)           # δ5 = mean_i 1 / (1 + χ_i)
  got = scalars(run(FIT4, info(d), p))
  np.testing.assert_allclose(got['chi5'], chi.mean(), rtol=1e-6)
  np.testing.assert_allclose(got['delta5'], np.mean(1 / (1 + chi)), rtol=1e-6)
  # jitter at or below sign_eps has no direction: robot 2 still reverses, robot 0's
  # ±1 pattern too, a ±1e-4 wobble does not
  d['joint_vel'][:, 1, 5] *= 1e-4
  eps = SENSITIVE.replace(sign_eps=1e-3)
  got = scalars(run(FIT4, info(d), F.Ch4Params(delta=eps)))
  np.testing.assert_allclose(got['chi5'], (3 / 12 + 0 + 11) / 3, rtol=1e-6)


def test_delta3_delta4_posture_and_height():
  d = blank()
  d['roll'][:, 2] = math.pi                          # robot 2 lies upside down
  d['pitch'][:, 1] = -0.1
  d['ir_bottom'][:, 0] = 0.3                         # robot 0 sags
  got = scalars(run(FIT4, info(d), F.Ch4Params(delta=SENSITIVE)))
  chi3 = np.array([0.0, 0.1 * T, math.pi * T])
  chi4 = np.array([0.2224 * T, 0.0, 0.0])
  c, h = SENSITIVE.posture, SENSITIVE.height
  want3 = np.mean(np.minimum(c.c4 / (1 + c.c5 * chi3 ** c.gamma), 1) * c.a + c.b)
  want4 = np.mean(np.minimum(h.c4 / (1 + h.c5 * chi4 ** h.gamma), 1) * h.a + h.b)
  np.testing.assert_allclose([got['delta3'], got['delta4']], [want3, want4], rtol=1e-5)


def test_gate_switches_at_rho_x_max():
  d = random_traj(7)
  d['vel'][..., :] = d['front'] * 0.5               # forward walking: δ1 = 1
  base = F.Ch4Params(delta=SENSITIVE, x_target=(5.0, 0.0, 0.0), x_limit=3.0)
  t = scalars(run(FIT4, info(d), base))
  x = t['f1'] * t['delta1'] * t['delta2']
  y = t['delta3'] * t['delta4'] * t['delta5']
  assert x > 0 and abs(y - 1) > 0.05
  # derived x_max: every robot at (S, 0, 0), δ1 = K_δ1, δ2 -> K_δ2
  np.testing.assert_allclose(t['x_max'], 3 / (1 + math.sqrt(2.0)) - 0.01, rtol=1e-6)
  rho = 0.5
  opened = scalars(run(FIT4, info(d), base.replace(rho=rho, x_max=x / rho * 0.999)))
  closed = scalars(run(FIT4, info(d), base.replace(rho=rho, x_max=x / rho * 1.001)))
  np.testing.assert_allclose(opened['fitness_1'], x * y, rtol=1e-5)
  np.testing.assert_allclose(closed['fitness_1'], x, rtol=1e-5)
  assert (opened['gate_open'], closed['gate_open']) == (1.0, 0.0)
  # Ch5's g(x, y) with α
  v = scalars(run(FIT5, info(d), F.Ch5Params(delta=SENSITIVE)))
  x5 = v['f_v'] * v['delta1'] * v['delta2']
  y5 = v['delta3'] * v['delta4'] * v['delta5']
  lo = scalars(run(FIT5, info(d), F.Ch5Params(delta=SENSITIVE, alpha=x5 * 0.999)))
  hi = scalars(run(FIT5, info(d), F.Ch5Params(delta=SENSITIVE, alpha=x5 * 1.001)))
  np.testing.assert_allclose([lo['fitness_1'], hi['fitness_1']], [x5 * y5, x5], rtol=1e-5)


@pytest.mark.parametrize('v_bar, want', [(0.012, 1.25 * 0.012),           # rising edge
                                         (0.0192, 0.024),                 # knee a v̄ = v_max
                                         (0.024, 0.024),                  # at v_max
                                         (0.040, 1.25 * (0.048 - 0.040)),  # falling edge
                                         (0.060, 1.25 * (0.048 - 0.060))])  # past 2 v_max: < 0
def test_speed_trapezoid_around_v_max(v_bar, want):
  d = blank()
  rng = np.random.default_rng(8)
  direction = rng.normal(size=(T, N, 3))
  d['vel'] = direction / np.linalg.norm(direction, axis=-1, keepdims=True) * v_bar * 30.0  # m/s
  got = scalars(run(FIT5, info(d), F.Ch5Params()))
  np.testing.assert_allclose(got['v_bar'], v_bar, rtol=1e-5)
  np.testing.assert_allclose(got['f_v'], want, rtol=1e-4, atol=1e-8)


def test_target_entries_alternate():
  d = blank()
  d['target'][:, 0] = [-1, 0, 0, -1, 1, -1, 1, -1, 0, 0, -1, -1]  # 0, 1, (1), 0 -> 3
  d['target'][:, 1] = [0, 0, -1, 0, -1, 1, 1, 1, 0, 1, -1, -1]    # starts in 0: (0), 1, 0, 1 -> 3
  got = scalars(run(FIT5, info(d), F.Ch5Params()))
  assert got['fitness_2'] == 6.0
  # with the reset state (all outside) as reference robot 1's start in 0 is an entry too
  ref = at(blank(), 0)
  with_ref = scalars(run(FIT5, info(d), F.Ch5Params(), ref))
  assert with_ref['fitness_2'] == 7.0
  assert with_ref['fitness_2'] == sum(ref_entries(list(d['target'][:, i]), -1) for i in range(N))


def test_reference_state_gives_first_joint_difference():
  d = random_traj(9)
  ref = at(blank(), 0)                                # joints at 0 at reset
  p = F.Ch4Params(delta=SENSITIVE)
  got = scalars(run(FIT4, info(d), p, ref))
  assert_terms(got, ref_gait(d, SENSITIVE, angle0=np.zeros((N, J))), ['delta2'])
  assert abs(got['delta2'] - scalars(run(FIT4, info(d), p))['delta2']) > 1e-4


def test_fitness_3_counts_climbs_and_robots_past_the_step():
  d = blank()
  d['climbs'][5:, 0] = 1
  d['climbs'][9:, 0] = 2
  d['climbs'][7:, 2] = 1
  d['pos'][-1, :, 0] = (3.0, 16.6, 12.0)            # robot 1 is past x_step at the end
  got = scalars(run(FIT3, info(d), F.Ch3Params()))
  assert got['fitness_3'] == 4.0


# ---------------------------------------------------------------------------- weights, params
def test_total_is_linear_in_weights():
  d = random_traj(10)
  d['vel'][..., :] = d['front'] * 0.5              # forward walking, so δ1 > 0
  p = F.Ch3Params(x_target=(30.0, 0.0, 0.0), follow_x=0.0, x_step=2.0)
  t = scalars(run(FIT3, info(d), p))
  assert min(t['fitness_1'], t['fitness_2'], t['fitness_3']) > 0
  for k1, k2, k3 in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (2.0, -3.0, 0.5)):
    got = scalars(run(FIT3, info(d), p.replace(k1=k1, k2=k2, k3=k3)))
    np.testing.assert_allclose(got['total'], k1 * t['fitness_1'] + k2 * t['fitness_2']
                               + k3 * t['fitness_3'], rtol=1e-5)
    assert got['fitness_2'] == t['fitness_2']


def test_params_vmap_two_weight_sets():
  d = random_traj(11)
  d['vel'][..., :] = d['front'] * 0.5
  sets = [F.Ch4Params(delta=SENSITIVE, k1=1.0, k2=0.5, follow_x=0.0),
          F.Ch4Params(delta=SENSITIVE, k1=3190.7, k2=0.0, follow_x=0.0)]
  stacked = jax.tree.map(lambda *x: jp.stack([jp.asarray(v, jp.float32) for v in x]), *sets)
  both = jax.device_get(jax.jit(jax.vmap(lambda p: F.accumulate(FIT4, info(d), p)))(stacked))
  for s, p in enumerate(sets):
    single = scalars(run(FIT4, info(d), p))
    assert single['fitness_1'] > 0 and single['fitness_2'] > 0
    np.testing.assert_allclose(both['total'][s], single['total'], rtol=1e-6)
    np.testing.assert_allclose(both['total'][s], p.k1 * single['fitness_1'] + p.k2 * single['fitness_2'],
                               rtol=1e-6)
  assert both['total'][0] != both['total'][1]


def test_ch4_settings():
  d = random_traj(12)
  d['vel'][..., :] = d['front'] * 0.5
  terms = {s: scalars(run(FIT4, info(d), F.ch4_params(s).replace(delta=SENSITIVE, rho=0.0)))
           for s in F.CH4_SETTINGS}
  a, b, c = terms['0-A'], terms['0-B'], terms['0-C']
  np.testing.assert_allclose(a['fitness_1'], a['f1'], rtol=1e-6)
  np.testing.assert_allclose(b['fitness_1'], b['f1'] * b['delta1'] * b['delta2'], rtol=1e-6)
  np.testing.assert_allclose(c['fitness_1'], c['f1'] * c['delta1'] * c['delta2'] * c['delta3']
                             * c['delta4'] * c['delta5'], rtol=1e-5)
  for s in ('0-A', '0-B', '0-C', '1-C'):
    np.testing.assert_allclose(terms[s]['total'], 3190.7 * terms[s]['fitness_1'], rtol=1e-6)
  np.testing.assert_allclose(terms['1-A']['total'], 3190.7 * terms['1-A']['fitness_1']
                             + 4e-4 * terms['1-A']['fitness_2'], rtol=1e-6)
  assert terms['1-A'] == terms['1-B']
  p0, p1 = F.ch4_params('0-C'), F.ch4_params('1-A')
  assert (p0.c2, p0.k2, p1.c2, p1.follow_x, p1.k2, p1.rho, p1.x_limit) == (1e-3, 0.0, 0.01, 40.0, 4e-4, 0.6, 80.0)
  with pytest.raises(ValueError, match=r"setting='1-D'.*'0-A'.*'1-C'"):
    F.ch4_params('1-D')
  with pytest.raises(ValueError, match=r"env='env3'.*'env1'"):
    F.ch3_params('env3')
  with pytest.raises(ValueError, match=r"stage='x'.*'path'"):
    F.ch5_params('x')
  with pytest.raises(ValueError, match=r"FitnessConfig.velocity='last'.*'final', 'mean'"):
    F.FitnessConfig(velocity='last')
  e1, e2 = F.ch3_params('env1'), F.ch3_params('env2')
  assert (e1.follow_x, e1.k2, e1.k3, e2.follow_x, e2.k2, e2.k3) == (20.0, 2e-3, 0.0, 12.5, 4e-4, 3.0)


# ---------------------------------------------------------------------------- NaN
@pytest.mark.parametrize('field, index', [('joint_vel', (4, 1, 3)), ('vel', (6, 0, 1)),
                                          ('pos', (2, 2, 0)), ('ir_bottom', (11, 1))])
def test_nan_makes_total_non_finite(field, index):
  d = random_traj(13)
  d[field][index] = np.nan
  for fit, p in ((FIT3, F.Ch3Params()), (FIT4, F.Ch4Params()), (FIT5, F.Ch5Params())):
    got = scalars(run(fit, info(d), p))
    assert not math.isfinite(got['total']), (field, got)
    assert got['valid'] == 0.0
  clean = scalars(run(FIT4, info(random_traj(13)), F.Ch4Params()))
  assert math.isfinite(clean['total']) and clean['valid'] == 1.0


def test_chi_reference_steps_rescales_the_episode_sums():
  """χ3-χ5 (and φ) rescaled to a reference episode length: a 12-step trajectory scored with
  reference 120 equals the printed formula with ten times the sums."""
  import dataclasses
  d = blank()
  d['pitch'][:, 1] = -0.1
  d['ir_bottom'][:, 0] = 0.3
  ref = dataclasses.replace(SENSITIVE, chi_reference_steps=10.0 * T)
  got = scalars(run(FIT4, info(d), F.Ch4Params(delta=ref)))
  c, h = SENSITIVE.posture, SENSITIVE.height
  chi3 = 10 * np.array([0.0, 0.1 * T, 0.0])
  chi4 = 10 * np.array([0.2224 * T, 0.0, 0.0])
  want3 = np.mean(np.minimum(c.c4 / (1 + c.c5 * chi3 ** c.gamma), 1) * c.a + c.b)
  want4 = np.mean(np.minimum(h.c4 / (1 + h.c5 * chi4 ** h.gamma), 1) * h.a + h.b)
  np.testing.assert_allclose([got['delta3'], got['delta4']], [want3, want4], rtol=1e-5)
  np.testing.assert_allclose(got['chi4'], chi4.mean(), rtol=1e-5)
