"""Controllers (mjxswarm.evo.controllers): weight counts, genome codec, forward passes checked
against hand-written numpy, per-robot state, the Ch3 oscillator/FSM and settings A-D."""

import math

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.evo import controllers as C
from mjxswarm.evo import controllers, seeding
from mjxswarm.sim import robot, sensors

KEY = jax.random.key(0)


def _np(tree):
  return jax.tree.map(np.asarray, tree)


def _rollout(ctrl, genome, obs_seq):
  """Actions (T, robots, n_out) of ``genome`` on ``obs_seq`` (T, robots, n_in)."""
  params = ctrl.unflatten(genome)

  def body(carry, xs):
    t, obs = xs
    action, carry = ctrl.apply(params, carry, obs, t)
    return carry, action

  ts = jp.arange(obs_seq.shape[0])
  return jax.lax.scan(body, ctrl.init_carry(obs_seq.shape[1]), (ts, obs_seq))[1]


# ---------------------------------------------------------------------------- Elman
@pytest.mark.parametrize('n_in, n_hidden, expected', [(56, 64, 9360), (55, 32, 4002)])
def test_elman_weight_counts(n_in, n_hidden, expected):
  ctrl = C.make_controller('elman', n_in=n_in, n_hidden=n_hidden)
  assert ctrl.genome_size == expected
  assert ctrl.flatten(ctrl.init(KEY)).shape == (expected,)
  assert sum(x.size for x in jax.tree.leaves(ctrl.init(KEY))) == expected


def test_elman_has_no_biases_and_the_four_matrices():
  params = C.make_controller('elman').init(KEY)
  paths = {jax.tree_util.keystr(p) for p, _ in jax.tree_util.tree_leaves_with_path(params)}
  assert not any('bias' in p for p in paths)
  shapes = {k: v['kernel'].shape for k, v in params['params'].items()}
  assert shapes == {'input': (56, 64), 'recurrent': (64, 64), 'output': (64, 14), 'direct': (56, 14)}


@pytest.mark.parametrize('name', ['elman', 'mlp', 'cpg'])
def test_flatten_unflatten_round_trip_is_exact(name):
  ctrl = C.make_controller(name)
  params = ctrl.init(KEY)
  back = ctrl.unflatten(ctrl.flatten(params))
  jax.tree.map(lambda a, b: np.testing.assert_array_equal(np.asarray(a), np.asarray(b)), params, back)
  genome = jax.random.normal(jax.random.key(1), (ctrl.genome_size,))
  np.testing.assert_array_equal(np.asarray(ctrl.flatten(ctrl.unflatten(genome))), np.asarray(genome))


def test_unflatten_vmaps_over_a_population():
  ctrl = C.make_controller('elman', n_in=55, n_hidden=32)
  genomes = jax.random.normal(jax.random.key(2), (5, ctrl.genome_size))
  stacked = jax.jit(jax.vmap(ctrl.unflatten))(genomes)
  assert stacked['params']['recurrent']['kernel'].shape == (5, 32, 32)
  for i in (0, 4):
    one = ctrl.unflatten(genomes[i])
    jax.tree.map(lambda a, b: np.testing.assert_array_equal(np.asarray(a)[i], np.asarray(b)), stacked, one)


def _numpy_elman(p, obs_seq):
  """Plain numpy Elman (Ch4 Fig 4.3) with explicit loops over steps and robots."""
  w_in, w_rec = p['input']['kernel'], p['recurrent']['kernel']
  w_out, w_d = p['output']['kernel'], p['direct']['kernel']
  steps, robots, _ = obs_seq.shape
  h = np.zeros((robots, w_rec.shape[0]))
  ys = np.zeros((steps, robots, w_out.shape[1]))
  for t in range(steps):
    for r in range(robots):
      x = obs_seq[t, r].astype(np.float64)
      h_new = np.tanh(x @ w_in + h[r] @ w_rec)
      ys[t, r] = np.tanh(h_new @ w_out + x @ w_d)
      h[r] = h_new
  return ys, h


