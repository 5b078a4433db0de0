"""Starting an evolution from genomes instead of a random population: an earlier run's final
population (:func:`load_population`, :func:`final_population`), saved genomes
(:func:`population_from_genomes`), or a hand-set Elman tripod (:func:`tripod_genome` for a config,
built by the genome synthesiser :func:`elman_tripod_genome`; ours:
a seed inside the thesis's genome space, a labelled extra next to the faithful runs)."""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from typing import Optional, Sequence, Union

import jax
import jax.numpy as jp
import numpy as np
from jax.typing import ArrayLike

from mjxswarm import runio
from mjxswarm.config import check_int
from mjxswarm.evo import controllers, strategies
from mjxswarm.evo.configs import EvolveConfig, Params, default_params, sweep_points, trial_params
from mjxswarm.evo.program import make_stage, trial_axis, trial_keys
from mjxswarm.sim import physics, sensors
from mjxswarm.sim.robot import N_JOINTS


def load_population(
  run_dir: os.PathLike, config: EvolveConfig, picks: Optional[Sequence[int]] = None
) -> Union[strategies.GAState, strategies.ESState]:
  """The final strategy state of an earlier run (its checkpoint), to seed a new one.

  The earlier run must have the same genome size and strategy, and either as many trials as
  this run, or one trial (broadcast to ``config.trials``), or -- when this run has a sweep --
  as many trials as each of its points: every point then starts from the earlier run's
  trials, point ``p``'s trial ``i`` from trial ``i`` (e.g. Ch4 1-A and 1-C, a sweep of
  ``fitness.k2``, both from one 0-C run).  ``picks``: only these trials of the earlier run,
  in this order (e.g. one sweep point's: ``mjxswarm evolve --init-from RUN:5,6,7,8,9``)."""
  run_dir = pathlib.Path(run_dir)
  tmpl = jax.eval_shape(make_stage(config, 0).init, jax.random.key(0), default_params(config))
  saved = json.loads((run_dir / 'config.json').read_text())['trials']
  tmpl = jax.tree.map(lambda s: jax.ShapeDtypeStruct((saved,) + s.shape[1:], s.dtype), tmpl)
  state = runio.load_tree(run_dir / 'checkpoint.msgpack', tmpl)
  trials = saved
  if picks is not None:
    bad = [t for t in picks if not 0 <= t < saved]
    if bad or not picks:
      raise ValueError(f'init from {run_dir}: trials {list(picks)}; allowed 0..{saved - 1}, at least one')
    state = jax.tree.map(lambda x: x[np.asarray(picks)], state)
    trials = len(picks)
  points = len(sweep_points(config)) if config.sweep else 1
  if trials != config.trials:
    if trials == 1:
      state = jax.tree.map(lambda x: jp.repeat(x, config.trials, axis=0), state)
    elif points > 1 and trials * points == config.trials:
      state = jax.tree.map(lambda x: jp.concatenate([x] * points, axis=0), state)
    else:
      per_point = f' ({config.trials // points} per sweep point)' if points > 1 else ''
      raise ValueError(
        f'init from {run_dir}: {"its picked" if picks is not None else "it has"} {trials} trials, this run '
        f'{config.trials}{per_point}; use as many '
        'trials as the earlier run (per sweep point with --sweep) or a 1-trial run'
      )
  return strategies.forget_best(state)


def final_population(run_dir: os.PathLike, config: EvolveConfig) -> np.ndarray:
  """(trials, population, dim) genomes of an earlier run's final population: what its
  checkpoint's next ``ask`` hands out (the ES's θ^(i), the GA's population), e.g. to re-test
  every individual on fresh placements.  ``config`` is the run's preset with its overrides;
  trials and population are taken from the run's config.json."""
  run_dir = pathlib.Path(run_dir)
  saved = json.loads((run_dir / 'config.json').read_text())
  if saved.get('strategy') != config.strategy:
    raise ValueError(
      f"{run_dir} was evolved with strategy {saved.get('strategy')!r}; this configuration has {config.strategy!r}"
    )
  sizes = ('trials', 'population', 'parents', 'tournament', 'elite')
  config = dataclasses.replace(config, **{k: saved[k] for k in sizes if k in saved})
  return _asked(config, load_population(run_dir, config))


