"""The host driver of an evolution (CLI ``mjxswarm evolve``): :class:`Evolver` holds the
compiled programs of one config's shape (:mod:`mjxswarm.evo.program`) and runs every stage in
chunks through the one chunk loop (:class:`mjxswarm.runio.Runner`: progress bar, time limit,
metrics.csv, atomic checkpoints, exact ``resume``), then writes the best genomes, the
fitness-curve PNG and summary.json.  :func:`evolve` is ``Evolver(config).run(...)``.

Run directory: ``config.json`` (the config's facts; a resume must match them, except for the
generation budget, which a resume may extend, or end at the generation reached),
``metrics.csv`` (one row per generation and trial: the strategy's metrics and every fitness
term's max/mean/std/best), ``checkpoint.msgpack`` + ``checkpoint.json`` (the strategy state
after the last whole chunk), ``best_genomes.npy`` / ``best_fitness.npy`` (best so far per
trial), ``fitness.png``, ``summary.json``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import sys
import time
from typing import Optional, Sequence, Tuple, Union

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm import runio
from mjxswarm.evo import strategies
from mjxswarm.evo.configs import (
  EvolveConfig,
  Params,
  broadcast_params,
  sweep_label,
  trial_params,
  trial_point,
  with_params,
)
from mjxswarm.evo.program import StageProgram, check_stages, make_stage


def program_key(config: EvolveConfig) -> EvolveConfig:
  """What fixes the compiled programs of a config: everything but the seed, chunk, name, sweep,
  the stages' generation counts (host-side loop bounds) and the values of the strategy and
  fitness params and of the controller's switches (those are arguments of the program)."""
  stages = tuple(dataclasses.replace(s, generations=1) for s in config.stages)
  plain = dataclasses.replace(config, seed=0, chunk=1, name='', sweep=(), stages=stages)
  off = {name: 0.0 for name in config.make_controller().switches}  # arguments of the program too
  return with_params(plain, type(config.strategy_params)(), [type(s.fitness_params)() for s in config.stages], off)


@dataclasses.dataclass
class EvolveResult:
  run_dir: Optional[pathlib.Path]
  states: list  # final strategy state per stage (trial-stacked)
  metrics: list  # per stage: metrics pytree with leading (generations, trials)
  wall_s: float
  generation_s: float  # mean wall time per generation after compilation and first runs
  compile_s: list = dataclasses.field(default_factory=list)  # seconds of each stage program compiled by this call
  warmup_s: float = math.nan  # the first runs' time above generation_s (MuJoCo Warp builds its kernels then)