def test_elman_equals_numpy_forward_with_recurrence():
  ctrl = C.make_controller('elman', n_in=56, n_hidden=64)
  params = ctrl.init(KEY)
  p = _np(params)['params']
  obs_seq = np.asarray(jax.random.uniform(jax.random.key(3), (6, 3, 56), minval=-1, maxval=1))
  expected, h_last = _numpy_elman(p, obs_seq)
  got = np.asarray(jax.jit(_rollout, static_argnums=0)(ctrl, ctrl.flatten(params), jp.asarray(obs_seq)))
  np.testing.assert_allclose(got, expected, atol=2e-5)
  # the recurrence matters: the same observation at step 0 and at step 1 gives different outputs
  same = np.repeat(obs_seq[:1], 2, axis=0)
  y2 = np.asarray(_rollout(ctrl, ctrl.flatten(params), jp.asarray(same)))
  assert np.abs(y2[0] - y2[1]).max() > 1e-3
  # hidden state after the sequence equals numpy's
  carry = ctrl.init_carry(3)
  for t in range(6):
    _, carry = ctrl.apply(params, carry, jp.asarray(obs_seq[t]), t)
  np.testing.assert_allclose(np.asarray(carry.hidden), h_last, atol=2e-5)


def test_elman_direct_connections_matter():
  ctrl = C.make_controller('elman')
  params = ctrl.init(KEY)
  obs = jax.random.uniform(jax.random.key(4), (2, 56))
  y, _ = ctrl.apply(params, ctrl.init_carry(2), obs, 0)
  cut = jax.tree.map(lambda a: a, params)
  cut['params']['direct']['kernel'] = jp.zeros_like(cut['params']['direct']['kernel'])
  y_cut, _ = ctrl.apply(cut, ctrl.init_carry(2), obs, 0)
  assert np.abs(np.asarray(y) - np.asarray(y_cut)).max() > 1e-2
  # and without them the output is tanh(W_out h) alone
  h = np.tanh(np.asarray(obs, np.float64) @ np.asarray(params['params']['input']['kernel']))
  np.testing.assert_allclose(
    np.asarray(y_cut), np.tanh(h @ np.asarray(params['params']['output']['kernel'])), atol=2e-5
  )


def test_recurrent_state_is_per_robot():
  ctrl = C.make_controller('elman')
  params = ctrl.init(KEY)
  a = jax.random.uniform(jax.random.key(5), (56,))
  b = jax.random.uniform(jax.random.key(6), (56,))
  obs = jp.stack([a, a, b])
  carry = ctrl.init_carry(3)
  for t in range(3):
    y, carry = ctrl.apply(params, carry, obs, t)
  h = np.asarray(carry.hidden)
  np.testing.assert_array_equal(h[0], h[1])
  np.testing.assert_array_equal(np.asarray(y)[0], np.asarray(y)[1])
  assert np.abs(h[0] - h[2]).max() > 1e-3
  # robot 2's state does not leak into robot 0: running robot 0 alone gives the same output
  carry1 = ctrl.init_carry(1)
  for t in range(3):
    y1, carry1 = ctrl.apply(params, carry1, obs[:1], t)
  np.testing.assert_allclose(np.asarray(y1)[0], np.asarray(y)[0], atol=1e-6)


# ---------------------------------------------------------------------------- MLP
def test_mlp_size_and_numpy_forward():
  ctrl = C.make_controller('mlp', n_in=10, hidden=(7, 5), n_out=14)
  assert ctrl.genome_size == (10 + 1) * 7 + (7 + 1) * 5 + (5 + 1) * 14
  params = ctrl.init(KEY)
  p = _np(params)['params']
  obs = np.asarray(jax.random.normal(jax.random.key(7), (3, 10)))
  x = obs.astype(np.float64)
  for name in ('hidden_0', 'hidden_1', 'output'):
    x = np.tanh(x @ p[name]['kernel'] + p[name]['bias'])
  carry = ctrl.init_carry(3)
  y, carry2 = ctrl.apply(params, carry, jp.asarray(obs), 0)
  np.testing.assert_allclose(np.asarray(y), x, atol=2e-5)
  assert carry2 == carry and jax.tree.leaves(carry2) == []


# ---------------------------------------------------------------------------- CPG
OSC = C.OscillatorConfig()


def _numpy_angles(cfg, t):
  """q_j(t) of the OscillatorConfig docstring, float64, loops over legs."""
  q = np.zeros(12)
  ramp = 1.0 if cfg.ramp_steps == 0 else min(t / cfg.ramp_steps, 1.0)
  for i, leg in enumerate(robot.LEGS):
    base = 0.0 if leg in robot.TRIPODS[0] else cfg.tripod_phase
    q[2 * i] = ramp * cfg.swing * math.sin(2 * math.pi * (cfg.freq * cfg.dt * t + base))
    q[2 * i + 1] = ramp * cfg.lift * math.sin(2 * math.pi * (cfg.freq * cfg.dt * t + base + cfg.lift_lead))
  return q