def initial_population(config: EvolveConfig) -> np.ndarray:
  """(trials, population, dim) genomes of generation 0 of a fresh run of ``config``: what the
  first stage's first ``ask`` hands out, drawn from ``config.seed`` as ``evolve`` draws them
  (each trial's key and params; the GA's population, the ES's θ^(i)).  The baseline that an
  evolved controller is re-tested against (``analyze evaluate --initial``).  Not the
  generation 0 of a run begun from ``--init-from`` or ``--init-genome``: that one is the
  loaded population."""
  state = jax.jit(make_stage(config, 0).init)(jax.random.key(config.seed), trial_params(config))
  return _asked(config, state)


def _asked(config: EvolveConfig, state) -> np.ndarray:
  """(trials, population, dim): what ``ask`` hands out of a trial-stacked strategy state."""
  ask = config.make_strategy().ask  # it needs neither key nor params
  return np.asarray(jax.vmap(lambda st: ask(None, st, None)[0])(state))


def tripod_genome(
  config: EvolveConfig,
  stage: int = 0,
  *,
  freq: float = 2.0,
  swing: float = 0.55,
  lift: float = 0.3,
  steer: float = 0.0,
  leds: bool = False,
) -> np.ndarray:
  """The hand-set Elman tripod (:func:`elman_tripod_genome`) for a config's
  network, sensors and robot: a steady walker to seed a run with (``--init-genome``).

  ``freq``, ``swing``, ``lift`` default to the demo's hand-set tripod (``demo.tripod_genome``), the open-loop gait the
  evolved ones are compared with.  With ``steer = 0`` and ``leds = False`` (the seed of Exp-0)
  the latch reads the compass cosine: a robot that starts facing away from +x latches to
  -1, which mirrors the joint offsets, and still walks, straight on in its start heading
  (replays at 1.2, 2.5 and -2.0 rad in docs/results/ch4.md, Exp-0 from the hand-set Elman tripod).  Otherwise the latch
  reads the bottom IR ray's floor channel (``sensors.PART_DOCS['ir']``), +1 for every
  robot standing on the floor; ``steer`` > 0 scales the swing amplitudes by the compass
  sine, sin(heading), so that the robot turns towards +x from any start heading (Exp-1's
  corridor starts robots at random headings), and ``leds`` lights both LEDs, which
  Exp-1's fitness_2 needs (robots that see an LED ahead)."""
  stg = config.stages[stage % len(config.stages)]
  if config.controller != 'elman':
    raise ValueError(f'tripod_genome: EvolveConfig.controller={config.controller!r}; allowed: elman')
  ctrl = config.make_controller()
  parts = sensors.layout_slices(stg.sensors.layout)
  need = {'compass', 'joint_angle', 'ir'}
  if not need <= set(parts):
    allowed = [k for k in sensors.LAYOUTS if need <= set(sensors.layout_slices(k))]
    raise ValueError(
      f'tripod_genome: SensorConfig.layout={stg.sensors.layout!r} lacks one of '
      f'the parts {sorted(need)}; allowed: {allowed}'
    )
  bot = stg.scene.robot  # the joint ranges and servo speed the scene builds the robot with
  gait = controllers.OscillatorConfig(
    freq=freq, swing=swing, lift=lift, max_joint_speed=bot.max_joint_speed, dt=physics.CONTROL_DT
  )
  plain = steer == 0.0 and not leds
  return elman_tripod_genome(
    ctrl.config,
    gait,
    bot.ranges.astype(np.float32),  # float32 as the scene index holds them
    latch_input=parts['compass'][0] + 1 if plain else sensors.ir_input(stg.sensors.layout),
    joint_angle_offset=parts['joint_angle'][0],
    leds=leds,
    steer_input=None if steer == 0.0 else parts['compass'][0],
    steer=steer,
  )


