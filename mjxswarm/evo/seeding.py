"""Starting an evolution from genomes instead of a random population: an earlier run's final
population (:func:`load_population`, :func:`final_population`), saved genomes
(:func:`population_from_genomes`), or a hand-set Elman tripod (:func:`tripod_genome`, ours:
a seed inside the thesis's genome space, a labelled extra next to the faithful runs)."""
from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from typing import Optional

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm import runio
from mjxswarm.evo import controllers, strategies
from mjxswarm.evo.configs import EvolveConfig, Params, default_params, trial_params
from mjxswarm.evo.program import make_stage, trial_axis, trial_keys
from mjxswarm.sim import physics, sensors

def load_population(run_dir: os.PathLike, config: EvolveConfig):
  """The final strategy state of an earlier run (its checkpoint), to seed a new one.

  The earlier run must have the same genome size and strategy; a 1-trial population is
  broadcast to ``config.trials`` trials."""
  run_dir = pathlib.Path(run_dir)
  tmpl = jax.eval_shape(make_stage(config, 0).init, jax.random.key(0), default_params(config))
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
  ask = config.make_strategy().ask  # it needs neither key nor params
  return np.asarray(jax.vmap(lambda st: ask(None, st, None)[0])(state))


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
  strategy = config.make_strategy()
  keys = trial_keys(jax.random.key(config.seed), config.trials)
  init = lambda k, m, sp: strategy.init(jax.random.fold_in(k, 20_000), sp, m)
  return jax.jit(jax.vmap(init, in_axes=(0, 0, trial_axis(params))))(keys, jp.asarray(g), params.strategy)