def _numpy_osc(cfg, t):
  dq = _numpy_angles(cfg, t + 1) - _numpy_angles(cfg, t)
  return np.clip(dq / (cfg.dt * cfg.max_joint_speed), -1, 1)


def _const_one(setting='A', **kw):
  """A CPG controller whose perceptron outputs exactly 1 (linear, zero weights, bias 1)."""
  ctrl = C.make_controller(C.ch3_setting(setting, activation='linear', use_bias=True, **kw).controller)
  params = ctrl.init(KEY)
  params['params']['perceptron']['kernel'] = jp.zeros((56, 14))
  params['params']['perceptron']['bias'] = jp.ones(14)
  return ctrl, params


def test_oscillator_equals_thesis_form_and_integrates_to_the_trajectory():
  for t in [0, 1, 7, 14, 15, 16, 29, 100]:
    np.testing.assert_allclose(np.asarray(C.oscillator(OSC, t)), _numpy_osc(OSC, t), atol=1e-5)
    np.testing.assert_allclose(np.asarray(C.oscillator_angles(OSC, t)), _numpy_angles(OSC, t), atol=1e-5)
  # float32 f*dt*t drifts the phase by ~1e-4 rad over a 5000-step episode, no more
  np.testing.assert_allclose(np.asarray(C.oscillator(OSC, 4999)), _numpy_osc(OSC, 4999), atol=2e-4)
  # integrating the (unclipped) commands as the velocity servos do recovers q(t)
  cmds = np.asarray(jax.vmap(lambda t: C.oscillator(OSC, t))(jp.arange(60)))
  assert np.abs(cmds).max() < 1.0  # default amplitudes never clip
  setpoint = np.cumsum(cmds, axis=0) * OSC.dt * OSC.max_joint_speed
  np.testing.assert_allclose(setpoint[-1], _numpy_angles(OSC, 60), atol=1e-4)
  # after the ramp the command is the analytic derivative A ω cos(θ) / v_max at mid-step
  t = 40.5
  amp = np.tile([OSC.swing, OSC.lift], 6)
  w = 2 * math.pi * OSC.freq
  phase = np.asarray(OSC.tables()[1], np.float64)
  analytic = amp * w * np.cos(w * OSC.dt * t + 2 * math.pi * phase) / OSC.max_joint_speed
  np.testing.assert_allclose(np.asarray(C.oscillator(OSC, 40)), analytic, rtol=0.02, atol=1e-3)


def test_oscillator_clips_to_unit_range():
  fast = C.OscillatorConfig(freq=5.0, swing=0.6, ramp_steps=0)
  cmds = np.asarray(jax.vmap(lambda t: C.oscillator(fast, t))(jp.arange(30)))
  assert np.abs(cmds).max() == 1.0
  np.testing.assert_allclose(cmds[7], _numpy_osc(fast, 7), atol=1e-5)


def test_tripods_in_antiphase_and_lift_up_while_swinging_forward():
  ts = jp.arange(OSC.ramp_steps, OSC.ramp_steps + 45)
  cmds = np.asarray(jax.vmap(lambda t: C.oscillator(OSC, t))(ts)).reshape(-1, 6, 2)
  angles = np.asarray(jax.vmap(lambda t: C.oscillator_angles(OSC, t))(ts + 1)).reshape(-1, 6, 2)
  t0 = [robot.LEGS.index(leg) for leg in robot.TRIPODS[0]]
  t1 = [robot.LEGS.index(leg) for leg in robot.TRIPODS[1]]
  for group in (t0, t1):  # legs of one tripod move together
    np.testing.assert_allclose(cmds[:, group], np.repeat(cmds[:, group[:1]], 3, axis=1), atol=1e-6)
  np.testing.assert_allclose(cmds[:, t0], -cmds[:, t1], atol=1e-5)  # antiphase
  assert np.abs(cmds).max() > 0.2
  # forward tripod: a swing joint moves forward (+) only while its foot is lifted (+)
  moving = np.abs(cmds[..., 0]) > 0.05
  agree = np.sign(cmds[..., 0][moving]) == np.sign(angles[..., 1][moving])
  assert agree.mean() > 0.95