class Evolver:
  """The compiled programs of one config's shape (:func:`program_key`), built on first use and
  kept for the object's lifetime: runs of that config, or of any config with the same key
  (other seeds, chunk sizes, generation counts, sweeps, strategy or fitness values), reuse them.
  A config whose stages need more devices or memory than there are is refused at construction
  (:func:`program.check_stages`).

      ev = Evolver(config)
      a = ev.run(config, 'runs/a')
      b = ev.run(dataclasses.replace(config, seed=1))      # no recompilation

  ``live_progress``: the programs call back to the host after every generation, so that the
  progress bar moves inside a chunk.  With ``False`` they hold no host callback and the bar
  moves once per chunk; only such programs can be kept in JAX's persistent compilation cache
  (``runio.enable_compile_cache``), which does not store programs with host callbacks.
  """

  def __init__(self, config: EvolveConfig, live_progress: bool = True):
    # devices and memory of every stage, before anything is shown or compiled; once: every
    # config this Evolver runs has its program key, so the same sizes and the same verdict
    check_stages(config)
    self.config = config
    self.live_progress = bool(live_progress)
    self.key = program_key(config)
    self._stages: dict = {}
    self._loop: Optional[runio.Runner] = None

  def stage(self, s: int) -> Tuple[StageProgram, dict]:
    """(StageProgram, cache) of stage ``s``: cache holds the jitted ``init``/``run`` and the
    compiled chunks by (length, per_trial)."""
    if s not in self._stages:
      prog = make_stage(self.config, s, on_generation=self._on_generation if self.live_progress else None)
      self._stages[s] = (prog, {'init': jax.jit(prog.init), 'run': jax.jit(prog.run, static_argnums=2)})
    return self._stages[s]

  def _on_generation(self, g, best, mean):
    """Host callback of every generation: moves the progress bar of the run in flight."""
    if self._loop is not None:
      best, mean = np.asarray(best), np.asarray(mean)
      self._loop.advance(1, _progress_text(int(g), best, mean))

  def _check(self, config: EvolveConfig):
    if program_key(config) != self.key:
      raise ValueError(
        f'Evolver: config {config.name!r} needs another program than this Evolver '
        f'holds ({self.config.name!r}): sizes, stages, controller or physics differ; '
        'use an Evolver of that config'
      )

  def run(
    self,
    config: Optional[EvolveConfig] = None,
    run_dir: Optional[os.PathLike] = None,
    params: Optional[Params] = None,
    resume: bool = False,
    progress: bool = True,
    init_state: Optional[Union[strategies.GAState, strategies.ESState]] = None,
    stop_after: Optional[int] = None,
    time_limit_s: Optional[float] = None,
  ) -> EvolveResult:
    """Runs every stage of ``config`` (default: the Evolver's) in chunks; writes the run
    directory if given (see the module docstring).

    ``stop_after``: return after that many generations (counted in whole chunks) of this
    call, leaving a checkpoint to ``resume`` from; ``time_limit_s``: the same before a chunk
    that would end past this many seconds of the call, judged by the last chunk's time scaled
    to this chunk's control steps per scene, plus the longest compilation so far when this
    chunk's program is still to compile (``Runner.more``; at least one chunk runs).
    ``init_state``: a trial-stacked strategy state to start the first stage from (e.g. the
    final population of an earlier run, ``seeding.load_population``), instead of a fresh one.
    """
    config = self.config if config is None else config
    self._check(config)
    params = trial_params(config) if params is None else params
    if config.sweep and not params.per_trial:
      raise ValueError(
        'evolve: config.sweep is set but params are shared by all trials; pass '
        'params=None or configs.trial_params(config)'
      )
    if not params.per_trial:  # one compiled program for shared and swept params
      params = broadcast_params(params, config.trials)
    labels = [sweep_label(trial_point(config, t)) for t in range(config.trials)] if config.sweep else []
    key = jax.random.key(config.seed)
    run_dir = None if run_dir is None else pathlib.Path(run_dir)
    offsets = np.cumsum([0] + [s.generations for s in config.stages])
    start_stage, start_gen, state = 0, 0, None
    if run_dir is not None:
      run_dir.mkdir(parents=True, exist_ok=True)
      facts = runio.as_json(config.facts())
      if resume:
        _accept_new_budget(run_dir, facts)
      runio.check_resume(run_dir, facts, resume)
    if resume:
      meta = runio.checkpoint_meta(run_dir)
      start_stage, start_gen = meta['stage'], meta['generation']
      template = jax.eval_shape(self.stage(start_stage)[0].init, key, params)
      state = runio.load_tree(run_dir / 'checkpoint.msgpack', template)
      runio.truncate_csv(run_dir / 'metrics.csv', 'generation', int(offsets[start_stage] + start_gen))

    all_metrics, states = [], []
    reached = int(offsets[start_stage] + start_gen)
    loop = runio.Runner(
      run_dir,
      total=int(offsets[-1]),
      initial=reached,
      desc=config.name,
      unit='gen',
      progress=progress,
      stop_after=stop_after,
      time_limit_s=time_limit_s,
      advanced_inside=self.live_progress,
    )
    self._loop = loop
    # the deadline's estimate of a chunk: the last chunk's time scaled by the control steps
    # per scene (generations x T x M; not by the robots per scene, whose cost on a GPU is
    # mostly latency, docs/benchmarks.md), plus a compilation where one is ahead
    last_work = 0
    try:
      for s in range(start_stage, len(config.stages)):
        prog, cache = self.stage(s)
        stage = config.stages[s]
        g = start_gen if s == start_stage else 0
        if state is None:
          state = init_state if init_state is not None else cache['init'](key, params)
        elif s > 0 and g == 0:  # a new stage: its fitness is not comparable with the last one's
          state = strategies.forget_best(state)
        stage_metrics = []
        while True:
          length = min(config.chunk, stage.generations - g)
          ckey = (length, params.per_trial)
          work = length * stage.steps * stage.evaluations
          fresh = ckey not in cache  # to compile now, so this chunk is its program's first run
          if g >= stage.generations or not loop.more(work / last_work if last_work else 1.0, fresh):
            break
          if fresh:
            with loop.compiling(
              f'the stage program (stage {s + 1} of {len(config.stages)}, chunks of {length} generations)'
            ):
              cache[ckey] = cache['run'].lower(state, jp.int32(g), length, key, params).compile()
          t0 = time.perf_counter()
          state, metrics = cache[ckey](state, jp.int32(g), key, params)
          jax.block_until_ready(state)
          metrics = jax.tree.map(np.asarray, metrics)
          stage_metrics.append(metrics)
          loop.record(
            length,
            time.perf_counter() - t0,
            _flatten_metrics(metrics, s, g, int(offsets[s]), labels),
            state,
            '' if self.live_progress else _chunk_postfix(metrics, g + length - 1),
            first=fresh,
            stage=s,
            generation=g + length,
          )
          if run_dir is not None:
            _save_best(run_dir, state)
          last_work = work
          g += length
          reached = int(offsets[s]) + g
        all_metrics.append(jax.tree.map(lambda *x: np.concatenate(x), *stage_metrics) if stage_metrics else None)
        states.append(state)
        if g < stage.generations:
          break  # stopped by stop_after or the time limit
        if run_dir is not None and s + 1 < len(config.stages):
          runio.save_checkpoint(run_dir, state, stage=s + 1, generation=0)
    finally:
      loop.close()
      self._loop = None
    generation_s, warmup_s = loop.steady()
    result = EvolveResult(run_dir, states, all_metrics, loop.wall_s, generation_s, list(loop.compile_times), warmup_s)
    if run_dir is not None:
      plot_fitness(run_dir / 'metrics.csv', run_dir / 'fitness.png', title=config.name)
      summary = dict(
        name=config.name,
        wall_s=result.wall_s,
        generation_s=result.generation_s,
        compile_s=[round(t, 2) for t in result.compile_s],
        warmup_s=None if math.isnan(result.warmup_s) else round(result.warmup_s, 2),
        generations=int(offsets[-1]),
        generations_done=reached,
        trials=config.trials,
        environment=runio.environment(self.stage(0)[0].env.impl),
      )
      last = run_dir / 'summary.json'
      if not loop.chunk_times and last.is_file():  # nothing ran: keep the last call's timings
        before = json.loads(last.read_text())
        summary.update(
          {k: before[k] for k in ('wall_s', 'generation_s', 'compile_s', 'warmup_s', 'environment') if k in before}
        )
      runio.atomic_write(last, json.dumps(summary, indent=2))
    return result