def population_from_genomes(
  config: EvolveConfig, genomes: ArrayLike, params: Optional[Params] = None
) -> Union[strategies.GAState, strategies.ESState]:
  """A fresh first-stage strategy state centred on given genomes, to seed a new run.

  ``genomes``: (dim,) or (1, dim), one genome for every trial, or (trials, dim), one per
  trial (e.g. an earlier run's ``best_genomes.npy``).  Each trial's population is the
  strategy's own ``init`` around its genome (for the ES: θ = genome + σ_init ⊙ N(0, I)),
  with fresh step sizes; unlike :func:`load_population` it needs no checkpoint."""
  params = trial_params(config) if params is None else params
  dim = config.make_controller().genome_size
  g = np.asarray(genomes, np.float32)
  if g.ndim == 1:
    g = g[None]
  if g.ndim != 2 or g.shape[1] != dim:
    raise ValueError(
      f'init genomes have shape {np.shape(genomes)}; expected ({dim},) or (trials, {dim}) for this controller'
    )
  if not np.isfinite(g).all():
    raise ValueError('init genomes contain non-finite weights')
  if g.shape[0] == 1:
    g = np.repeat(g, config.trials, axis=0)
  elif g.shape[0] != config.trials:
    raise ValueError(f'init genomes: {g.shape[0]} rows for {config.trials} trials; give one row or one per trial')
  strategy = config.make_strategy()
  keys = trial_keys(jax.random.key(config.seed), config.trials)
  init = lambda k, m, sp: strategy.init(jax.random.fold_in(k, 20_000), sp, m)
  return jax.jit(jax.vmap(init, in_axes=(0, 0, trial_axis(params))))(keys, jp.asarray(g), params.strategy)