def test_constant_one_network_gives_the_oscillator():
  ctrl, params = _const_one('C')
  carry = ctrl.init_carry(2)
  obs = jax.random.uniform(jax.random.key(8), (2, 56))
  for t in (0, 5, 20, 33):
    action, carry = ctrl.apply(params, carry, obs, t)
    a = np.asarray(action)
    for r in range(2):
      np.testing.assert_allclose(a[r, :12], _numpy_osc(OSC, t), atol=1e-5)
      np.testing.assert_array_equal(a[r, 12:], [1.0, 1.0])  # LEDs: raw network outputs


def _numpy_fsm(triggers, exit_steps):
  """The documented bridge rule, one robot, plain python."""
  state, quiet, out = 'walk', exit_steps, []
  for trig in triggers:
    quiet = 0 if trig else quiet + 1
    if trig:
      state = 'bridge'
    elif state == 'bridge' and quiet >= exit_steps:
      state = 'walk'
    out.append(state == 'bridge')
  return np.asarray(out)


def test_bridge_state_holds_joints_still_per_the_rule():
  bridge = C.BridgeConfig(exit_steps=4)
  ctrl, params = _const_one('A', bridge=bridge)
  shell = C.ir_index('ir_shell_f', 'robot')
  assert shell in bridge.trigger_inputs
  # robot 0: a robot on its shell at steps 3-5 and 8; robot 1: an obstacle ("other") only
  trig0 = np.zeros(20, bool)
  trig0[[3, 4, 5, 8]] = True
  carry = ctrl.init_carry(2)
  still = []
  for t in range(20):
    obs = np.zeros((2, 56), np.float32)
    obs[0, shell] = 0.9 if trig0[t] else 0.1
    obs[1, C.ir_index('ir_shell_f', 'other')] = 0.9
    action, carry = ctrl.apply(params, carry, jp.asarray(obs), t)
    a = np.asarray(action)
    still.append(np.all(a[0, :12] == 0.0))
    np.testing.assert_allclose(a[1, :12], _numpy_osc(OSC, t), atol=1e-5)  # robot 1 keeps walking
    np.testing.assert_array_equal(a[:, 12:], 1.0)  # LEDs unaffected by the FSM
  expected = _numpy_fsm(trig0, 4)
  np.testing.assert_array_equal(np.asarray(still), expected)
  # still from the first trigger (3), held through 9-11, walks on the 4th quiet step (12)
  assert not expected[:3].any() and expected[3:12].all() and not expected[12:].any()


def test_ch3_settings_a_to_d():
  settings = {n: C.ch3_setting(n) for n in 'ABCD'}
  assert settings['A'].controller == settings['D'].controller
  assert [settings[n].robots for n in 'ABCD'] == [10, 10, 10, 1]
  sizes = {C.make_controller(s.controller).genome_size for s in settings.values()}
  assert sizes == {56 * 14}  # one perceptron: Env-1 genomes seed every setting
  shell = C.ir_index('ir_shell_r', 'robot')
  obs_walk = jax.random.uniform(jax.random.key(9), (1, 56), maxval=0.4)
  obs_bridge = obs_walk.at[0, shell].set(0.95)
  ctrl_a = C.make_controller(settings['A'].controller)
  params = ctrl_a.init(KEY)
  y = np.tanh(np.asarray(obs_walk, np.float64) @ np.asarray(params['params']['perceptron']['kernel']))[0]

  def act(name, obs, t):
    ctrl = C.make_controller(settings[name].controller)
    return np.asarray(ctrl.apply(params, ctrl.init_carry(1), obs, t)[0])[0]

  for t in (3, 21):
    osc = _numpy_osc(OSC, t)
    # A and D: network x oscillator while walking, still in the bridge state
    for name in 'AD':
      np.testing.assert_allclose(act(name, obs_walk, t)[:12], y[:12] * osc, atol=1e-5)
      np.testing.assert_array_equal(act(name, obs_bridge, t)[:12], 0.0)
    # B: the network's outputs alone (no oscillator: no time dependence), bridge kept
    np.testing.assert_allclose(act('B', obs_walk, t)[:12], y[:12], atol=1e-5)
    np.testing.assert_array_equal(act('B', obs_bridge, t)[:12], 0.0)
    # C: no bridge state: the trigger changes nothing but the network's input
    y_b = np.tanh(np.asarray(obs_bridge, np.float64) @ np.asarray(params['params']['perceptron']['kernel']))[0]
    np.testing.assert_allclose(act('C', obs_bridge, t)[:12], y_b[:12] * osc, atol=1e-5)
    for name in 'ABCD':
      np.testing.assert_allclose(act(name, obs_walk, t)[12:], y[12:], atol=1e-5)