def _without_budget(facts: dict) -> dict:
  out = {k: v for k, v in facts.items() if k != 'generations'}
  if isinstance(out.get('stages'), list):
    out['stages'] = [{k: v for k, v in st.items() if k != 'generations'} for st in out['stages']]
  return out


def _accept_new_budget(run_dir: pathlib.Path, facts: dict) -> None:
  """A resume whose config differs from the run's config.json only in its generation budget
  (``--generations``: a run extended past, or ended at, its original length) rewrites
  config.json to the new budget, provided the stages already finished keep their lengths and
  the current one is not cut below the generation its checkpoint has reached.  Any other
  difference is left to ``runio.check_resume``, which refuses it.  A config.json that predates
  fields of ``facts`` is compared, and rewritten, without them: ``check_resume`` then names and
  adds them."""
  cfg, ckpt = run_dir / 'config.json', run_dir / 'checkpoint.json'
  if not (cfg.exists() and ckpt.exists()):
    return
  old = json.loads(cfg.read_text())
  known, _ = runio.without_added(old, facts)  # facts as far as the old config.json has fields
  if old == known or _without_budget(old) != _without_budget(known):
    return
  meta = runio.checkpoint_meta(run_dir)
  stage, gen = int(meta['stage']), int(meta['generation'])
  was = [int(st['generations']) for st in old['stages']]
  now = [int(st['generations']) for st in facts['stages']]
  for s in range(min(stage, len(now))):
    if was[s] != now[s]:
      raise ValueError(
        f'resume: stage {s + 1} ({old["stages"][s]["name"]}) has finished its {was[s]} generations; '
        f'its length cannot change (asked for {now[s]})'
      )
  if stage < len(now) and now[stage] < gen:
    raise ValueError(
      f'resume: generations {facts["generations"]} is below the {sum(was[:stage]) + gen} that '
      f'{run_dir} has reached; allowed: {sum(was[:stage]) + gen} or more'
    )
  runio.atomic_write(cfg, json.dumps(known, indent=2))
  print(
    f'resume: {run_dir} continues with {facts["generations"]} generations (was {old["generations"]})', file=sys.stderr
  )


