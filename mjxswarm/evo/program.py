"""The jitted program of one stage of an evolution: trials × λ individuals × M evaluations ×
robots in one ``vmap``, generations in ``lax.scan`` chunks (thesis Ch3 §3.2, Ch4 §4.2, Ch5 §5.2).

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

:class:`Replay` records one evaluation of a genome (for pictures and videos).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict, NamedTuple, Optional, Tuple

import jax
import jax.numpy as jp
import numpy as np
from jax.typing import ArrayLike

from mjxswarm.config import check_int
from mjxswarm import sharding
from mjxswarm.evo import controllers, fitness as fitness_lib, strategies
from mjxswarm.evo.configs import EvolveConfig, Params, Stage
from mjxswarm.measures import stepinfo
from mjxswarm.measures.stats import finite_stats
from mjxswarm.sim import physics, scene as scene_lib, sensors


class StageProgram(NamedTuple):
  stage: Stage
  env: physics.Env
  sensors: sensors.Sensors
  controller: controllers.Controller
  strategy: strategies.Strategy
  rollout: Callable  # (genome, key, fitness_params[, switches]) -> terms
  evaluate: Callable  # (genomes (λ, n), key, fitness_params[, switches]) -> terms (λ,)
  generation: Callable  # one trial: (state, key, params) -> (state, metrics)
  generation_key: Callable  # (root key, trial, generation) -> that generation's key
  init: Callable  # (key, params) -> trial-stacked strategy state
  run: Callable  # (state, g0, length, key, params) -> (state, metrics (length, trials))


def episode(
  env: physics.Env,
  sense: sensors.Sensors,
  ctrl: controllers.Controller,
  fit: fitness_lib.Fitness,
  steps: int,
  genome: jax.Array,
  key: jax.Array,
  fparams: Any,
  record: bool = False,
  switches: Optional[dict] = None,
) -> Tuple[physics.EnvState, Any, Optional[Tuple[jax.Array, jax.Array]]]:
  """One evaluation of ``genome``: reset, then ``steps`` × (controller -> physics -> sensors
  -> fitness update) in a ``lax.scan``.  Returns (final EnvState, fitness accumulator,
  (qpos (steps + 1, nq), leds (steps + 1, N, 2)) from the reset on if ``record`` else None).
  ``switches``: traced values of the controller's switches (``Params.controller``; None: its
  config's)."""
  n = env.robots
  cparams = ctrl.unflatten(genome)
  state = env.reset(key)
  obs, parts = sense.observe(state)
  acc = fit.init(n, reference=stepinfo.step_info(env, state, parts))

  def body(carry, t):
    state, ccarry, acc, obs = carry
    if switches is not None and ctrl.switches:
      action, ccarry = ctrl.apply(cparams, ccarry, obs, t, switches=switches)
    else:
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


GENOME_COPIES = 4
"""float32 genome-sized arrays per individual in a generation (the ES's θ and σ, the
offspring and their noise) in :func:`stage_parts`'s memory estimate."""


def trial_keys(key: jax.Array, trials: int) -> jax.Array:
  return jax.vmap(lambda i: jax.random.fold_in(key, i))(jp.arange(trials))


def stage_parts(
  config: EvolveConfig, index: int, batch: int
) -> Tuple[scene_lib.Scene, physics.Env, sensors.Sensors, controllers.Controller, fitness_lib.Fitness]:
  """(scene, env, sensors, controller, fitness) of stage ``index`` for ``batch`` scenes.
  Refuses, before the env is built, a batch whose estimated memory
  (:func:`physics.check_batch_memory`) exceeds the devices'."""
  stage = config.stages[index]
  sc = scene_lib.build_scene(stage.scene)
  if batch > 1:  # before Env: Warp's contact buffers grow with the batch
    _check_memory(config, index, sc, batch)
  env = physics.Env(sc, dataclasses.replace(stage.physics, batch=batch))
  return sc, env, sensors.Sensors(sc, stage.sensors), config.make_controller(), fitness_lib.FITNESSES[stage.fitness]()