# ---------------------------------------------------------------------------- batching
@pytest.mark.parametrize('name', ['elman', 'cpg'])
def test_jit_vmap_over_population_equals_loop(name):
  ctrl = C.make_controller(name, n_in=56)
  pop, robots, steps = 4, 2, 5
  genomes = 0.3 * jax.random.normal(jax.random.key(10), (pop, ctrl.genome_size))
  obs = jax.random.uniform(jax.random.key(11), (steps, robots, 56))
  obs = obs.at[2:4, 0, C.ir_index('ir_shell_f', 'robot')].set(1.0)  # exercise the FSM
  batched = np.asarray(jax.jit(jax.vmap(lambda g: _rollout(ctrl, g, obs)))(genomes))
  assert batched.shape == (pop, steps, robots, 14)
  for i in range(pop):
    np.testing.assert_allclose(batched[i], np.asarray(_rollout(ctrl, genomes[i], obs)), atol=1e-5)
  assert np.abs(batched[0] - batched[1]).max() > 1e-3


# ---------------------------------------------------------------------------- config
def test_bad_names_and_sizes_raise_naming_the_field():
  with pytest.raises(ValueError, match=r"name='lstm'.*'cpg', 'elman', 'mlp'"):
    C.make_controller('lstm')
  with pytest.raises(ValueError, match='n_hidden'):
    C.make_controller('elman', n_hidden=0)
  with pytest.raises(ValueError, match=r"unknown field.*'nhidden'.*allowed"):
    C.make_controller('elman', nhidden=3)
  with pytest.raises(ValueError, match=r"activation='gelu'.*allowed"):
    C.make_controller('elman', activation='gelu')
  with pytest.raises(ValueError, match='hidden'):
    C.make_controller('mlp', hidden=(8, 0))
  with pytest.raises(ValueError, match='trigger_inputs'):
    C.make_controller('cpg', n_in=10)  # the shell IR indices (18, 20) lie outside 10 inputs
  with pytest.raises(ValueError, match=r"name='E'.*\['A', 'B', 'C', 'D'\]"):
    C.ch3_setting('E')
  with pytest.raises(ValueError, match='freq'):
    C.OscillatorConfig(freq=20.0)
  with pytest.raises(ValueError, match='exit_steps'):
    C.BridgeConfig(exit_steps=0)
  with pytest.raises(ValueError, match=r'obs shape.*n_in=56'):
    ctrl = C.make_controller('elman')
    ctrl.apply(ctrl.init(KEY), ctrl.init_carry(2), jp.zeros((2, 55)), 0)


# ---------------------------------------------------------------------------- hand-set Elman tripod
TRIPOD_GAIT = C.OscillatorConfig(swing=0.55, lift=0.3)
_CH4 = sensors.layout_slices('ch4')
JOINT_ANGLE_AT, COMPASS_COS_AT = _CH4['joint_angle'][0], _CH4['compass'][0] + 1
KNOCK_AT = 250


@pytest.fixture(scope='module')
def tripod_run():
  """The genome's controller in closed loop with ideal servos (each joint at its set-point),
  600 steps, once as it is and once with joint 0's set-point knocked 0.3 rad at step
  KNOCK_AT: (genome, {run: (set-points (600, 12), oscillator phase ψ (600,), actions (600, 14))})."""
  cfg = C.ElmanConfig()
  ranges = robot.RobotConfig().ranges
  genome = seeding.elman_tripod_genome(
    cfg, TRIPOD_GAIT, ranges, latch_input=COMPASS_COS_AT, joint_angle_offset=JOINT_ANGLE_AT
  )
  ctrl = C.make_elman(cfg)
  params = ctrl.unflatten(jp.asarray(genome))
  lo, hi = jp.asarray(ranges[:, 0]), jp.asarray(ranges[:, 1])
  per_step = TRIPOD_GAIT.max_joint_speed * TRIPOD_GAIT.dt

  def closed_loop(knock):
    def step(carry, t):
      h, s = carry
      s = s + jp.where(t == KNOCK_AT, knock, 0.0)
      obs = jp.zeros((1, cfg.n_in)).at[0, COMPASS_COS_AT].set(1.0)
      obs = obs.at[0, JOINT_ANGLE_AT : JOINT_ANGLE_AT + 12].set(2 * (s - lo) / (hi - lo) - 1)
      y, h = ctrl.apply(params, h, obs)
      s = jp.clip(s + y[0, :12] * per_step, lo, hi)
      return (h, s), (s, jp.arctan2(h.hidden[0, 1], h.hidden[0, 0]), y[0])

    _, out = jax.lax.scan(step, (ctrl.init_carry(1), jp.zeros(12)), jp.arange(600))
    return out

  runs = jax.jit(jax.vmap(closed_loop))(jp.zeros((2, 12)).at[1, 0].set(0.3))
  s, psi, y = (np.asarray(a) for a in runs)
  psi = np.unwrap(psi, axis=-1)
  return genome, {'plain': (s[0], psi[0], y[0]), 'knocked': (s[1], psi[1], y[1])}


