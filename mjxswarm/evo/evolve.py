"""The neuroevolution engine: one jitted program evaluates trials × λ individuals × M
evaluations × robots; generations run in ``lax.scan`` chunks (thesis Ch3 §3.2, Ch4 §4.2,
Ch5 §5.2).

``EvolveConfig`` is a list of :class:`Stage` s (incremental evolution, Ch4 Exp-0 -> Exp-1):
each stage has its scene, sensors, fitness and number of generations, and starts from the
previous stage's population.  For one stage::

    prog = make_stage(config, s)                  # builds scene, env, sensors, controller
    state = prog.init(key, params)                # (trials, ...) strategy states
    state, metrics = prog.run(state, g0, length, key, params)   # `length` generations

``run`` is pure: a ``lax.scan`` over generations whose body vmaps one generation over
trials; a generation asks the strategy for λ genomes, rolls each out M times (the same M
reset keys for every individual: common random numbers) for T control steps with
the fitness accumulated inside the time scan (O(1) memory in T), averages the named terms
over M and tells the strategy the mean ``total``.  A scene whose physics flagged NaN or a
budget overflow gets NaN fitness, which ranks worst and never becomes the best.  Keys are
``fold_in(root, trial, stage, generation)``, so a run split into chunks, or stopped and
resumed from a checkpoint, gives bit-for-bit the run it would have been in one piece.

:func:`evolve` is the host driver (CLI ``mjxswarm evolve``): progress bar, metrics.csv,
atomic checkpoints, ``resume``, best genomes, the fitness-curve PNG.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import time
from typing import Any, Callable, Dict, NamedTuple, Optional, Sequence, Tuple

import jax
import jax.numpy as jp
import numpy as np
from flax import struct

from mjxswarm import config as config_lib, runio, sharding
from mjxswarm.evo import controllers, fitness as fitness_lib, strategies
from mjxswarm.measures import stepinfo
from mjxswarm.measures.stats import finite_stats
from mjxswarm.sim import physics, robot, scene as scene_lib, sensors

STRATEGIES = ('es', 'ga')


# ----------------------------------------------------------------------------- configs
@dataclasses.dataclass(frozen=True)
class Stage:
  """One stage of an incremental evolution.

  Attributes:
    name: label used in logs (e.g. ``'exp0-0C'``).
    scene: the scene (arena, robots, placement).
    fitness: a ``fitness.FITNESSES`` name (``'ch3'``, ``'ch4'``, ``'ch5'``, ``'distance'``
      or one added with ``fitness.register``).
    fitness_params: that fitness's Params pytree (weights K_j and constants).
    generations: generations of this stage.
    steps: control steps T per evaluation (Table B.1: 5000 = 166 s).
    evaluations: M evaluations per individual, averaged (Table B.1: 1).
    sensors: observation layout, camera, IR, ablation mask.
    physics: physics options (``batch`` is set by the engine to trials × λ × M).
  """
  name: str
  scene: scene_lib.SceneConfig
  fitness: str
  fitness_params: Any
  generations: int
  steps: int = 5000
  evaluations: int = 1
  sensors: sensors.SensorConfig = sensors.SensorConfig('ch4')
  physics: physics.PhysicsConfig = physics.PhysicsConfig()

  def __post_init__(self):
    if self.fitness not in fitness_lib.FITNESSES:
      raise ValueError(f'Stage.fitness={self.fitness!r}; allowed: {sorted(fitness_lib.FITNESSES)}')
    for name in ('generations', 'steps', 'evaluations'):
      v = getattr(self, name)
      if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError(f'Stage({self.name}).{name}={v!r}; must be an int >= 1')


@dataclasses.dataclass(frozen=True)
class EvolveConfig:
  """A whole evolution: controller, strategy, stages, trials.

  Attributes:
    name: preset name (or any label).
    stages: one or more :class:`Stage`; every stage's layout must give the controller's inputs.
    controller: a :data:`controllers.CONTROLLERS` name; ``controller_kwargs`` its config
      fields as (name, value) pairs (``n_in`` comes from the layout).
    strategy: ``'es'`` ((μ,λ)-ES, Ch4 Algorithm 2) or ``'ga'`` (Ch3 Table 3.1).
    population: λ (ES) or the GA's population; ``parents``: μ (ES only);
      ``tournament``, ``elite``: GA only.
    strategy_params: ``strategies.ESParams`` or ``GAParams`` (sweepable).
    trials: independent evolutions run as one vmapped program.
    chunk: generations per jitted chunk (checkpoints and logs between chunks).
    seed: root PRNG seed.
    devices: devices the population axis of every evaluation is sharded over
      (:mod:`mjxswarm.sharding`; 1 = none); ``population`` must be divisible by it.  The
      strategy update stays replicated.
    sweep: ``((key, (value, ...)), ...)``: hyperparameters varied across trials in the same
      vmapped program, keys as in :func:`apply_overrides` but only ones that change
      ``Params`` (``es.*``/``ga.*`` and ``fitness.*``; not shapes, steps or scenes).  The
      points are the product of the value lists; ``trials`` is split evenly over them,
      trial ``t`` running point ``t // (trials // points)`` (:func:`sweep_points`).
  """
  name: str
  stages: Tuple[Stage, ...]
  controller: str = 'elman'
  controller_kwargs: Tuple[Tuple[str, Any], ...] = (('n_hidden', 64),)
  strategy: str = 'es'
  population: int = 64
  parents: int = 20
  tournament: int = 2
  elite: int = 1
  strategy_params: Any = strategies.ESParams()
  trials: int = 1
  chunk: int = 10
  seed: int = 0
  devices: int = 1
  sweep: Tuple[Tuple[str, Tuple[str, ...]], ...] = ()

  def __post_init__(self):
    if not self.stages:
      raise ValueError('EvolveConfig.stages is empty; give at least one Stage')
    if self.strategy not in STRATEGIES:
      raise ValueError(f'EvolveConfig.strategy={self.strategy!r}; allowed: {list(STRATEGIES)}')
    if self.controller not in controllers.CONTROLLERS:
      raise ValueError(f'EvolveConfig.controller={self.controller!r}; allowed: {sorted(controllers.CONTROLLERS)}')
    for name in ('population', 'trials', 'chunk', 'parents', 'tournament'):
      v = getattr(self, name)
      if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError(f'EvolveConfig.{name}={v!r}; must be an int >= 1')
    want = strategies.ESParams if self.strategy == 'es' else strategies.GAParams
    if not isinstance(self.strategy_params, want):
      raise ValueError(f'EvolveConfig.strategy_params is {type(self.strategy_params).__name__}; '
                       f"strategy {self.strategy!r} needs {want.__name__}")
    sizes = {s.sensors.obs_size for s in self.stages}
    if len(sizes) != 1:
      raise ValueError(f'EvolveConfig.stages have observation sizes {sorted(sizes)}; '
                       'one genome needs one layout size across stages')
    self.strategy_config  # validates μ < λ, tournament, elite
    sharding.check('EvolveConfig', 'population', self.population, self.devices)
    if self.sweep:
      sweep_points(self)  # validates keys, values and trials before anything compiles

  @property
  def obs_size(self) -> int:
    return self.stages[0].sensors.obs_size

  @property
  def strategy_config(self):
    dim = self.make_controller().genome_size
    if self.strategy == 'es':
      return strategies.ESConfig(dim=dim, mu=self.parents, lam=self.population)
    return strategies.GAConfig(dim=dim, population=self.population, tournament=self.tournament,
                               elite=self.elite)

  def make_controller(self) -> controllers.Controller:
    return controllers.make_controller(self.controller, n_in=self.obs_size, **dict(self.controller_kwargs))

  @property
  def generations(self) -> int:
    return sum(s.generations for s in self.stages)

  # used by `mjxswarm info <preset>` (it shows the last stage's scene)
  @property
  def scene(self) -> scene_lib.SceneConfig:
    return self.stages[-1].scene

  @property
  def physics(self) -> physics.PhysicsConfig:
    return self.stages[-1].physics

  def facts(self) -> dict:
    """JSON-able summary: sizes and every parameter (no compilation)."""
    ctrl = self.make_controller()
    out = dict(name=self.name, obs_size=self.obs_size, genome_size=ctrl.genome_size,
               controller=self.controller, controller_config=dataclasses.asdict(ctrl.config),
               strategy=self.strategy, population=self.population, trials=self.trials, devices=self.devices,
               generations=self.generations, robots=self.stages[-1].scene.robots,
               strategy_params=runio.plain(self.strategy_params))
    if self.sweep:
      out['sweep'] = {k: list(v) for k, v in self.sweep}
      out['sweep_points'] = [p for p, _ in sweep_points(self)]
    if self.strategy == 'es':
      out['parents'] = self.parents
      out['tau'] = float(strategies.tau(self.strategy_params, ctrl.genome_size))
      out['tau_prime'] = float(strategies.tau_prime(self.strategy_params, ctrl.genome_size))
    else:
      out.update(tournament=self.tournament, elite=self.elite)
    out['stages'] = [dict(name=s.name, arena=s.scene.arena.name, robots=s.scene.robots,
                          generations=s.generations, steps=s.steps, evaluations=s.evaluations,
                          layout=s.sensors.layout, fitness=s.fitness,
                          fitness_params=runio.plain(s.fitness_params),
                          heading_spread=s.scene.placement.heading_spread,
                          physics=dataclasses.asdict(s.physics))
                     for s in self.stages]
    return out


# ----------------------------------------------------------------------------- overrides
STAGE_KEYS = ('generations', 'steps', 'evaluations', 'robots')


def apply_overrides(config: EvolveConfig, items: Sequence[str]) -> EvolveConfig:
  """``key=value`` overrides (CLI ``--set``).  Keys:

  * an EvolveConfig field (``trials``, ``population``, ``parents``, ``chunk``, ``seed``...);
  * ``es.<field>`` / ``ga.<field>``: strategy params (``es.sigma_max=0.1``);
  * ``fitness.<field>[.<field>]``: fitness params of every stage (``fitness.k2=0``,
    ``fitness.delta.c3=100``); ``physics.<field>``, ``sensors.<field>``: every stage;
  * ``steps``, ``generations``, ``evaluations``, ``robots``: every stage; prefix
    ``stage<k>.`` for one stage (``stage0.generations=20``, ``stage1.fitness.k2=0``).
  """
  top = {}  # EvolveConfig fields, applied together (population and parents constrain each other)
  fields = {f.name: f for f in dataclasses.fields(config)}
  for item in items:
    if '=' not in item:
      raise ValueError(f'--set {item!r}: expected key=value')
    key, text = item.split('=', 1)
    path = key.strip().split('.')
    stages = range(len(config.stages))
    if path[0].startswith('stage') and path[0][5:].isdigit():
      k = int(path[0][5:])
      if k >= len(config.stages):
        raise ValueError(f'--set {key}: no stage {k}; stages 0..{len(config.stages) - 1}')
      stages, path = [k], path[1:]
    elif path[0] in ('es', 'ga'):
      if path[0] != config.strategy:
        raise ValueError(f'--set {key}: the strategy is {config.strategy!r}, not {path[0]!r}')
      config = dataclasses.replace(config, strategy_params=config_lib.set_path(config.strategy_params, path[1:], text, key))
      continue
    elif len(path) == 1 and path[0] not in STAGE_KEYS:
      if path[0] not in fields or path[0] in ('stages', 'strategy_params', 'sweep'):
        allowed = sorted(set(fields) - {'stages', 'strategy_params', 'sweep'}) + list(STAGE_KEYS)
        raise ValueError(f'--set {key}: no such setting; allowed: {allowed}, or es.*, ga.*, '
                         'fitness.*, physics.*, sensors.*, stage<k>.*')
      top[path[0]] = config_lib.coerce(getattr(config, path[0]), text, key)
      continue
    new_stages = list(config.stages)
    for k in stages:
      s = new_stages[k]
      if path[0] == 'robots':
        s = dataclasses.replace(s, scene=dataclasses.replace(s.scene, robots=int(text)))
      elif path[0] == 'fitness':
        s = dataclasses.replace(s, fitness_params=config_lib.set_path(s.fitness_params, path[1:], text, key))
      elif path[0] in ('physics', 'sensors', 'scene'):
        s = dataclasses.replace(s, **{path[0]: config_lib.set_path(getattr(s, path[0]), path[1:], text, key)})
      else:
        s = config_lib.set_path(s, path, text, key)
      new_stages[k] = s
    config = dataclasses.replace(config, stages=tuple(new_stages))
  if top:
    config = dataclasses.replace(config, **top)
  return config


def _with_params(config: EvolveConfig, strategy_params, fitness_params: Sequence[Any]) -> EvolveConfig:
  """``config`` with these strategy and per-stage fitness params (what :class:`Params` carries)."""
  stages = tuple(dataclasses.replace(s, fitness_params=f) for s, f in zip(config.stages, fitness_params))
  return dataclasses.replace(config, strategy_params=strategy_params, stages=stages)


def sweep_points(config: EvolveConfig) -> list:
  """``[(point, config), ...]``: each point of ``config.sweep`` (a ``{key: value}`` dict, the
  product of the value lists) and the sweep-free config it runs.  Raises ``ValueError``
  naming the key for a bad key or value, a key that changes more than ``Params``, or
  ``trials`` not divisible by the number of points."""
  import itertools
  base = dataclasses.replace(config, sweep=())
  keys = []
  for entry in config.sweep:
    if not (isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[1], tuple) and entry[1]):
      raise ValueError(f'EvolveConfig.sweep entry {entry!r}: expected (key, (value, ...)) with '
                       'at least one value')
    keys.append(entry[0])
  if len(set(keys)) != len(keys):
    raise ValueError(f'EvolveConfig.sweep: key given twice in {keys}')
  points = []
  for values in itertools.product(*(v for _, v in config.sweep)):
    point = dict(zip(keys, (str(v) for v in values)))
    try:
      cfg = apply_overrides(base, [f'{k}={v}' for k, v in point.items()])
    except ValueError as e:
      raise ValueError(f'EvolveConfig.sweep: {e}') from None
    if _with_params(cfg, base.strategy_params, [s.fitness_params for s in base.stages]) != base:
      raise ValueError(f'EvolveConfig.sweep: {sorted(point)} change more than the strategy/fitness '
                       'params; a sweep may only vary es.*, ga.* and fitness.* values (one program '
                       'for every trial)')
    points.append((point, cfg))
  if config.trials % len(points):
    raise ValueError(f'EvolveConfig.trials={config.trials} does not split over the sweep\'s '
                     f'{len(points)} points; use a multiple of {len(points)}')
  return points


# ----------------------------------------------------------------------------- programs
@struct.dataclass
class Params:
  """What a sweep may vary without recompiling: strategy and per-stage fitness params.

  ``per_trial``: every leaf has a leading trial axis (one value per trial, a sweep), instead
  of one value shared by all trials."""
  strategy: Any
  fitness: Tuple[Any, ...]
  per_trial: bool = struct.field(pytree_node=False, default=False)


def default_params(config: EvolveConfig) -> Params:
  """The config's own params, shared by every trial (``config.sweep`` is not applied)."""
  return Params(strategy=config.strategy_params, fitness=tuple(s.fitness_params for s in config.stages))


