"""``mjxswarm demo``: evolve a walking gait for one hexapod on the flat arena, in minutes.

A small, real evolution run that exercises the whole stack (scene, MJX physics, a batched
rollout, an evolution strategy) before the thesis's neuroevolution engine arrives (Elman
RNN, GA, self-adaptive (μ,λ)-ES: a later issue).  What evolves here is deliberately simple:

* **Genome** (37 numbers, unbounded): one gait frequency shared by all joints, and for each
  of the 12 joints an amplitude, a phase and an offset of a sine, ``q_j(t) = o_j + A_j
  sin(2π f t + φ_j)``.  :func:`decode` maps the raw numbers through sigmoid/tanh into safe
  ranges (:data:`FREQ_RANGE`, :data:`AMPLITUDE_MAX`, :data:`OFFSET_MAX`), so every genome is
  a valid gait and the ES needs no bounds handling.
* **Controller**: the robot's joint commands are velocities (integrated-velocity servos,
  ``xml/hexapod.xml``).  Each 30 Hz step commands the velocity that moves the servo's
  set-point (its activation) onto the sine's next angle, normalised by the robot's
  ``max_joint_speed`` and clipped to [-1, 1].  The set-point is the controller's own
  integrator, not a sensor, so the gait is open loop; reading it keeps the set-point on
  the trajectory instead of drifting off it through clipping.
* **Fitness**: distance of the torso along world +x (the robot's front at heading 0) after
  ``steps`` control steps.  A scene that physics flags (``physics.ok`` false: non-finite
  state or a contact/constraint budget overflow) or a non-finite distance scores ``-inf``,
  ranks last and can never become the best.
* **Optimiser**: a (μ/μ_I, λ)-ES with log-normal self-adaptation of one global step size
  (Beyer & Schwefel 2002): each offspring mutates its own σ_i = σ·exp(τ N(0,1)) and is
  x_i = m + σ_i z_i; the new mean is the centroid of the μ best offspring and the new σ
  the geometric mean of their σ_i.  Non-elitist: the parents die, the best-so-far genome
  is only recorded.  The search starts from the all-zero genome (every joint in phase at
  mid amplitude and 1.75 Hz, which shuffles about 0.5 m in 5 s), so what it finds is its
  own, not a tripod we handed it; :func:`tripod_gait` is the hand-set reference gait.

One generation (ask → ``vmap`` rollout over λ scenes → tell) is one jitted function; a
Python loop drives it so a progress bar can show it.  Same seed → same result.
Outputs in ``--out``: ``metrics.csv``, ``best_genome.npy``, ``fitness.png``, ``summary.json``.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import pathlib
import sys
import time
from typing import Callable, NamedTuple, Optional, Sequence

import jax
import jax.numpy as jp
import numpy as np
from flax import struct

from mjxswarm.sim import arenas, physics, robot, scene

GENOME_SIZE = 1 + 3 * len(robot.JOINTS)
"""Frequency, then 12 amplitudes, 12 phases, 12 offsets (joints in ``robot.JOINTS`` order)."""
FREQ_RANGE = (0.5, 3.0)
"""Gait frequency range (Hz); ours: slower barely moves, faster outruns the servos."""
AMPLITUDE_MAX = (0.6, 0.5)
"""Largest sine amplitude (rad) of a (swing, lift) joint; inside the `wide` ranges."""
OFFSET_MAX = 0.25
"""Largest sine centre (rad), either sign, for every joint."""


# ---------------------------------------------------------------------------- config
@dataclasses.dataclass(frozen=True)
class DemoConfig:
  """Static settings of a demo run (they fix shapes or the program, so they are not swept).

  Attributes:
    generations: ES generations (>= 1).
    population: offspring per generation, λ (>= 2); one single-robot scene each.
    parents: μ, the best offspring recombined into the next mean (1 <= μ < λ).
    steps: control steps per rollout (30 Hz: 150 = 5 s).
    seed: PRNG seed; the same seed gives the same run.
    impl: physics backend, ``'jax'``, ``'warp'`` or None (warp on a GPU if installed).
  """
  generations: int = 50
  population: int = 16
  parents: int = 4
  steps: int = 150
  seed: int = 0
  impl: Optional[str] = None

  def __post_init__(self):
    for name, low in (('generations', 1), ('population', 2), ('parents', 1), ('steps', 1)):
      v = getattr(self, name)
      if not isinstance(v, int) or isinstance(v, bool) or v < low:
        raise ValueError(f'DemoConfig.{name}={v!r}; must be an int >= {low}')
    if self.parents >= self.population:
      raise ValueError(f'DemoConfig.parents={self.parents}; a (μ,λ)-ES needs parents < '
                       f'population={self.population}')
    if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
      raise ValueError(f'DemoConfig.seed={self.seed!r}; must be an int >= 0')
    if self.impl not in (None, 'jax', 'warp'):
      raise ValueError(f"DemoConfig.impl={self.impl!r}; allowed: ['jax', 'warp', None]")

  @property
  def duration(self) -> float:
    """Seconds of simulated time per rollout."""
    return self.steps * physics.CONTROL_DT


@struct.dataclass
class EsParams:
  """ES numbers a user may sweep (a pytree: ``vmap`` over it needs no code change).

  ``sigma_init`` is the first step size in raw genome units; ``tau`` the learning rate of
  the log-normal σ mutation (1/sqrt(2n), the usual choice for one global σ); σ stays in
  [``sigma_min``, ``sigma_max``].
  """
  sigma_init: float = 0.3
  tau: float = 1.0 / math.sqrt(2.0 * GENOME_SIZE)
  sigma_min: float = 1e-3
  sigma_max: float = 2.0


# ---------------------------------------------------------------------------- gait
@struct.dataclass
class Gait:
  """A decoded genome: ``q_j(t) = offset_j + amplitude_j sin(2π freq t + phase_j)``."""
  freq: jax.Array       # () Hz
  amplitude: jax.Array  # (12,) rad
  phase: jax.Array      # (12,) rad
  offset: jax.Array     # (12,) rad


_AMP_MAX = np.tile(np.asarray(AMPLITUDE_MAX, np.float32), len(robot.LEGS))  # (12,)


def decode(genome: jax.Array) -> Gait:
  """Raw genome (37,) -> :class:`Gait` inside :data:`FREQ_RANGE` / amplitude / offset bounds."""
  n = len(robot.JOINTS)
  lo, hi = FREQ_RANGE
  return Gait(freq=lo + (hi - lo) * jax.nn.sigmoid(genome[0]),
              amplitude=_AMP_MAX * jax.nn.sigmoid(genome[1:1 + n]),
              phase=genome[1 + n:1 + 2 * n],
              offset=OFFSET_MAX * jp.tanh(genome[1 + 2 * n:1 + 3 * n]))


def encode(gait: Gait) -> np.ndarray:
  """Inverse of :func:`decode` (numpy, for hand-made gaits); values must lie strictly inside."""
  lo, hi = FREQ_RANGE
  logit = lambda p: np.log(p) - np.log1p(-p)
  freq = logit((np.asarray(gait.freq, np.float64) - lo) / (hi - lo))
  amp = logit(np.asarray(gait.amplitude, np.float64) / _AMP_MAX)
  off = np.arctanh(np.asarray(gait.offset, np.float64) / OFFSET_MAX)
  phase = np.asarray(gait.phase, np.float64)
  return np.concatenate([[freq], amp, phase, off]).astype(np.float32)


def tripod_gait(freq: float = 2.0, swing: float = 0.55, lift: float = 0.3,
                direction: int = 1) -> Gait:
  """The textbook alternating tripod (``robot.TRIPODS``), hand-set, not evolved.

  The two tripods are half a cycle apart.  With ``direction=1`` each leg's lift leads its
  swing by a quarter cycle, so a foot is up while it swings forward and down while it
  pushes back: the robot walks towards its front.  ``direction=-1`` makes the lift lag
  instead, which walks it backwards.
  """
  if direction not in (1, -1):
    raise ValueError(f'tripod_gait direction={direction!r}; allowed: [1, -1]')
  phase = np.zeros(len(robot.JOINTS))
  for i, leg in enumerate(robot.LEGS):
    base = 0.0 if leg in robot.TRIPODS[0] else np.pi
    phase[2 * i] = base                                # swing
    phase[2 * i + 1] = base + direction * 0.5 * np.pi  # lift leads (or lags) by 90 degrees
  amplitude = np.tile([swing, lift], len(robot.LEGS))
  return Gait(freq=np.float32(freq), amplitude=amplitude.astype(np.float32),
              phase=phase.astype(np.float32), offset=np.zeros(len(robot.JOINTS), np.float32))


def gait_angles(gait: Gait, t: jax.Array) -> jax.Array:
  """Desired joint angles (12,) at time ``t`` (s)."""
  return gait.offset + gait.amplitude * jp.sin(2.0 * jp.pi * gait.freq * t + gait.phase)


# ---------------------------------------------------------------------------- rollout
def build_env(config: DemoConfig) -> physics.Env:
  """One robot on the flat arena, at the origin, facing world +x; ``batch`` = population."""
  placement = scene.Placement(heading=0.0, heading_spread=0.0, jitter=0.0)
  s = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement))
  return physics.Env(s, physics.PhysicsConfig(impl=config.impl, batch=config.population))


def make_gait_step(env: physics.Env) -> Callable:
  """``step(gait, state) -> state``: one 30 Hz control step of an open-loop sine gait.

  It commands the servo velocity that moves each set-point (its activation) onto the sine's
  next angle, normalised by ``max_joint_speed`` and clipped to [-1, 1]; LEDs off."""
  ix = env.scene.index
  act = np.asarray(ix.act[0])
  lo, hi = (jp.asarray(ix.joint_range[0, :, k]) for k in (0, 1))
  # A command of 1 moves the set-point by max_joint_speed * CONTROL_DT in one control step.
  per_step = env.scene.config.robot.max_joint_speed * physics.CONTROL_DT
  leds = jp.zeros((1, 2))

  def step(gait: Gait, state):
    t_next = (state.step + 1).astype(jp.float32) * physics.CONTROL_DT
    target = jp.clip(gait_angles(gait, t_next), lo, hi)
    command = jp.clip((target - state.data.act[act]) / per_step, -1.0, 1.0)
    return env.step(state, jp.concatenate([command[None], leds], axis=1))

  return step


def make_evaluate(env: physics.Env, steps: int) -> Callable[[jax.Array, jax.Array], dict]:
  """``evaluate(genome (37,), key) -> {'forward', 'lateral', 'ok'}`` for one scene (vmappable).

  ``forward``/``lateral`` are the torso's displacement along world x / y (m) after ``steps``
  control steps; ``ok`` is ``physics.ok`` of the final state (flags are sticky).
  """
  root = np.asarray(env.scene.index.root_qpos[0]) + np.arange(3)
  gait_step = make_gait_step(env)

  def evaluate(genome, key):
    gait = decode(genome)
    state = env.reset(key)
    start = state.data.qpos[root]
    state, _ = jax.lax.scan(lambda st, _: (gait_step(gait, st), None), state, None, length=steps)
    moved = state.data.qpos[root] - start
    return {'forward': moved[0], 'lateral': moved[1], 'ok': physics.ok(state)}

  return evaluate


def fitness_of(terms: dict) -> jax.Array:
  """Forward distance; ``-inf`` where physics flagged the scene or the value is not finite."""
  f = terms['forward']
  return jp.where(terms['ok'] & jp.isfinite(f), f, -jp.inf)


# ---------------------------------------------------------------------------- ES
@struct.dataclass
class EsState:
  mean: jax.Array    # (n,) centroid of the parents
  sigma: jax.Array   # () global step size
  sigmas: jax.Array  # (λ,) the step sizes the last ask gave its offspring


class Strategy(NamedTuple):
  init: Callable
  ask: Callable
  tell: Callable


def make_es(population: int, parents: int, dim: int) -> Strategy:
  """(μ/μ_I, λ)-σSA-ES: ``init(key, mean, params)``, ``ask(key, state, params)``,
  ``tell(key, genomes, fitness, state, params)``.  Higher fitness is better.
  """

  def init(key, mean, params: EsParams) -> EsState:
    del key  # deterministic start; the key keeps the shared strategy signature
    return EsState(mean=jp.asarray(mean, jp.float32), sigma=jp.asarray(params.sigma_init, jp.float32),
                   sigmas=jp.full((population,), params.sigma_init, jp.float32))

  def ask(key, state: EsState, params: EsParams):
    k_sigma, k_z = jax.random.split(key)
    sigmas = state.sigma * jp.exp(params.tau * jax.random.normal(k_sigma, (population,)))
    sigmas = jp.clip(sigmas, params.sigma_min, params.sigma_max)
    genomes = state.mean + sigmas[:, None] * jax.random.normal(k_z, (population, dim))
    return genomes, state.replace(sigmas=sigmas)

  def tell(key, genomes, fitness, state: EsState, params: EsParams):
    del key, params
    # NaN counts as -inf: it sorts last and is never selected ahead of a finite value.
    fitness = jp.where(jp.isnan(fitness), -jp.inf, fitness)
    order = jp.argsort(-fitness)[:parents]
    mean = genomes[order].mean(axis=0)
    sigma = jp.exp(jp.log(state.sigmas[order]).mean())
    return state.replace(mean=mean, sigma=sigma), {'sigma': sigma}

  return Strategy(init, ask, tell)


# ---------------------------------------------------------------------------- run
@struct.dataclass
class Carry:
  es: EsState
  best_genome: jax.Array   # (n,) best genome seen so far
  best_fitness: jax.Array  # () its fitness (-inf until a valid one appears)


def make_generation(config: DemoConfig, env: physics.Env):
  """``init(key, params) -> Carry`` and ``generation(carry, key, params) -> (carry, metrics)``.

  ``generation`` is pure: ask λ genomes, evaluate them in λ scenes under ``vmap`` with one
  shared rollout key (common random numbers), tell.  Metrics (all scalars):
  ``best``/``mean``/``std`` of this generation's valid fitnesses, ``best_so_far``,
  ``invalid`` (scenes scored -inf), ``sigma`` and the best offspring's ``lateral`` drift.
  """
  es = make_es(config.population, config.parents, GENOME_SIZE)
  evaluate = jax.vmap(make_evaluate(env, config.steps), in_axes=(0, None))

  def init(key, params: EsParams) -> Carry:
    state = es.init(key, jp.zeros(GENOME_SIZE), params)
    return Carry(es=state, best_genome=state.mean, best_fitness=jp.asarray(-jp.inf, jp.float32))

  def generation(carry: Carry, key, params: EsParams):
    k_ask, k_eval, k_tell = jax.random.split(key, 3)
    genomes, state = es.ask(k_ask, carry.es, params)
    terms = evaluate(genomes, k_eval)
    fitness = fitness_of(terms)
    state, es_metrics = es.tell(k_tell, genomes, fitness, state, params)
    i = jp.argmax(fitness)
    improved = fitness[i] > carry.best_fitness
    valid = jp.isfinite(fitness)
    n_valid = jp.maximum(valid.sum(), 1)
    mean = jp.where(valid, fitness, 0.0).sum() / n_valid
    std = jp.sqrt(jp.where(valid, (fitness - mean) ** 2, 0.0).sum() / n_valid)
    mean, std = (jp.where(valid.any(), v, jp.nan) for v in (mean, std))  # none valid: no mean
    carry = Carry(es=state, best_genome=jp.where(improved, genomes[i], carry.best_genome),
                  best_fitness=jp.where(improved, fitness[i], carry.best_fitness))
    metrics = dict(best=fitness[i], mean=mean, std=std, best_so_far=carry.best_fitness,
                   invalid=(~valid).sum(), lateral=terms['lateral'][i], **es_metrics)
    return carry, metrics

  return init, generation


@dataclasses.dataclass
class DemoResult:
  config: DemoConfig
  metrics: dict            # name -> (generations,) numpy array
  best_genome: np.ndarray  # (37,)
  best_fitness: float      # m travelled along +x by the best genome
  impl: str
  compile_s: float
  run_s: float

  @property
  def speed(self) -> float:
    """Walking speed (m/s) of the best genome: its forward distance over the rollout time."""
    return self.best_fitness / self.config.duration


class _Program(NamedTuple):
  env: physics.Env
  init: Callable      # (key, params) -> Carry
  step: Callable      # compiled generation: (carry, key, params) -> (carry, metrics)


# Compiled generations by shape-fixing settings (population, parents, steps, impl): a
# second run with another seed, length or EsParams in the same process skips the compile.
_PROGRAMS: dict = {}


def _shape_key(config: DemoConfig) -> DemoConfig:
  return dataclasses.replace(config, seed=0, generations=1)


def _program(config: DemoConfig) -> _Program:
  key = _shape_key(config)
  if key not in _PROGRAMS:
    env = build_env(config)
    init, generation = make_generation(config, env)
    params = jax.eval_shape(_as_arrays, EsParams())
    carry = jax.eval_shape(init, jax.random.key(0), params)
    step = jax.jit(generation).lower(carry, jax.random.key(0), params).compile()
    _PROGRAMS[key] = _Program(env, init, step)
  return _PROGRAMS[key]


def _as_arrays(params: EsParams) -> EsParams:
  """float32 leaves, so every EsParams matches the one compiled signature."""
  return jax.tree.map(lambda x: jp.asarray(x, jp.float32), params)


def run(config: DemoConfig, params: EsParams = EsParams(), progress: bool = True) -> DemoResult:
  """Builds the scene, compiles one generation (once per shape), runs ``config.generations``."""
  params = _as_arrays(params)
  if progress:
    impl = config.impl or physics.default_impl()
    print(f'mjxswarm demo: evolving a gait for one hexapod to walk along +x ({config.generations} '
          f'generations, λ={config.population}, μ={config.parents}, {config.duration:.1f} s '
          f'rollouts, physics {impl} on {jax.default_backend()})', flush=True)
    if _shape_key(config) not in _PROGRAMS:
      print('compiling one generation (once; about a minute on a 2-core CPU)...', flush=True)
  t0 = time.perf_counter()
  program = _program(config)
  compile_s = time.perf_counter() - t0
  env, step = program.env, program.step
  k_init, k_gens = jax.random.split(jax.random.key(config.seed))
  gen_keys = jax.random.split(k_gens, config.generations)
  carry = program.init(k_init, params)

  rows = []
  bar = _progress_bar(config.generations, progress)
  t1 = time.perf_counter()
  for g in range(config.generations):
    carry, metrics = step(carry, gen_keys[g], params)
    metrics = jax.device_get(metrics)
    rows.append(metrics)
    if bar is not None:
      minutes = (time.perf_counter() - t1) / 60.0
      bar.set_postfix_str(f"best {float(metrics['best']):.2f} m, mean {float(metrics['mean']):.2f} m, "
                          f"best so far {float(metrics['best_so_far']):.2f} m, "
                          f'{(g + 1) / max(minutes, 1e-9):.0f} gen/min', refresh=False)
      bar.update(1)
  if bar is not None:
    bar.close()
  run_s = time.perf_counter() - t1
  metrics = {k: np.asarray([r[k] for r in rows]) for k in rows[0]}
  return DemoResult(config=config, metrics=metrics, best_genome=np.asarray(carry.best_genome),
                    best_fitness=float(carry.best_fitness), impl=env.impl, compile_s=compile_s,
                    run_s=run_s)


def _progress_bar(total: int, enabled: bool):
  if not enabled:
    return None
  from tqdm.auto import tqdm
  # tqdm's own rate is per second; the postfix gives generations per minute instead.
  return tqdm(total=total, desc='generation', unit='gen', dynamic_ncols=True,
              bar_format='{desc} {n_fmt}/{total_fmt} |{bar}| {elapsed}<{remaining}{postfix}')


# ---------------------------------------------------------------------------- outputs
CSV_COLUMNS = ('generation', 'best', 'mean', 'std', 'best_so_far', 'invalid', 'sigma', 'lateral')


def save(result: DemoResult, out: pathlib.Path) -> dict:
  """Writes metrics.csv, best_genome.npy, fitness.png and summary.json; returns their paths."""
  out.mkdir(parents=True, exist_ok=True)
  m = result.metrics
  paths = {'metrics': out / 'metrics.csv', 'genome': out / 'best_genome.npy',
           'plot': out / 'fitness.png', 'summary': out / 'summary.json'}
  with open(paths['metrics'], 'w', newline='') as f:
    w = csv.writer(f)
    w.writerow(CSV_COLUMNS)
    for g in range(len(m['best'])):
      w.writerow([g + 1] + [_fmt(m[k][g]) for k in CSV_COLUMNS[1:]])
  np.save(paths['genome'], result.best_genome)
  plot_fitness(m, paths['plot'])
  gait = jax.device_get(decode(jp.asarray(result.best_genome)))
  summary = dict(config=dataclasses.asdict(result.config), impl=result.impl,
                 backend=jax.default_backend(), compile_s=round(result.compile_s, 2),
                 run_s=round(result.run_s, 2), initial_best_m=float(m['best_so_far'][0]),
                 final_best_m=result.best_fitness, best_speed_m_s=result.speed,
                 best_gait=dict(freq_hz=float(gait.freq), amplitude=gait.amplitude.tolist(),
                                phase=gait.phase.tolist(), offset=gait.offset.tolist()),
                 joints=list(robot.JOINTS))
  paths['summary'].write_text(json.dumps(summary, indent=2) + '\n')
  return paths


def _fmt(v) -> str:
  v = float(v)
  return repr(v) if not math.isfinite(v) else f'{v:.6g}'


def plot_fitness(metrics: dict, path: pathlib.Path) -> None:
  """Best, mean and best-so-far fitness over generations as a PNG (matplotlib, else PIL)."""
  gens = np.arange(1, len(metrics['best']) + 1)
  curves = [('best', metrics['best'], '#d62728'), ('mean', metrics['mean'], '#1f77b4'),
            ('best so far', metrics['best_so_far'], '#2ca02c')]
  try:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
  except ImportError:
    _plot_pil(gens, curves, path)
    return
  fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
  for label, ys, color in curves:
    ax.plot(gens, np.where(np.isfinite(ys), ys, np.nan), label=label, color=color, marker='.')
  ax.set_xlabel('generation')
  ax.set_ylabel('forward distance (m)')
  ax.set_title('mjxswarm demo: gait evolution')
  ax.grid(alpha=0.3)
  ax.legend()
  fig.tight_layout()
  fig.savefig(path)
  plt.close(fig)


def _plot_pil(gens, curves, path, size=(720, 432), margin=50):
  """A plain line plot with PIL (a declared dependency) for installs without matplotlib."""
  from PIL import Image, ImageDraw
  img = Image.new('RGB', size, 'white')
  d = ImageDraw.Draw(img)
  ys = np.concatenate([c[1] for c in curves])
  ys = ys[np.isfinite(ys)]
  y0, y1 = (float(ys.min()), float(ys.max())) if ys.size else (0.0, 1.0)
  y1 = y1 if y1 > y0 else y0 + 1.0
  x0, x1 = float(gens[0]), float(max(gens[-1], gens[0] + 1))
  w, h = size
  px = lambda x: margin + (x - x0) / (x1 - x0) * (w - 2 * margin)
  py = lambda y: h - margin - (y - y0) / (y1 - y0) * (h - 2 * margin)
  d.rectangle([margin, margin, w - margin, h - margin], outline='black')
  d.text((margin, 15), 'forward distance (m) per generation', fill='black')
  d.text((5, margin - 5), f'{y1:.2f}', fill='black')
  d.text((5, h - margin - 5), f'{y0:.2f}', fill='black')
  d.text((w - margin - 20, h - margin + 10), f'gen {int(x1)}', fill='black')
  for k, (label, vals, color) in enumerate(curves):
    pts = [(px(x), py(y)) for x, y in zip(gens, vals) if np.isfinite(y)]
    if len(pts) > 1:
      d.line(pts, fill=color, width=2)
    d.text((w - margin - 110, margin + 8 + 14 * k), label, fill=color)
  img.save(path)


# ---------------------------------------------------------------------------- CLI
def parser() -> argparse.ArgumentParser:
  defaults = DemoConfig()
  p = argparse.ArgumentParser(
      prog='mjxswarm demo',
      description='Evolve an open-loop gait so that one hexapod walks along +x on the flat arena '
                  '(a (μ/μ, λ)-ES with self-adaptive step size, all λ rollouts batched in MJX).')
  p.add_argument('--generations', type=int, default=defaults.generations, help='ES generations (default %(default)s)')
  p.add_argument('--population', type=int, default=defaults.population, help='offspring per generation λ (default %(default)s)')
  p.add_argument('--parents', type=int, default=defaults.parents, help='parents μ < λ (default %(default)s)')
  p.add_argument('--steps', type=int, default=defaults.steps,
                 help='30 Hz control steps per rollout (default %(default)s = 5 s)')
  p.add_argument('--seed', type=int, default=defaults.seed, help='PRNG seed (default %(default)s)')
  p.add_argument('--out', default='runs/demo', help='output folder (default %(default)s)')
  p.add_argument('--impl', choices=('auto', 'jax', 'warp'), default='auto',
                 help="physics backend; auto: warp on a GPU if warp-lang is installed, else jax")
  p.add_argument('--quiet', action='store_true', help='no progress bar')
  return p


def config_from_args(args: argparse.Namespace) -> DemoConfig:
  impl = None if args.impl == 'auto' else args.impl
  if impl == 'warp' and not physics.warp_available():
    raise ValueError("--impl warp needs warp-lang: pip install 'mjxswarm[warp]'")
  return DemoConfig(generations=args.generations, population=args.population, parents=args.parents,
                    steps=args.steps, seed=args.seed, impl=impl)


def summary_line(result: DemoResult) -> str:
  m = result.metrics
  gait = decode(jp.asarray(result.best_genome))
  return (f"best forward distance in {result.config.duration:.1f} s: {m['best_so_far'][0]:.2f} m "
          f"(generation 1) -> {result.best_fitness:.2f} m (generation {len(m['best'])}); "
          f'best gait walks {result.speed:.2f} m/s at {float(gait.freq):.2f} Hz '
          f'[compile {result.compile_s:.0f} s, evolution {result.run_s:.0f} s]')


def main(argv: Optional[Sequence[str]] = None) -> int:
  """``mjxswarm demo [flags]``: run, print a summary line, save outputs; returns 0."""
  p = parser()
  args = p.parse_args(argv)
  try:
    config = config_from_args(args)
  except ValueError as e:
    p.error(str(e))
  out = pathlib.Path(args.out)
  if out.exists() and not out.is_dir():
    p.error(f'--out {str(out)!r} exists and is not a folder')
  result = run(config, progress=not args.quiet)
  paths = save(result, out)
  print(summary_line(result))
  print(f"outputs: {', '.join(str(v) for v in paths.values())}")
  return 0


if __name__ == '__main__':
  sys.exit(main())