def _check_memory(config: EvolveConfig, index: int, sc: scene_lib.Scene, batch: int) -> None:
  stage = config.stages[index]
  dim = config.make_controller().genome_size
  physics.check_batch_memory(
    sc,
    stage.physics,
    batch,
    f'EvolveConfig: stage {index} ({stage.name}) batches trials {config.trials} × population '
    f'{config.population} × evaluations {stage.evaluations}',
    'reduce EvolveConfig.population, Stage.evaluations or EvolveConfig.trials, or shard over more '
    'devices (EvolveConfig.devices)',
    devices=config.devices,
    extra_bytes=GENOME_COPIES * 4 * config.trials * config.population * dim,
  )


def check_stages(config: EvolveConfig) -> None:
  """What :func:`make_stage` refuses, for every stage, without building an env: more devices
  than JAX sees, a batch whose estimated memory exceeds theirs (ValueError naming the fields)."""
  sharding.mesh(config.devices, 'EvolveConfig.devices')
  for i, stage in enumerate(config.stages):
    batch = config.trials * config.population * stage.evaluations
    if batch > 1:
      _check_memory(config, i, scene_lib.build_scene(stage.scene), batch)


def make_stage(config: EvolveConfig, index: int, on_generation: Optional[Callable] = None) -> StageProgram:
  """The pure functions of stage ``index`` (builds its scene and env; nothing is compiled).
  ``on_generation(g, best (trials,), mean (trials,))``: a host callback after every
  generation of ``run`` (a progress bar; None: none, no host round trip)."""
  stage = config.stages[index]
  mesh = sharding.mesh(config.devices, 'EvolveConfig.devices')  # first: it needs no scene
  sc, env, sense, ctrl, fit = stage_parts(config, index, config.trials * config.population * stage.evaluations)
  strategy = config.make_strategy()

  def rollout(genome, key, fparams, switches=None) -> dict:
    """One evaluation: reset, T control steps, fitness terms (scalars)."""
    state, acc, _ = episode(env, sense, ctrl, fit, stage.steps, genome, key, fparams, switches=switches)
    terms = fit.finalize(acc, fparams)
    terms = {k: jp.asarray(v, jp.float32) for k, v in terms.items()}
    terms['x_final'] = state.data.xpos[sc.index.torso_body][:, 0].mean()
    terms['physics_ok'] = physics.ok(state).astype(jp.float32)
    good = physics.ok(state) & (terms.get('valid', 1.0) > 0)
    terms['total'] = jp.where(good, terms['total'], jp.nan)
    return terms

  def evaluate_trials(genomes, keys, fparams, switches, per_trial: bool) -> dict:
    """Every trial's λ genomes (trials, λ, n) × M evaluations with the trial's M reset keys
    (``split(keys[t], M)``, shared by its individuals), in one flat vmap over (trial,
    individual, evaluation) (:func:`sharding.vmap_product`).  ``per_trial``: ``fparams``
    and ``switches`` have a leading trial axis.  Returns the terms averaged over M, (trials, λ)."""
    ekeys = jax.vmap(lambda k: jax.random.split(k, stage.evaluations))(keys)  # (trials, M)

    def one(t, j, e, genomes, ekeys, fparams, switches):
      fp, sw = jax.tree.map(lambda x: x[t], (fparams, switches)) if per_trial else (fparams, switches)
      return rollout(genomes[t, j], ekeys[t, e], fp, sw)

    grid = genomes.shape[:2] + (stage.evaluations,)
    per = sharding.vmap_product(one, grid, (genomes, ekeys, fparams, switches), mesh)
    # M evaluations averaged (Eq 3.5, 4.7); a NaN in any evaluation stays NaN
    return jax.tree.map(lambda x: x.mean(axis=2), per)

  def evaluate(genomes, key, fparams, switches=None) -> dict:
    """One trial's λ genomes (λ, n), M evaluations each: terms (λ,)."""
    return jax.tree.map(lambda x: x[0], evaluate_trials(genomes[None], key[None], fparams, switches, False))

  def generation(sstate, key, params: Params):
    """One trial's generation (ask, evaluate, tell); ``run`` does all trials' at once."""
    if params.per_trial:
      raise ValueError('generation: one trial takes shared params (configs.default_params), not per-trial ones')
    out = generations(jax.tree.map(lambda x: x[None], sstate), key[None], params)
    return jax.tree.map(lambda x: x[0], out)

  def generations(sstate, keys, params: Params):
    """Every trial's generation: the strategy vmapped over trials, the rollouts in one flat
    vmap (:func:`evaluate_trials`)."""
    tax = trial_axis(params)
    k = jax.vmap(lambda kk: jax.random.split(kk, 3))(keys)
    genomes, sstate = jax.vmap(strategy.ask, in_axes=(0, 0, tax))(k[:, 0], sstate, params.strategy)
    terms = evaluate_trials(genomes, k[:, 1], params.fitness[index], params.controller, params.per_trial)
    sstate, smetrics = jax.vmap(strategy.tell, in_axes=(0, 0, 0, 0, tax))(
      k[:, 2], genomes, terms['total'], sstate, params.strategy
    )
    return sstate, dict(strategy=smetrics, terms=jax.vmap(_term_stats)(terms))

  def init(key, params: Params):
    def one(k, sparams):
      k_ctrl, k_init = jax.random.split(jax.random.fold_in(k, 10_000 + index))
      mean = ctrl.flatten(ctrl.init(k_ctrl))
      return strategy.init(k_init, sparams, mean)

    return jax.vmap(one, in_axes=(0, trial_axis(params)))(trial_keys(key, config.trials), params.strategy)

  def generation_key(key, trial, g):
    return jax.random.fold_in(jax.random.fold_in(jax.random.fold_in(key, trial), index), g)

  def run(sstate, g0, length: int, key, params: Params):
    def body(sstate, g):
      gkeys = jax.vmap(lambda t: generation_key(key, t, g))(jp.arange(config.trials))
      sstate, metrics = generations(sstate, gkeys, params)
      if on_generation is not None:
        jax.debug.callback(on_generation, g, metrics['strategy']['best'], metrics['strategy']['mean'])
      return sstate, metrics

    return jax.lax.scan(body, sstate, g0 + jp.arange(length))

  return StageProgram(stage, env, sense, ctrl, strategy, rollout, evaluate, generation, generation_key, init, run)