def trial_params(config: EvolveConfig) -> Params:
  """The params :func:`evolve` runs with: per-trial (leading axis ``trials``), trial ``t``
  holding sweep point ``t // (trials // points)``, or the config's own params in every trial
  without a sweep.  Runs with and without a sweep therefore share one compiled program."""
  if not config.sweep:
    return _broadcast(default_params(config), config.trials)
  points = [default_params(cfg) for _, cfg in sweep_points(config)]
  each = config.trials // len(points)
  stacked = jax.tree.map(lambda *xs: jp.repeat(jp.stack([jp.asarray(x) for x in xs]), each, axis=0),
                         *points)
  return stacked.replace(per_trial=True)


def _broadcast(params: Params, trials: int) -> Params:
  """Shared params as per-trial ones (every trial the same)."""
  return jax.tree.map(lambda x: jp.broadcast_to(jp.asarray(x), (trials,) + jp.shape(x)),
                      params).replace(per_trial=True)


def trial_point(config: EvolveConfig, trial: int) -> dict:
  """The sweep point ``{key: value}`` of ``trial`` (``{}`` without a sweep)."""
  return _trial_entry(config, trial)[0]


def trial_config(config: EvolveConfig, trial: int) -> EvolveConfig:
  """The sweep-free config that ``trial`` runs (``config`` itself without a sweep): e.g. to
  :func:`replay` that trial's genome with its own fitness params."""
  return _trial_entry(config, trial)[1]