def evolve(
  config: EvolveConfig,
  run_dir: Optional[os.PathLike] = None,
  params: Optional[Params] = None,
  resume: bool = False,
  progress: bool = True,
  init_state: Optional[Union[strategies.GAState, strategies.ESState]] = None,
  stop_after: Optional[int] = None,
  time_limit_s: Optional[float] = None,
  live_progress: Optional[bool] = None,
) -> EvolveResult:
  """``Evolver(config, live_progress).run(config, ...)``: one run (it compiles its programs;
  keep an :class:`Evolver` to run several configs of one shape without compiling again).
  ``live_progress`` defaults to ``progress``: without a bar the programs hold no host callback."""
  live = progress if live_progress is None else live_progress
  return Evolver(config, live).run(config, run_dir, params, resume, progress, init_state, stop_after, time_limit_s)


def _progress_text(g: int, best, mean) -> str:
  """The progress bar's text at generation ``g``: the best and mean fitness over the trials."""
  return f'gen {g}  best {np.nanmax(best):.4g}  mean {np.nanmean(mean):.4g}'


def _chunk_postfix(metrics, g: int) -> str:
  """The progress bar's text after a chunk whose last generation is ``g`` (the bar moves per
  chunk where the programs hold no per-generation host callback)."""
  return _progress_text(g, metrics['strategy']['best'][-1], metrics['strategy']['mean'][-1])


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


def _save_best(run_dir: pathlib.Path, state):
  runio.save_array(run_dir / 'best_genomes.npy', state.best_genome)
  runio.save_array(run_dir / 'best_fitness.npy', state.best_fitness)


def plot_fitness(csv_path: pathlib.Path, png_path: pathlib.Path, title: str = '') -> None:
  """Best and mean fitness per generation, mean ± sd over trials, one panel per term group."""
  # fitness_2 gets its own panel where it is ever > 0
  follow = any(
    float(r.get(c) or 0) > 0
    for r in runio.read_csv(pathlib.Path(csv_path))
    for c in ('fitness_2_max', 'fitness_2_best', 'fitness_2_mean')
  )

  def panels(cols):
    return [
      ('total fitness', ['best', 'mean']),
      ('x of the best (m)', ['x_final_best']),
      ('fitness_1 of the best', [c for c in ('fitness_1_best',) if c in cols]),
      ('fitness_2 (robot-steps following)', [c for c in ('fitness_2_best', 'fitness_2_mean') if follow and c in cols]),
      ('δ of the best', [c for c in cols if c.startswith('delta') and c.endswith('_best')]),
      ('χ3 (tilt sum, Eq A.2) of the best', [c for c in ('chi3_best',) if c in cols]),
    ]

  def short(label):  # 'fitness.delta.posture.c5=1e-4' -> 'c5=1e-4'
    return ' '.join(p.split('=')[0].split('.')[-1] + '=' + p.split('=', 1)[1] for p in label.split(' '))

  runio.plot_curves(
    csv_path, png_path, 'generation', 'trial', panels, 'generation', title, group_col='sweep', group_label=short
  )