def _gap_to_tripod(s, psi):
  """|set-point after step t - the tripod at the phase of step t + 1| (T - 1, 12)."""
  amp, phase = TRIPOD_GAIT.tables()
  return np.abs(s[:-1] - amp * np.sin(psi[1:, None] + 2 * np.pi * phase))


def test_elman_tripod_genome_drives_the_set_points_along_the_tripod(tripod_run):
  genome, runs = tripod_run
  s, psi, y = runs['plain']
  assert genome.shape == (9360,) and genome.dtype == np.float32
  err = _gap_to_tripod(s, psi)[150:]  # after the start-up
  assert err.max() < 0.03, f'set-points leave the tripod by {err.max(0)} rad'
  freq = np.mean(np.diff(psi[150:])) / (2 * np.pi) / TRIPOD_GAIT.dt
  assert abs(freq - TRIPOD_GAIT.freq) < 0.1 * TRIPOD_GAIT.freq, freq
  swings = s[150:, 0::2]
  t0 = [robot.LEGS.index(leg) for leg in robot.TRIPODS[0]]
  t1 = [robot.LEGS.index(leg) for leg in robot.TRIPODS[1]]
  assert np.corrcoef(swings[:, t0[0]], swings[:, t1[0]])[0, 1] < -0.99  # the tripods in antiphase
  assert np.corrcoef(swings[:, t0[0]], swings[:, t0[1]])[0, 1] > 0.99  # one tripod together
  assert np.all(y[:, 12:] < 0.5)  # LEDs off
  assert np.all(np.abs(y[:, :12]) < 1.0)


def test_elman_tripod_genome_feedback_pulls_a_displaced_set_point_back(tripod_run):
  """A set-point knocked 0.3 rad off the cycle returns to it (the direct joint-angle link)."""
  gaps = _gap_to_tripod(*tripod_run[1]['knocked'][:2])[:, 0]
  assert gaps[200 : KNOCK_AT - 1].max() < 0.03
  assert gaps[KNOCK_AT] > 0.2  # knocked off
  assert gaps[KNOCK_AT + 70 :].max() < 0.03, gaps[KNOCK_AT + 70 :].max()  # and back on the cycle


FLOOR_AT = sensors.ir_input('ch4')  # the bottom ray's floor channel
COMPASS_SIN_AT = _CH4['compass'][0]


def test_elman_tripod_genome_steers_by_scaling_the_swing_amplitudes_and_lights_its_leds():
  """With ``steer``, a constant steering input s scales the left swings by 1 + steer s and
  the right ones by 1 - steer s (ideal servos, latch on a positive input as the floor IR
  gives); the lifts keep their amplitude, and ``leds`` lights both LEDs from the start."""
  cfg, ranges, steer = C.ElmanConfig(), robot.RobotConfig().ranges, 0.5
  genome = seeding.elman_tripod_genome(
    cfg,
    TRIPOD_GAIT,
    ranges,
    latch_input=FLOOR_AT,
    joint_angle_offset=JOINT_ANGLE_AT,
    steer_input=COMPASS_SIN_AT,
    steer=steer,
    leds=True,
  )
  ctrl = C.make_elman(cfg)
  params = ctrl.unflatten(jp.asarray(genome))
  lo, hi = jp.asarray(ranges[:, 0]), jp.asarray(ranges[:, 1])
  per_step = TRIPOD_GAIT.max_joint_speed * TRIPOD_GAIT.dt

  def closed_loop(sin_heading):
    def step(carry, _):
      h, s = carry
      obs = jp.zeros((1, cfg.n_in)).at[0, FLOOR_AT].set(0.52).at[0, COMPASS_SIN_AT].set(sin_heading)
      obs = obs.at[0, JOINT_ANGLE_AT : JOINT_ANGLE_AT + 12].set(2 * (s - lo) / (hi - lo) - 1)
      y, h = ctrl.apply(params, h, obs)
      s = jp.clip(s + y[0, :12] * per_step, lo, hi)
      return (h, s), (s, y[0])

    return jax.lax.scan(step, (ctrl.init_carry(1), jp.zeros(12)), None, length=500)[1]

  sins = jp.asarray([-0.6, 0.0, 0.6])
  s, y = (np.asarray(a) for a in jax.jit(jax.vmap(closed_loop))(sins))
  amp = (s[:, 200:].max(1) - s[:, 200:].min(1)) / 2  # (3, 12)
  left = np.arange(12) < 6
  for k, sin_heading in enumerate(np.asarray(sins)):
    want = np.where(left, 1 + steer * sin_heading, 1 - steer * sin_heading) * TRIPOD_GAIT.swing
    np.testing.assert_allclose(amp[k, 0::2], want[0::2], rtol=0.1, err_msg=f's={sin_heading}')
    np.testing.assert_allclose(amp[k, 1::2], TRIPOD_GAIT.lift, rtol=0.1, err_msg=f's={sin_heading}')
  assert np.all(y[:, 1:, 12:] > 0.5)  # LEDs lit