def elman_tripod_genome(
  config: controllers.ElmanConfig,
  gait: controllers.OscillatorConfig,
  joint_range: ArrayLike,
  *,
  latch_input: int,
  joint_angle_offset: int,
  gain: float = 1.2,
  feedback: float = 0.3,
  features: int = 24,
  fit_steps: int = 3000,
  ridge: float = 1e-4,
  seed: int = 0,
  leds: bool = False,
  steer_input: Optional[int] = None,
  steer: float = 0.0,
) -> np.ndarray:
  """An Elman genome (ours, not the thesis's) that walks the alternating tripod of ``gait``.

  A seed for evolution inside the thesis's own genome space: its 56-64-14 network, no
  biases, tanh.  Hidden units, in order:

  * 0, 1: an oscillator, ``h <- tanh(gain R(2π f dt) h)`` (a rotation with gain > 1 has a
    limit cycle near ``gait.freq``);
  * 2: a latch, ``tanh(20 x[latch_input] + 20 h2)``: ±1 from the first step on, the sign
    of that input then (the compass cosine: +1 at a +x start), and then held whatever the
    input does; it serves as a bias (at -1 the joint offsets are mirrored);
  * 3: the latch one step late; 4: a pulse ``tanh(3 (h2 - h3))`` at step 1 only, which
    kicks the oscillator out of its fixed point at 0;
  * 5 .. 5 + features: ``tanh(u_k · (h0, h1))`` with fixed random directions ``u_k``
    (with ``steer_input``: ``tanh(u_k · (h0, h1) + v_k x[steer_input] + b_k h2)``, random
    ``v_k``, ``b_k``, so that the fit can form products of the input and the oscillator);
  * the rest: zero.

  With ``steer_input`` (an input s in [-1, 1], e.g. the compass sine: the heading's
  error from +x), the swing amplitudes follow s: the left legs' swing ``× (1 + steer s)``,
  the right legs' ``× (1 - steer s)``, the tripod turns, and the fit samples s over
  [-1, 1].  Because a network without biases is odd in its input history, a latch that is
  -1 mirrors the steering too; steer with a latch on an input that is positive at every
  start (e.g. the bottom IR's floor channel), which makes unit 2 +1 for every robot.
  ``leds=True`` links unit 2 to every LED output (n_out > 12) with weight 2: lit
  (tanh 2 = 0.96 > 0.5) while the latch is +1.

  The output weights are ridge least squares (``ridge`` times the sample count on the
  diagonal, which keeps them small enough for float32) on a simulated ``fit_steps`` of that hidden
  trajectory: joint j's command is the velocity that moves its set-point along
  ``A_j sin(ψ + 2π φ_j)``, ``ψ`` the oscillator's phase, ``A_j``, ``φ_j`` from
  ``gait.tables()`` (as :func:`oscillator`, normalised by ``gait.max_joint_speed``).  A
  direct connection ``-feedback`` from each joint's angle input (``joint_angle_offset + j``,
  normalised to [-1, 1] over ``joint_range``) pulls a drifting set-point back; the fit
  target includes its expected value, so on the cycle the commands are unchanged.  Every
  other weight is 0: the gait is open loop apart from that feedback and the steering.  LED
  outputs are 0 (off) unless ``leds``.  ``gait.ramp_steps`` is not used: the kick puts the
  oscillator on its limit cycle at once (step 2), and the robot starts at full amplitude.
  Returns the genome (``config.weight_count``,) float32.
  """
  n_in, n_hidden, n_out = config.n_in, config.n_hidden, config.n_out
  if (config.activation, config.output_activation) != ('tanh', 'tanh'):
    raise ValueError(
      f'elman_tripod_genome config activations {config.activation!r}, '
      f"{config.output_activation!r}; allowed: 'tanh' for both"
    )
  check_int('elman_tripod_genome', 'features', features)
  check_int('elman_tripod_genome', 'fit_steps', fit_steps, low=100)
  for name, v in (('feedback', feedback), ('ridge', ridge)):
    if not v >= 0:
      raise ValueError(f'elman_tripod_genome {name}={v!r}; must be >= 0')
  if n_hidden < 5 + features:
    raise ValueError(f'elman_tripod_genome: ElmanConfig.n_hidden={n_hidden} < 5 + features={features}')
  if n_out < N_JOINTS:
    raise ValueError(f'elman_tripod_genome: ElmanConfig.n_out={n_out}; must be >= {N_JOINTS}')
  if not 0 <= latch_input < n_in:
    raise ValueError(f'elman_tripod_genome latch_input={latch_input}; allowed: 0..{n_in - 1}')
  if steer_input is not None and not (0 <= steer_input < n_in and steer_input != latch_input):
    raise ValueError(
      f'elman_tripod_genome steer_input={steer_input}; allowed: None or '
      f'0..{n_in - 1} other than latch_input={latch_input}'
    )
  if not 0.0 <= steer < 1.0:
    raise ValueError(f'elman_tripod_genome steer={steer!r}; allowed: 0 <= steer < 1')
  if steer > 0.0 and steer_input is None:
    raise ValueError(
      f'elman_tripod_genome steer={steer!r} needs a steer_input (the input the '
      'swing amplitudes follow); allowed: steer=0 without one'
    )
  if leds and n_out <= N_JOINTS:
    raise ValueError(
      f'elman_tripod_genome leds=True: ElmanConfig.n_out={n_out} has no LED outputs (must be > {N_JOINTS})'
    )
  if not 0 <= joint_angle_offset <= n_in - N_JOINTS:
    raise ValueError(f'elman_tripod_genome joint_angle_offset={joint_angle_offset}; allowed: 0..{n_in - N_JOINTS}')
  if not gain > 1.0:
    raise ValueError(f'elman_tripod_genome gain={gain!r}; must be > 1 (no limit cycle else)')
  jr = np.asarray(joint_range, np.float64)
  if jr.shape != (N_JOINTS, 2) or not np.all(jr[:, 1] > jr[:, 0]):
    raise ValueError(f'elman_tripod_genome joint_range: shape {jr.shape}, expected ({N_JOINTS}, 2) with lo < hi')
  w_in = np.zeros((n_in, n_hidden))
  w_rec = np.zeros((n_hidden, n_hidden))
  w_out = np.zeros((n_hidden, n_out))
  w_dir = np.zeros((n_in, n_out))
  th = 2.0 * np.pi * gait.freq * gait.dt
  rot = gain * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
  w_rec[:2, :2] = rot.T  # flax Dense: h @ kernel
  w_in[latch_input, 2] = 20.0
  w_rec[2, 2] = 20.0
  w_rec[2, 3] = 20.0
  w_rec[2, 4], w_rec[3, 4] = 3.0, -3.0
  w_rec[4, 0] = 1.0
  rng = np.random.default_rng(seed)
  angles = rng.uniform(0.0, 2.0 * np.pi, features)
  fs = slice(5, 5 + features)
  w_rec[0, fs] = 1.5 * np.cos(angles)
  w_rec[1, fs] = 1.5 * np.sin(angles)
  if steer_input is not None:
    w_in[steer_input, fs] = rng.uniform(-1.5, 1.5, features)
    w_rec[2, fs] = rng.uniform(-1.0, 1.0, features)
  # the hidden trajectory with the latch input at 1 and the steering input swept slowly
  # over [-1, 1] (it sees nothing else)
  x = np.zeros(n_in)
  x[latch_input] = 1.0
  t = np.arange(fit_steps + 1)
  sweep = np.sin(2.0 * np.pi * t / 397.0) if steer_input is not None else np.zeros(len(t))
  h, hs = np.zeros(n_hidden), []
  for k in range(fit_steps + 1):
    if steer_input is not None:
      x[steer_input] = sweep[k]
    h = np.tanh(x @ w_in + h @ w_rec)
    hs.append(h)
  keep = slice(fit_steps // 4, None)
  hs, sweep = np.asarray(hs)[keep], sweep[keep]
  psi = np.unwrap(np.arctan2(hs[:, 1], hs[:, 0]))
  amp, phase = gait.tables()
  side = np.where(np.arange(N_JOINTS) < N_JOINTS // 2, 1.0, -1.0)  # left legs first
  is_swing = (np.arange(N_JOINTS) % 2 == 0).astype(np.float64)  # swing, lift per leg
  scale = 1.0 + steer * sweep[:, None] * side[None] * is_swing[None]  # (T, 12)
  q = amp[None] * scale * np.sin(psi[:, None] + 2.0 * np.pi * phase[None])  # set-points (T, 12)
  per_step = gait.max_joint_speed * gait.dt
  command = np.clip((q[1:] - q[:-1]) / per_step, -0.99, 0.99)
  q_norm = 2.0 * (q[:-1] - jr[:, 0]) / (jr[:, 1] - jr[:, 0]) - 1.0
  target = np.arctanh(command) + feedback * q_norm
  # ridge least squares on the oscillator, the latch (as a bias) and the features; the
  # late latch and the pulse are left out (collinear with the latch on the cycle)
  cols = np.r_[0, 1, 2, 5 : 5 + features]
  if steer_input is not None:
    # the steering input, a direct link, as a column too
    hs = np.concatenate([hs, sweep[:, None]], axis=1)
    cols = np.r_[cols, n_hidden]
  f = hs[:-1, cols]
  w = np.linalg.solve(f.T @ f + ridge * len(f) * np.eye(len(cols)), f.T @ target)
  w_out[cols[cols < n_hidden], :N_JOINTS] = w[cols < n_hidden]
  if steer_input is not None:
    w_dir[steer_input, :N_JOINTS] = w[-1]
  if leds:
    w_out[2, N_JOINTS:] = 2.0
  w_dir[joint_angle_offset + np.arange(N_JOINTS), np.arange(N_JOINTS)] = -feedback
  params = {
    'params': {
      'direct': {'kernel': w_dir},
      'input': {'kernel': w_in},
      'output': {'kernel': w_out},
      'recurrent': {'kernel': w_rec},
    }
  }
  params = jax.tree.map(lambda a: jp.asarray(a, jp.float32), params)
  return np.asarray(controllers.make_elman(config).flatten(params))