def trial_axis(params: Params) -> Optional[int]:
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


class Replay:
  """One recorded evaluation of a genome in a stage, compiled once per object: call it with
  ``(genome, key)`` for ``(qpos (T+1, nq), leds (T+1, N, 2), terms, flags)``, for pictures
  and videos of an evolved behaviour (batch 1, the stage's scene, sensors and fitness).
  A config with a sweep must be narrowed to the genome's trial first (:func:`trial_config`)."""

  def __init__(self, config: EvolveConfig, stage: int = -1, steps: Optional[int] = None):
    if config.sweep:
      raise ValueError(
        'replay: config.sweep is set; pass trial_config(config, trial) for the '
        "genome's trial, whose fitness params it was evolved with"
      )
    s = stage % len(config.stages)
    stg = config.stages[s]
    _, self.env, sense, ctrl, fit = stage_parts(config, s, batch=1)
    self.steps = stg.steps if steps is None else steps
    check_int('Replay', 'steps', self.steps)

    def run(genome, key):
      state, acc, (qpos, leds) = episode(
        self.env, sense, ctrl, fit, self.steps, genome, key, stg.fitness_params, record=True
      )
      return qpos, leds, fit.finalize(acc, stg.fitness_params), state.flags

    self._run = jax.jit(run)

  def __call__(self, genome: ArrayLike, key: jax.Array) -> Tuple[np.ndarray, np.ndarray, Dict[str, float], int]:
    qpos, leds, terms, flags = self._run(jp.asarray(genome), key)
    return np.asarray(qpos), np.asarray(leds), {k: float(v) for k, v in terms.items()}, int(flags)


def replay(
  config: EvolveConfig, genome: ArrayLike, key: jax.Array, stage: int = -1, steps: Optional[int] = None
) -> Tuple[np.ndarray, np.ndarray, Dict[str, float], int]:
  """``Replay(config, stage, steps)(genome, key)``: one recorded evaluation (compiles each
  call; keep a :class:`Replay` to replay several genomes)."""
  return Replay(config, stage, steps)(genome, key)