def test_elman_tripod_genome_bad_arguments_name_the_field():
  cfg, ranges = C.ElmanConfig(), robot.RobotConfig().ranges
  kw = dict(latch_input=COMPASS_COS_AT, joint_angle_offset=JOINT_ANGLE_AT)
  with pytest.raises(ValueError, match='gain'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, gain=1.0, **kw)
  with pytest.raises(ValueError, match='n_hidden'):
    seeding.elman_tripod_genome(C.ElmanConfig(n_hidden=16), TRIPOD_GAIT, ranges, **kw)
  with pytest.raises(ValueError, match='latch_input'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, latch_input=56, joint_angle_offset=28)
  with pytest.raises(ValueError, match='joint_angle_offset'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, latch_input=55, joint_angle_offset=50)
  with pytest.raises(ValueError, match='joint_range'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges[:6], **kw)
  with pytest.raises(ValueError, match='feedback'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, feedback=-0.1, **kw)
  with pytest.raises(ValueError, match='fit_steps'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, fit_steps=10, **kw)
  with pytest.raises(ValueError, match='activations'):
    seeding.elman_tripod_genome(C.ElmanConfig(activation='relu'), TRIPOD_GAIT, ranges, **kw)
  with pytest.raises(ValueError, match='steer_input'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, steer_input=COMPASS_COS_AT, **kw)
  with pytest.raises(ValueError, match='steer='):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, steer_input=COMPASS_SIN_AT, steer=1.0, **kw)
  with pytest.raises(ValueError, match='needs a steer_input'):
    seeding.elman_tripod_genome(cfg, TRIPOD_GAIT, ranges, steer=0.5, **kw)
  with pytest.raises(ValueError, match='leds'):
    seeding.elman_tripod_genome(C.ElmanConfig(n_out=12), TRIPOD_GAIT, ranges, leds=True, **kw)


# ----------------------------------------------------------------------------- sine gait
def test_sine_genome_inverts_sine_gait_and_bounds_hold():
  cfg = controllers.SineConfig()
  gait = controllers.tripod_sine(cfg, controllers.OscillatorConfig(freq=1.7, swing=0.4, lift=0.2))
  back = jax.device_get(controllers.sine_gait(cfg, jp.asarray(controllers.sine_genome(cfg, gait))))
  for name in ('freq', 'amplitude', 'phase', 'offset'):
    np.testing.assert_allclose(getattr(back, name), getattr(gait, name), rtol=1e-5, atol=1e-6, err_msg=name)
  g = controllers.sine_gait(cfg, jp.asarray(np.random.default_rng(0).normal(0, 10, 37), jp.float32))
  assert cfg.freq_range[0] <= float(g.freq) <= cfg.freq_range[1]
  assert (np.abs(np.asarray(g.offset)) <= cfg.offset_max).all()
  assert (np.asarray(g.amplitude) <= np.tile(cfg.amplitude_max, 6) + 1e-6).all()
  with pytest.raises(ValueError, match='bound'):
    controllers.sine_genome(cfg, gait.replace(freq=np.float32(3.0)))