def _trial_entry(config: EvolveConfig, trial: int):
  if not 0 <= trial < config.trials:
    raise ValueError(f'trial={trial}; allowed 0..{config.trials - 1}')
  if not config.sweep:
    return {}, config
  points = sweep_points(config)
  return points[trial // (config.trials // len(points))]


class StageProgram(NamedTuple):
  stage: Stage
  env: physics.Env
  sensors: sensors.Sensors
  controller: controllers.Controller
  strategy: strategies.Strategy
  rollout: Callable   # (genome, key, fitness_params) -> terms
  evaluate: Callable  # (genomes (λ, n), key, fitness_params) -> terms (λ,)
  generation: Callable  # one trial: (state, key, params) -> (state, metrics)
  generation_key: Callable  # (root key, trial, generation) -> that generation's key
  init: Callable      # (key, params) -> trial-stacked strategy state
  run: Callable       # (state, g0, length, key, params) -> (state, metrics (length, trials))


def episode(env, sense, ctrl, fit, steps: int, genome, key, fparams, record: bool = False):
  """One evaluation of ``genome``: reset, then ``steps`` × (controller -> physics -> sensors
  -> fitness update) in a ``lax.scan``.  Returns (final EnvState, fitness accumulator,
  (qpos (steps + 1, nq), leds (steps + 1, N, 2)) from the reset on if ``record`` else None)."""
  n = env.robots
  cparams = ctrl.unflatten(genome)
  state = env.reset(key)
  obs, parts = sense.observe(state)
  acc = fit.init(n, reference=stepinfo.step_info(env, state, parts))

  def body(carry, t):
    state, ccarry, acc, obs = carry
    action, ccarry = ctrl.apply(cparams, ccarry, obs, t)
    state = env.step(state, action)
    obs, parts = sense.observe(state)
    acc = fit.update(acc, stepinfo.step_info(env, state, parts), fparams)
    return (state, ccarry, acc, obs), ((state.data.qpos, state.leds) if record else None)

  start = state
  (state, _, acc, _), trace = jax.lax.scan(body, (state, ctrl.init_carry(n), acc, obs), jp.arange(steps))
  if record:
    trace = tuple(jp.concatenate([x0[None], x]) for x0, x in zip((start.data.qpos, start.leds), trace))
  return state, acc, trace


def trial_keys(key: jax.Array, trials: int) -> jax.Array:
  return jax.vmap(lambda i: jax.random.fold_in(key, i))(jp.arange(trials))


def _stage_parts(config: EvolveConfig, index: int, batch: int):
  """(scene, env, sensors, controller, fitness) of stage ``index`` for ``batch`` scenes."""
  stage = config.stages[index]
  sc = scene_lib.build_scene(stage.scene)
  env = physics.Env(sc, dataclasses.replace(stage.physics, batch=batch))
  return sc, env, sensors.Sensors(sc, stage.sensors), config.make_controller(), fitness_lib.FITNESSES[stage.fitness]()


def make_stage(config: EvolveConfig, index: int) -> StageProgram:
  """The pure functions of stage ``index`` (builds its scene and env; nothing is compiled)."""
  stage = config.stages[index]
  sc, env, sense, ctrl, fit = _stage_parts(config, index,
                                           config.trials * config.population * stage.evaluations)
  scfg = config.strategy_config
  strategy = strategies.make_es(scfg) if config.strategy == 'es' else strategies.make_ga(scfg)
  mesh = sharding.mesh(config.devices, 'EvolveConfig.devices')

  def rollout(genome, key, fparams) -> dict:
    """One evaluation: reset, T control steps, fitness terms (scalars)."""
    state, acc, _ = episode(env, sense, ctrl, fit, stage.steps, genome, key, fparams)
    terms = fit.finalize(acc, fparams)
    terms = {k: jp.asarray(v, jp.float32) for k, v in terms.items()}
    terms['x_final'] = state.data.xpos[sc.index.torso_body][:, 0].mean()
    terms['physics_ok'] = physics.ok(state).astype(jp.float32)
    good = physics.ok(state) & (terms.get('valid', 1.0) > 0)
    terms['total'] = jp.where(good, terms['total'], jp.nan)
    return terms

  def evaluate(genomes, key, fparams) -> dict:
    keys = jax.random.split(key, stage.evaluations)  # shared by all individuals
    per_individual = lambda gs, ks, fp: jax.vmap(lambda g: jax.vmap(lambda k: rollout(g, k, fp))(ks))(gs)
    per = sharding.over_population(per_individual, mesh, (True, False, False))(genomes, keys, fparams)
    # M evaluations averaged (Eq 3.5, 4.7); a NaN in any evaluation stays NaN
    return jax.tree.map(lambda x: x.mean(axis=1), per)

  def generation(sstate, key, params: Params):
    k_ask, k_eval, k_tell = jax.random.split(key, 3)
    genomes, sstate = strategy.ask(k_ask, sstate, params.strategy)
    terms = evaluate(genomes, k_eval, params.fitness[index])
    sstate, smetrics = strategy.tell(k_tell, genomes, terms['total'], sstate, params.strategy)
    return sstate, dict(strategy=smetrics, terms=_term_stats(terms))

  def init(key, params: Params):
    def one(k, sparams):
      k_ctrl, k_init = jax.random.split(jax.random.fold_in(k, 10_000 + index))
      mean = ctrl.flatten(ctrl.init(k_ctrl))
      return strategy.init(k_init, sparams, mean)
    return jax.vmap(one, in_axes=(0, _trial_axis(params)))(trial_keys(key, config.trials),
                                                           params.strategy)

  def generation_key(key, trial, g):
    return jax.random.fold_in(jax.random.fold_in(jax.random.fold_in(key, trial), index), g)

  def run(sstate, g0, length: int, key, params: Params):
    def body(sstate, g):
      gkeys = jax.vmap(lambda t: generation_key(key, t, g))(jp.arange(config.trials))
      sstate, metrics = jax.vmap(generation, in_axes=(0, 0, _trial_axis(params)))(sstate, gkeys, params)
      jax.debug.callback(_progress, g, metrics['strategy']['best'], metrics['strategy']['mean'])
      return sstate, metrics

    return jax.lax.scan(body, sstate, g0 + jp.arange(length))

  return StageProgram(stage, env, sense, ctrl, strategy, rollout, evaluate, generation,
                      generation_key, init, run)


def _trial_axis(params: Params):
  return 0 if params.per_trial else None


def _term_stats(terms: dict) -> dict:
  """Per term over the population: max, mean, std of finite values, and the best's value."""
  total = terms['total']
  best = jp.argmax(jp.where(jp.isfinite(total), total, -jp.inf))
  out = {}
  for name, v in terms.items():
    s = finite_stats(v)
    out[name] = dict(max=s['max'], mean=s['mean'], std=s['std'], best=v[best])
  return out


_PROGRESS: Dict[str, Any] = {}
_PROGRAMS: Dict[Any, Any] = {}
"""(config without seed/chunk/params, stage) -> (StageProgram, {'init', 'run': jitted;
(length, per_trial): compiled run}).  A program is a pure function of its config, and the
strategy and fitness params are arguments of it, so evolve() calls in one process (resume,
notebooks, runs of other params) reuse it instead of compiling again."""


def _program_key(config: EvolveConfig) -> EvolveConfig:
  plain = dataclasses.replace(config, seed=0, chunk=1, name='', sweep=())
  return _with_params(plain, type(config.strategy_params)(),
                      [type(s.fitness_params)() for s in config.stages])


def _program(config: EvolveConfig, s: int):
  key = (_program_key(config), s)
  if key not in _PROGRAMS:
    prog = make_stage(config, s)
    _PROGRAMS[key] = (prog, {'init': jax.jit(prog.init), 'run': jax.jit(prog.run, static_argnums=2)})
  return _PROGRAMS[key]


def _progress(g, best, mean):
  """Host callback of every generation: moves the progress bar (no-op without one)."""
  bar = _PROGRESS.get('bar')
  if bar is None:
    return
  bar.update(1)
  best, mean = np.asarray(best), np.asarray(mean)
  elapsed = max(time.perf_counter() - _PROGRESS['t0'], 1e-9)
  _PROGRESS['done'] = _PROGRESS.get('done', 0) + 1
  bar.set_postfix_str(f'gen {int(g)}  best {np.nanmax(best):.4g}  mean {np.nanmean(mean):.4g}  '
                      f'{60.0 * _PROGRESS["done"] / elapsed:.1f} gen/min', refresh=False)


# ----------------------------------------------------------------------------- host driver
@dataclasses.dataclass
class EvolveResult:
  run_dir: Optional[pathlib.Path]
  states: list           # final strategy state per stage (trial-stacked)
  metrics: list          # per stage: metrics pytree with leading (generations, trials)
  wall_s: float
  generation_s: float    # mean wall time per generation after compilation


def sweep_label(point: dict) -> str:
  """``'key=value key2=value2'``: a sweep point as metrics.csv's ``sweep`` column holds it."""
  return ' '.join(f'{k}={v}' for k, v in point.items())


def _flatten_metrics(metrics, stage: int, g0: int, offset: int, labels: Sequence[str] = ()) -> list:
  """CSV rows (one per generation and trial) from a chunk's metrics pytree; ``labels``: each
  trial's sweep point (a ``sweep`` column), if the run has a sweep."""
  m = jax.tree.map(np.asarray, metrics)
  length, trials = np.asarray(m['strategy']['best']).shape
  rows = []
  for i in range(length):
    for t in range(trials):
      row = dict(stage=stage, generation=offset + g0 + i, stage_generation=g0 + i, trial=t)
      if labels:
        row['sweep'] = labels[t]
      for k, v in m['strategy'].items():
        row[k] = float(v[i, t])
      for term, stats in m['terms'].items():
        for s, v in stats.items():
          row[f'{term}_{s}'] = float(v[i, t])
      rows.append(row)
  return rows


def evolve(config: EvolveConfig, run_dir: Optional[os.PathLike] = None, params: Optional[Params] = None,
           resume: bool = False, progress: bool = True, init_state=None,
           stop_after: Optional[int] = None, time_limit_s: Optional[float] = None) -> EvolveResult:
  """Runs every stage in chunks; writes the run directory if given (see module docstring).

  ``stop_after``: return after that many generations (counted in whole chunks) of this
  call, leaving a checkpoint to ``resume`` from; ``time_limit_s``: the same once this call
  has run that long (checked after each chunk, so at least one chunk runs), for
  time-limited jobs.

  ``init_state``: a trial-stacked strategy state to start the first stage from (e.g. the
  final population of an earlier run, ``load_population``), instead of a fresh one.
  """
  params = trial_params(config) if params is None else params
  if config.sweep and not params.per_trial:
    raise ValueError('evolve: config.sweep is set but params are shared by all trials; pass '
                     'params=None or evolve.trial_params(config)')
  if not params.per_trial:  # one compiled program for shared and swept params
    params = _broadcast(params, config.trials)
  labels = [sweep_label(trial_point(config, t)) for t in range(config.trials)] if config.sweep else []
  key = jax.random.key(config.seed)
  run_dir = None if run_dir is None else pathlib.Path(run_dir)
  offsets = np.cumsum([0] + [s.generations for s in config.stages])
  start_stage, start_gen, state = 0, 0, None
  if run_dir is not None:
    run_dir.mkdir(parents=True, exist_ok=True)
    runio.check_resume(run_dir, runio.as_json(config.facts()), resume)
  if resume:
    meta = runio.checkpoint_meta(run_dir)
    start_stage, start_gen = meta['stage'], meta['generation']
    template = jax.eval_shape(_program(config, start_stage)[0].init, key, params)
    state = runio.load_tree(run_dir / 'checkpoint.msgpack', template)
    runio.truncate_csv(run_dir / 'metrics.csv', 'generation', int(offsets[start_stage] + start_gen))

  bar = None
  if progress:
    from tqdm.auto import tqdm
    bar = tqdm(total=int(offsets[-1]), initial=int(offsets[start_stage] + start_gen),
               desc=config.name, unit='gen', dynamic_ncols=True)
  _PROGRESS.update(bar=bar, t0=time.perf_counter(), done=0)
  t_start = time.perf_counter()
  run_times, all_metrics, states = [], [], []
  done, reached = 0, int(offsets[start_stage] + start_gen)
  try:
    for s in range(start_stage, len(config.stages)):
      prog, compiled_cache = _program(config, s)
      g = start_gen if s == start_stage else 0
      if state is None:
        state = init_state if init_state is not None else compiled_cache['init'](key, params)
      elif s > 0 and g == 0:  # a new stage: its fitness is not comparable with the last one's
        state = strategies.forget_best(state)
      run = compiled_cache['run']
      stage_metrics = []
      while g < prog.stage.generations:
        if stop_after is not None and done >= stop_after:
          break
        if time_limit_s is not None and done > 0 and time.perf_counter() - t_start > time_limit_s:
          break
        length = min(config.chunk, prog.stage.generations - g)
        ckey = (length, params.per_trial)
        if ckey not in compiled_cache:
          t0 = time.perf_counter()
          compiled_cache[ckey] = run.lower(state, jp.int32(g), length, key, params).compile()
          _PROGRESS['t0'] += time.perf_counter() - t0  # generations per minute exclude compiling
        compiled = compiled_cache[ckey]
        t0 = time.perf_counter()
        state, metrics = compiled(state, jp.int32(g), key, params)
        jax.block_until_ready(state)
        run_times.append((time.perf_counter() - t0) / length)
        stage_metrics.append(jax.tree.map(np.asarray, metrics))
        if run_dir is not None:
          runio.append_csv(run_dir / 'metrics.csv', _flatten_metrics(metrics, s, g, int(offsets[s]), labels))
          runio.save_checkpoint(run_dir, state, stage=s, generation=g + length)
          _save_best(run_dir, state)
        g += length
        done += length
        reached = int(offsets[s]) + g
      all_metrics.append(jax.tree.map(lambda *x: np.concatenate(x), *stage_metrics) if stage_metrics else None)
      states.append(state)
      if g < prog.stage.generations:
        break  # stopped by stop_after
      if run_dir is not None and s + 1 < len(config.stages):
        runio.save_checkpoint(run_dir, state, stage=s + 1, generation=0)
  finally:
    if bar is not None:
      bar.close()
    _PROGRESS.clear()
  wall = time.perf_counter() - t_start
  result = EvolveResult(run_dir, states, all_metrics, wall, float(np.mean(run_times)) if run_times else math.nan)
  if run_dir is not None:
    plot_fitness(run_dir / 'metrics.csv', run_dir / 'fitness.png', title=config.name)
    summary = dict(name=config.name, wall_s=wall, generation_s=result.generation_s,
                   generations=int(offsets[-1]), generations_done=reached, trials=config.trials,
                   environment=runio.environment(prog.env.impl))
    runio.atomic_write(run_dir / 'summary.json', json.dumps(summary, indent=2))
  return result


class Replay:
  """One recorded evaluation of a genome in a stage, compiled once per object: call it with
  ``(genome, key)`` for ``(qpos (T+1, nq), leds (T+1, N, 2), terms, flags)``, for pictures
  and videos of an evolved behaviour (batch 1, the stage's scene, sensors and fitness).
  A config with a sweep must be narrowed to the genome's trial first (:func:`trial_config`)."""

  def __init__(self, config: EvolveConfig, stage: int = -1, steps: Optional[int] = None):
    if config.sweep:
      raise ValueError('replay: config.sweep is set; pass trial_config(config, trial) for the '
                       "genome's trial, whose fitness params it was evolved with")
    s = stage % len(config.stages)
    stg = config.stages[s]
    _, self.env, sense, ctrl, fit = _stage_parts(config, s, batch=1)
    self.steps = stg.steps if steps is None else steps
    if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 1:
      raise ValueError(f'replay steps={self.steps!r}; must be an int >= 1')

    def run(genome, key):
      state, acc, (qpos, leds) = episode(self.env, sense, ctrl, fit, self.steps, genome, key,
                                         stg.fitness_params, record=True)
      return qpos, leds, fit.finalize(acc, stg.fitness_params), state.flags

    self._run = jax.jit(run)

  def __call__(self, genome, key):
    qpos, leds, terms, flags = self._run(jp.asarray(genome), key)
    return np.asarray(qpos), np.asarray(leds), {k: float(v) for k, v in terms.items()}, int(flags)


def replay(config: EvolveConfig, genome, key, stage: int = -1, steps: Optional[int] = None):
  """``Replay(config, stage, steps)(genome, key)``: one recorded evaluation (compiles each
  call; keep a :class:`Replay` to replay several genomes)."""
  return Replay(config, stage, steps)(genome, key)


def _save_best(run_dir: pathlib.Path, state):
  np.save(run_dir / 'best_genomes.npy', np.asarray(state.best_genome))
  np.save(run_dir / 'best_fitness.npy', np.asarray(state.best_fitness))


def load_population(run_dir: os.PathLike, config: EvolveConfig):
  """The final strategy state of an earlier run (its checkpoint), to seed a new one.

  The earlier run must have the same genome size and strategy; a 1-trial population is
  broadcast to ``config.trials`` trials."""
  run_dir = pathlib.Path(run_dir)
  tmpl = jax.eval_shape(_program(config, 0)[0].init, jax.random.key(0), default_params(config))
  trials = json.loads((run_dir / 'config.json').read_text())['trials']
  tmpl = jax.tree.map(lambda s: jax.ShapeDtypeStruct((trials,) + s.shape[1:], s.dtype), tmpl)
  state = runio.load_tree(run_dir / 'checkpoint.msgpack', tmpl)
  if trials != config.trials:
    if trials != 1:
      raise ValueError(f'init from {run_dir}: it has {trials} trials, this run {config.trials}; '
                       'use the same number or a 1-trial run')
    state = jax.tree.map(lambda x: jp.repeat(x, config.trials, axis=0), state)
  return strategies.forget_best(state)


def final_population(run_dir: os.PathLike, config: EvolveConfig) -> np.ndarray:
  """(trials, population, dim) genomes of an earlier run's final population: what its
  checkpoint's next ``ask`` hands out (the ES's θ^(i), the GA's population), e.g. to re-test
  every individual on fresh placements.  ``config`` is the run's preset with its overrides;
  trials and population are taken from the run's config.json."""
  run_dir = pathlib.Path(run_dir)
  saved = json.loads((run_dir / 'config.json').read_text())
  if saved.get('strategy') != config.strategy:
    raise ValueError(f"{run_dir} was evolved with strategy {saved.get('strategy')!r}; this "
                     f'configuration has {config.strategy!r}')
  sizes = ('trials', 'population', 'parents', 'tournament', 'elite')
  config = dataclasses.replace(config, **{k: saved[k] for k in sizes if k in saved})
  state = load_population(run_dir, config)
  ask = _program(config, 0)[0].strategy.ask  # it needs neither key nor params
  return np.asarray(jax.vmap(lambda st: ask(None, st, None)[0])(state))


def _torso_mat(qpos: np.ndarray, root: int) -> np.ndarray:
  """(T, 3, 3) rotation matrices of the free joint's quaternion whose qpos starts at ``root``."""
  w, x, y, z = np.moveaxis(np.asarray(qpos)[:, root + 3: root + 7], -1, 0)
  return np.stack([  # the rotation matrix of a unit quaternion, rows
      np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
      np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
      np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def torso_roll_pitch(qpos: np.ndarray, root: int = 0) -> np.ndarray:
  """(T, 2) roll and pitch (degrees) of a robot's torso in a recorded qpos (T, nq), as the
  sensors define them (:func:`sensors.roll_pitch_of`: roll about the robot's front axis,
  pitch nose up), from the quaternion of the free joint whose qpos starts at ``root``
  (``scene.index.root_qpos[r]`` for robot r; 0 for the first robot of the flat and corridor
  scenes)."""
  return np.degrees(np.asarray(sensors.roll_pitch_of(_torso_mat(qpos, root))))


def torso_heading(qpos: np.ndarray, root: int = 0) -> np.ndarray:
  """(T,) heading (degrees, 0 = +x, counter-clockwise) of a robot's front in a recorded qpos,
  as the compass sensor defines it; ``root`` as :func:`torso_roll_pitch`."""
  return np.degrees(np.asarray(robot.heading_of(_torso_mat(qpos, root))))


def torso_stats(qpos: np.ndarray, root: int = 0, skip: int = 0) -> dict:
  """Path end and torso steadiness of a recorded replay (the robot whose free joint's qpos
  starts at ``root``), from step ``skip`` on: end x, y (m), roll and pitch SD, peak tilt
  hypot(roll, pitch) and mean |roll| + |pitch| (degrees)."""
  rp = torso_roll_pitch(qpos, root)[skip:]
  q = np.asarray(qpos)
  return dict(x_end=float(q[-1, root]), y_end=float(q[-1, root + 1]),
              roll_sd_deg=float(rp[:, 0].std()), pitch_sd_deg=float(rp[:, 1].std()),
              max_tilt_deg=float(np.max(np.hypot(rp[:, 0], rp[:, 1]))),
              mean_abs_tilt_deg=float(np.mean(np.abs(rp).sum(-1))))


def tripod_genome(config: EvolveConfig, stage: int = 0, *, freq: float = 2.0,
                  swing: float = 0.55, lift: float = 0.3, steer: float = 0.0,
                  leds: bool = False) -> np.ndarray:
  """The hand-set Elman tripod (:func:`controllers.elman_tripod_genome`) for a config's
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
    raise ValueError(f'tripod_genome: SensorConfig.layout={stg.sensors.layout!r} lacks one of '
                     f'the parts {sorted(need)}; allowed: {allowed}')
  bot = stg.scene.robot  # the joint ranges and servo speed the scene builds the robot with
  gait = controllers.OscillatorConfig(freq=freq, swing=swing, lift=lift,
                                      max_joint_speed=bot.max_joint_speed, dt=physics.CONTROL_DT)
  plain = steer == 0.0 and not leds
  return controllers.elman_tripod_genome(
      ctrl.config, gait, bot.ranges.astype(np.float32),  # float32 as the scene index holds them
      latch_input=parts['compass'][0] + 1 if plain else sensors.ir_input(stg.sensors.layout),
      joint_angle_offset=parts['joint_angle'][0], leds=leds,
      steer_input=None if steer == 0.0 else parts['compass'][0], steer=steer)


def population_from_genomes(config: EvolveConfig, genomes, params: Optional[Params] = None):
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
    raise ValueError(f'init genomes have shape {np.shape(genomes)}; expected ({dim},) '
                     f'or (trials, {dim}) for this controller')
  if not np.isfinite(g).all():
    raise ValueError('init genomes contain non-finite weights')
  if g.shape[0] == 1:
    g = np.repeat(g, config.trials, axis=0)
  elif g.shape[0] != config.trials:
    raise ValueError(f'init genomes: {g.shape[0]} rows for {config.trials} trials; give one row or '
                     f'one per trial')
  strategy = _program(config, 0)[0].strategy
  keys = trial_keys(jax.random.key(config.seed), config.trials)
  init = lambda k, m, sp: strategy.init(jax.random.fold_in(k, 20_000), sp, m)
  return jax.jit(jax.vmap(init, in_axes=(0, 0, _trial_axis(params))))(keys, jp.asarray(g), params.strategy)


def plot_fitness(csv_path: pathlib.Path, png_path: pathlib.Path, title: str = '') -> None:
  """Best and mean fitness per generation, mean ± sd over trials, one panel per term group."""
  # fitness_2 gets its own panel where it is ever > 0
  follow = any(float(r.get(c) or 0) > 0 for r in runio.read_csv(pathlib.Path(csv_path))
               for c in ('fitness_2_max', 'fitness_2_best', 'fitness_2_mean'))

  def panels(cols):
    return [('total fitness', ['best', 'mean']), ('x of the best (m)', ['x_final_best']),
            ('fitness_1 of the best', [c for c in ('fitness_1_best',) if c in cols]),
            ('fitness_2 (robot-steps following)',
             [c for c in ('fitness_2_best', 'fitness_2_mean') if follow and c in cols]),
            ('δ of the best', [c for c in cols if c.startswith('delta') and c.endswith('_best')]),
            ('χ3 (tilt sum, Eq A.2) of the best', [c for c in ('chi3_best',) if c in cols])]
  def short(label):  # 'fitness.delta.posture.c5=1e-4' -> 'c5=1e-4'
    return ' '.join(p.split('=')[0].split('.')[-1] + '=' + p.split('=', 1)[1] for p in label.split(' '))
  runio.plot_curves(csv_path, png_path, 'generation', 'trial', panels, 'generation', title,
                    group_col='sweep', group_label=short)