def test_sine_commands_integrate_onto_the_sine_within_speed_and_range():
  """Unclipped, the set-point the commands integrate to is the sine's angle at every step;
  a target outside the joint range or beyond the servo speed is clipped, never overshot."""
  cfg = controllers.SineConfig()
  ctrl = controllers.make_sine(cfg)
  tripod = controllers.tripod_sine(cfg, controllers.OscillatorConfig(freq=1.0, swing=0.3, lift=0.2))
  genome = jp.asarray(controllers.sine_genome(cfg, tripod))
  gait = controllers.sine_gait(cfg, genome)
  obs = jp.zeros((3, cfg.n_in))
  carry = ctrl.init_carry(3)
  # from a set-point of 0 the first targets (up to 0.3 rad) need at most one step of speed 1/3 rad
  for t in range(40):
    action, carry = ctrl.apply(genome, carry, obs, t)
    assert action.shape == (3, controllers.N_ACTION) and (np.abs(action) <= 1).all()
    assert (np.asarray(action[:, 12:]) == 0).all()  # LEDs off
    want = gait.offset + gait.amplitude * jp.sin(2 * jp.pi * gait.freq * (t + 1) * cfg.dt + gait.phase)
    np.testing.assert_allclose(carry.setpoint, np.broadcast_to(want, (3, 12)), atol=1e-5)
  fast = controllers.sine_genome(
    cfg,
    tripod.replace(freq=np.float32(2.9), amplitude=np.full(12, 0.45, np.float32), offset=np.full(12, 0.24, np.float32)),
  )
  carry = ctrl.init_carry(1)
  lo = np.tile([-0.785, -0.611], 6)
  hi = np.tile([0.785, 1.396], 6)
  for t in range(60):
    action, carry = ctrl.apply(jp.asarray(fast), carry, obs[:1], t)
    sp = np.asarray(carry.setpoint[0])
    assert (sp >= lo - 1e-6).all() and (sp <= hi + 1e-6).all()


def test_traced_bridge_switch_acts_as_each_settings_controller():
  """``apply(..., switches={'use_bridge': v})`` (a sweep of settings A and C in one program)
  gives exactly setting A's actions at v = 1 and setting C's at v = 0, step by step through
  bridge triggers (both jitted); vmapped over v, the same within float rounding."""
  bridge = C.BridgeConfig(exit_steps=3)
  ctrl_a = C.make_controller(C.ch3_setting('A', bridge=bridge).controller)
  ctrl_c = C.make_controller(C.ch3_setting('C', bridge=bridge).controller)
  assert ctrl_a.switches == ('use_bridge',) and C.switch_values(ctrl_c) == {'use_bridge': 0.0}
  params = ctrl_a.init(KEY)
  shell = C.ir_index('ir_shell_f', 'robot')
  obs = np.array(jax.random.uniform(jax.random.key(3), (12, 3, 56), maxval=0.4))
  obs[[2, 3, 7], 0, shell] = 0.9  # robot 0 is climbed on at steps 2, 3 and 7
  obs[5, 2, shell] = 0.8
  static = {
    k: jax.jit(lambda c, o, t, ctrl=ctrl: ctrl.apply(params, c, o, t)) for k, ctrl in (('A', ctrl_a), ('C', ctrl_c))
  }
  traced = jax.jit(lambda c, o, t, v: ctrl_a.apply(params, c, o, t, switches={'use_bridge': v}))
  both = jax.jit(jax.vmap(lambda c, o, t, v: ctrl_a.apply(params, c, o, t, switches={'use_bridge': v})))
  carries = {k: ctrl_a.init_carry(3) for k in ('A', 'C', 'tA', 'tC')}
  vcarry = jax.tree.map(lambda x: jp.stack([x, x]), ctrl_a.init_carry(3))
  froze = 0
  for t in range(12):
    o = jp.asarray(obs[t])
    want, got = {}, {}
    for k, v in (('A', 1.0), ('C', 0.0)):
      want[k], carries[k] = static[k](carries[k], o, t)
      got[k], carries['t' + k] = traced(carries['t' + k], o, t, v)
      np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(want[k]))
    pair, vcarry = both(vcarry, jp.stack([o, o]), jp.array([t, t]), jp.array([1.0, 0.0]))
    np.testing.assert_allclose(np.asarray(pair[0]), np.asarray(want['A']), atol=1e-6)
    np.testing.assert_allclose(np.asarray(pair[1]), np.asarray(want['C']), atol=1e-6)
    froze += int(np.all(np.asarray(want['A'])[0, :12] == 0.0))
  assert froze >= 3  # the trigger did freeze A's robot, so the two settings really differ
