"""Re-evaluation of controllers on fresh placements, across conditions (thesis Ch3 §3.3, Ch4
§4.3, Ch5 §5.3, Ch6 §6.3, Ch7 §7.3.4: 50–100 evaluations of the evolved or trained
controllers, also in conditions they were not evolved in).

    conds = conditions(['scene.arena.height=0.36,0.45,0.54'])
    table = reevaluate(config, labels, genomes, conds, evaluations=100, seed=7)

Every (controller, placement) pair of a condition is one scene of one jitted, vmapped program:
the stage's own scene, sensors, controller and fitness (:func:`mjxswarm.evo.program.episode`),
``batch`` controllers × K placements per call (default: as many as fit in half the device's
memory, :meth:`Reevaluator.auto_batch`; the last call padded to keep the compiled shape).
The K placements come from ``seed`` alone, the same for every controller and every
condition (common random numbers), and not from the run's generation keys, so a controller
selected on its own lucky evaluation is re-tested.  A condition is any set of config
overrides (the ``--set`` language); conditions whose configs differ only in fitness-parameter
values or in the sensor mask (``sensors.mask.*``, the ablations of Ch3 §3.4) share one compiled
program (those values are arguments of the program), a condition that changes the scene or the
number of steps compiles its own.  Named sets of conditions (Ch3 Fig 3.10's steps, Table 3.3's
ablations) are in :mod:`mjxswarm.analysis.condition_sets`.

The result is one tidy table (:mod:`mjxswarm.analysis.table`): a row per (controller,
condition, evaluation) with every fitness term, the final torso centroid's x, the swarm
measurement factors of the final positions (Ch7 §7.3.4; NaN for one robot), the physics flags and
``physics_ok``.  A scene whose physics flagged (NaN, a budget overflow) keeps its row with
``physics_ok = 0`` and ``total = NaN``: it is reported, never averaged in.

:func:`reevaluate_policy` does the same for a trained PPO policy (Ch7): per episode, the return,
the reward terms and the measurement factors, final and averaged over the episode;
:func:`reevaluate_policies` for several policies in one program.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Sequence, Tuple

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm import sharding
from mjxswarm.analysis import table as table_lib
from mjxswarm.config import check_int
from mjxswarm.evo import configs, controllers, evolve, program
from mjxswarm.measures import swarm_metrics
from mjxswarm.sim import physics, scene as scene_lib, sensors


class Condition(NamedTuple):
  """A condition of a re-evaluation: its label, the overrides that make it, and the
  ``(key, value)`` pairs that become columns of the table."""

  label: str
  overrides: Tuple[str, ...] = ()
  values: Tuple[Tuple[str, str], ...] = ()


FACTORS = ('n_largest_cluster', 'mean_x', 'd_major', 'd_minor')
"""The swarm measurement factors of Ch7 §7.3.4 (:func:`mjxswarm.measures.swarm_metrics.swarm_factors`)."""

BASE = Condition('base')
"""The controllers' own configuration, unchanged."""


def conditions(vary: Sequence[str] = (), fixed: Sequence[str] = ()) -> List[Condition]:
  """The product of ``vary`` items ``KEY=V1,V2,...`` (one condition per combination, labelled
  ``'KEY=V KEY2=V2'``), each also with the ``fixed`` overrides; ``[BASE]``-like with only the
  fixed overrides when nothing varies.  Raises ValueError for an item without ``=`` or with
  an empty value, and for a key given twice."""
  axes = []
  for item in vary:
    key, eq, values = item.partition('=')
    key = key.strip()
    vals = [v.strip() for v in values.split(',')]
    if not eq or not key or not all(vals):
      raise ValueError(f'condition {item!r}: expected KEY=V1,V2,... (no empty value)')
    if key in [k for k, _ in axes]:
      raise ValueError(f'condition {item!r}: key {key!r} is varied twice')
    axes.append((key, vals))
  fixed = tuple(fixed)
  if not axes:
    return [Condition('base' if not fixed else ' '.join(fixed), fixed)]
  out = []
  for combo in itertools.product(*[v for _, v in axes]):
    pairs = tuple((k, v) for (k, _), v in zip(axes, combo))
    out.append(Condition(' '.join(f'{k}={v}' for k, v in pairs), fixed + tuple(f'{k}={v}' for k, v in pairs), pairs))
  return out


class Timing(NamedTuple):
  condition: str
  compiled: bool  # this condition compiled a new program (else it reused one)
  compile_s: float
  run_s: float
  scenes: int  # controllers × evaluations (padding included)
  steps: int  # control steps per scene


class Reevaluator:
  """Re-evaluations that keep their compiled programs: one per distinct program shape
  (:func:`mjxswarm.evo.evolve.program_key` of the condition's config without its sensor masks,
  the batch and K), so conditions, controller sets and configs of the same shape compile once.

      ev = Reevaluator(evaluations=100, seed=0, batch=50)
      t = ev(config, labels, genomes, Condition('k2=0', ('fitness.k2=0',)))
      ev.timings     # per call: compiled or reused, compile and run seconds, scenes
  """

  def __init__(
    self,
    evaluations: int = 100,
    seed: int = 0,
    batch: Optional[int] = None,
    stage: int = -1,
    log: Optional[Callable[[str], None]] = None,
  ):
    check_int('Reevaluator', 'evaluations', evaluations)
    check_int('Reevaluator', 'seed', seed, low=0)
    if batch is not None:
      check_int('Reevaluator', 'batch', batch)
    self.evaluations, self.seed, self.batch, self.stage = evaluations, seed, batch, stage
    self.log = log
    self.timings: List[Timing] = []
    self._programs: Dict[str, Callable] = {}

  def keys(self) -> jax.Array:
    """The K placement keys (the same for every controller and condition)."""
    return placement_keys(self.seed, self.evaluations)

  def config_of(self, config: configs.EvolveConfig, condition: Condition, batch: int) -> configs.EvolveConfig:
    """``config`` under ``condition``, sized for ``batch`` controllers per call."""
    try:
      config = configs.apply_overrides(config, list(condition.overrides))
    except ValueError as e:
      raise ValueError(f'condition {condition.label!r}: {e}') from None
    return dataclasses.replace(
      configs.apply_overrides(config, [f'population={max(2, batch)}', 'parents=1', f'evaluations={self.evaluations}']),
      trials=1,
      sweep=(),
      devices=1,
    )

  def auto_batch(self, config: configs.EvolveConfig, condition: Condition, controllers: int) -> int:
    """Controllers per compiled call when ``batch`` is None: all of them, or as many as keep
    the estimated memory (:func:`mjxswarm.sim.physics.scene_bytes` × K × the carry factor)
    within half of the device's (the rest is the compiler's and the caller's)."""
    stage = self.config_of(config, condition, 1).stages[self.stage % len(config.stages)]
    per = physics.scene_bytes(scene_lib.build_scene(stage.scene), stage.physics) * physics.CARRY_FACTOR
    have, _, _ = physics.device_memory()
    return int(max(1, min(controllers, (0.5 * have) // (per * self.evaluations))))

  def _program(self, config: configs.EvolveConfig, s: int, batch: int) -> Tuple[Callable, bool]:
    config = _unmasked(config)  # the masks are arguments of the program
    key = repr((evolve.program_key(config), s, batch))
    if key in self._programs:
      return self._programs[key], False
    stage = config.stages[s]
    sc, env, base_sense, ctrl, fit = program.stage_parts(config, s, batch * self.evaluations)
    torso = sc.index.torso_body
    swarm = sc.robots > 1

    def one(genome, key, fparams, mask, switches):
      sense = base_sense.with_mask(mask)
      state, acc, _ = program.episode(env, sense, ctrl, fit, stage.steps, genome, key, fparams, switches=switches)
      terms = {k: jp.asarray(v, jp.float32) for k, v in fit.finalize(acc, fparams).items()}
      xy = state.data.xpos[torso][:, :2]
      terms['x_final'] = xy[:, 0].mean()
      ok = physics.ok(state)
      good = ok & (terms.get('valid', 1.0) > 0)
      terms['total'] = jp.where(good, terms['total'], jp.nan)
      terms['physics_ok'] = ok.astype(jp.float32)
      terms['flags'] = state.flags.astype(jp.int32)
      if swarm:
        f = swarm_metrics.swarm_factors(xy)
        terms.update({name: jp.asarray(getattr(f, name), jp.float32) for name in FACTORS})
      else:  # the same columns as a swarm's, so one table holds both (Ch3 setting D beside C)
        terms.update({name: jp.float32(jp.nan) for name in FACTORS})
      return terms

    def run(gs, ks, fp, m, sw):  # (controllers, placements) in one flat vmap
      return sharding.vmap_product(lambda c, k: one(gs[c], ks[k], fp, m, sw), (gs.shape[0], ks.shape[0]))

    run = jax.jit(run)
    self._programs[key] = run
    return run, True

  def __call__(
    self,
    config: configs.EvolveConfig,
    labels: Sequence[str],
    genomes: np.ndarray,
    condition: Condition = BASE,
  ) -> table_lib.Table:
    """The table of ``genomes`` (labelled ``labels``) under ``condition``, in the stage
    ``self.stage`` (default: the last) of ``config``."""
    genomes = np.asarray(genomes, np.float32)
    if genomes.ndim != 2 or len(genomes) != len(labels) or not len(labels):
      raise ValueError(
        f'reevaluate: genomes of shape {genomes.shape} for {len(labels)} labels; expected (controllers, genome_size), one label each'
      )
    dim = config.make_controller().genome_size
    if genomes.shape[1] != dim:
      raise ValueError(f"reevaluate: genomes of size {genomes.shape[1]}; this config's genome has {dim} numbers")
    batch = self.auto_batch(config, condition, len(genomes)) if self.batch is None else min(self.batch, len(genomes))
    cfg = self.config_of(config, condition, batch)
    s = self.stage % len(cfg.stages)
    run, fresh = self._program(cfg, s, batch)
    fparams = cfg.stages[s].fitness_params
    mask = sensors.mask_params(cfg.stages[s].sensors.mask)
    # the controller's switches are arguments too: the program is shared by configs that differ
    # only in them (program_key), so each condition passes its own values
    switches = controllers.switch_values(cfg.make_controller()) or None
    keys = self.keys()
    parts, compile_s, t_run = [], 0.0, 0.0
    for i in range(0, len(genomes), batch):
      chunk = genomes[i : i + batch]
      padded = np.concatenate([chunk, np.repeat(chunk[-1:], batch - len(chunk), 0)])
      t0 = time.perf_counter()
      out = jax.block_until_ready(run(jp.asarray(padded), keys, fparams, mask, switches))
      dt = time.perf_counter() - t0
      if fresh and i == 0:
        compile_s = dt  # the first call compiles (and runs once)
      else:
        t_run += dt
      parts.append({k: np.asarray(v)[: len(chunk)] for k, v in out.items()})
    terms = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    self.timings.append(Timing(condition.label, fresh, compile_s, t_run, batch * self.evaluations, cfg.stages[s].steps))
    if self.log is not None:
      how = f'compiled and ran in {compile_s:.1f} s' if fresh else 'reused a compiled program'
      self.log(f'condition {condition.label!r}: {len(genomes)} controllers x {self.evaluations} evaluations; {how}')
    return _rows(labels, condition, self.seed, terms)


def placement_keys(seed: int, evaluations: int) -> jax.Array:
  """The placement keys of a re-evaluation with ``seed`` and ``evaluations``: key ``k`` is
  row ``evaluation == k``'s (``analyze record --evaluation k`` replays it).  Key ``k`` depends
  on ``evaluations`` too."""
  return jax.random.split(jax.random.key(seed), evaluations)


def _unmasked(config: configs.EvolveConfig) -> configs.EvolveConfig:
  """``config`` with every stage's sensor mask the default one: what fixes a re-evaluation's
  program (the mask itself is passed as :class:`mjxswarm.sim.sensors.MaskParams`)."""
  stages = tuple(
    dataclasses.replace(st, sensors=dataclasses.replace(st.sensors, mask=sensors.SensorMask())) for st in config.stages
  )
  return dataclasses.replace(config, stages=stages)


def _rows(labels: Sequence[str], condition: Condition, seed: int, terms: Dict[str, np.ndarray]) -> table_lib.Table:
  """(controllers, K) term arrays -> a tidy table, one row per (controller, evaluation)."""
  n, k = next(iter(terms.values())).shape[:2]
  cols: Dict[str, Any] = {
    'controller': np.repeat(np.asarray(labels, dtype=str), k),
    'condition': np.full(n * k, condition.label),
    'evaluation': np.tile(np.arange(k), n),
    'seed': np.full(n * k, seed),
  }
  for key, value in condition.values:
    cols[key] = np.full(n * k, _number_or_text(value))
  order = ['total'] + sorted(t for t in terms if t not in ('total', 'physics_ok', 'flags')) + ['physics_ok', 'flags']
  for name in order:
    if name in terms:
      cols[name] = terms[name].reshape(n * k)
  return table_lib.make_table(cols)


def _number_or_text(value: str):
  try:
    return float(value)
  except ValueError:
    return value


def reevaluate(
  config: configs.EvolveConfig,
  labels: Sequence[str],
  genomes: np.ndarray,
  conditions: Sequence[Condition] = (BASE,),
  evaluations: int = 100,
  seed: int = 0,
  batch: Optional[int] = None,
  stage: int = -1,
  log: Optional[Callable[[str], None]] = None,
) -> table_lib.Table:
  """The table of ``genomes`` under every condition (see :class:`Reevaluator`)."""
  ev = Reevaluator(evaluations, seed, batch, stage, log)
  for c in conditions:  # every condition's config is built (and validated) before compiling
    ev.config_of(config, c, 1)
  return table_lib.concat([ev(config, labels, genomes, c) for c in conditions])


def policy_config(config: Any, condition: Condition) -> Any:
  """``config`` (a :class:`mjxswarm.rl.train.TrainConfig`) under ``condition``; a bad override
  raises ValueError naming the condition."""
  from mjxswarm.rl import train  # pylint: disable=import-outside-toplevel

  try:
    return train.apply_overrides(config, list(condition.overrides))
  except ValueError as e:
    raise ValueError(f'condition {condition.label!r}: {e}') from None


def reevaluate_policy(
  config: Any,
  label: str,
  net: Any,
  obs_stats: Any,
  condition: Condition = BASE,
  episodes: int = 50,
  seed: int = 0,
  steps: Optional[int] = None,
  rough: bool = False,
  update: Optional[int] = None,
  setting: Optional[str] = None,
) -> Tuple[table_lib.Table, Dict[str, np.ndarray]]:
  """A trained policy (one seed's ``net`` and ``obs_stats`` of a :class:`mjxswarm.rl.train.TrainConfig`
  run) in ``episodes`` fresh episodes under ``condition`` (Ch7 §7.3.4).  Returns the table (a row
  per episode: ``setting``, the reward setting it is evaluated with (``setting``, needed for a
  run of several; default the task's), ``return`` (the summed mean reward), the mean of r1 and
  r2, each measurement factor at the last step and its mean over the episode, ``flagged``;
  ``update``, the PPO update the policy comes from, when given) and the factors over time
  ``{name: (episodes, T)}`` plus ``xy`` (episodes, T, N, 2) for figures."""
  stack = lambda x: x[None]
  (one,) = reevaluate_policies(
    config,
    [label],
    jax.tree.map(stack, net),
    jax.tree.map(stack, obs_stats),
    condition,
    episodes,
    seed,
    steps,
    rough,
    None if update is None else [update],
    settings=None if setting is None else [setting],
  )
  return one


def reevaluate_policies(
  config: Any,
  labels: Sequence[str],
  nets: Any,
  obs_stats: Any,
  condition: Condition = BASE,
  episodes: int = 50,
  seed: int = 0,
  steps: Optional[int] = None,
  rough: bool = False,
  updates: Optional[Sequence[int]] = None,
  batch: Optional[int] = None,
  log: Optional[Callable[[str], None]] = None,
  settings: Optional[Sequence[str]] = None,
) -> List[Tuple[table_lib.Table, Dict[str, np.ndarray]]]:
  """:func:`reevaluate_policy` of several policies (``nets``, ``obs_stats`` stacked on a leading
  axis, one per label) on the same placements, ``batch`` policies per compiled call (default
  all): one (table, series) per policy, in order.  ``settings``: each policy's reward setting
  (one per label; a run of several settings needs them).  The compiled program is kept per
  (task, PPO config, policies per call, episodes, steps)."""
  from mjxswarm.rl import evaluation  # pylint: disable=import-outside-toplevel

  check_int('reevaluate_policies', 'episodes', episodes)
  n = len(labels)
  batch = n if batch is None else batch
  check_int('reevaluate_policies', 'batch', batch)
  if updates is not None and len(updates) != n:
    raise ValueError(f'reevaluate_policies: updates has {len(updates)} values for {n} labels; give one per label')
  if settings is not None and len(settings) != n:
    raise ValueError(f'reevaluate_policies: settings has {len(settings)} names for {n} labels; give one per label')
  config = policy_config(config, condition)
  setting_of = list(settings) if settings is not None else [config.task.setting] * n
  out = []
  for i in range(0, n, batch):
    t0 = time.perf_counter()
    idx = np.arange(i, min(i + batch, n))
    pick = lambda x, idx=idx: x[idx]
    res = evaluation.evaluate_policies(
      config,
      jax.tree.map(pick, nets),
      jax.tree.map(pick, obs_stats),
      jax.random.key(seed),
      episodes,
      steps,
      rough,
      None if settings is None else [setting_of[p] for p in idx],
    )
    for j, p in enumerate(idx):
      one = {k: v[j] for k, v in res.items()}
      update = None if updates is None else updates[p]
      out.append(_policy_rows(one, labels[p], setting_of[p], condition, episodes, seed, update))
    if log is not None:
      log(
        f'{len(idx)} policies, condition {condition.label!r}: {episodes} episodes each in {time.perf_counter() - t0:.1f} s'
      )
  return out


def _policy_rows(
  res: Dict[str, np.ndarray],
  label: str,
  setting: str,
  condition: Condition,
  episodes: int,
  seed: int,
  update: Optional[int],
) -> Tuple[table_lib.Table, Dict[str, np.ndarray]]:
  factors = FACTORS
  cols: Dict[str, Any] = {
    'controller': np.full(episodes, label),
    'setting': np.full(episodes, setting),
    'condition': np.full(episodes, condition.label),
    'evaluation': np.arange(episodes),
    'seed': np.full(episodes, seed),
  }
  if update is not None:
    cols['update'] = np.full(episodes, update)
  for key, value in condition.values:
    cols[key] = np.full(episodes, _number_or_text(value))
  cols['return'] = res['reward'].sum(axis=1)
  cols['r1'] = res['r1'].mean(axis=1)
  cols['r2'] = res['r2'].mean(axis=1)
  for f in factors:
    cols[f] = res[f][:, -1]
    cols[f'{f}_mean'] = res[f].mean(axis=1)
  cols['flagged'] = res['flagged'].astype(np.float64)
  series = {f: res[f] for f in factors + ('reward', 'r1', 'r2')}
  series['xy'] = res['xy']
  return table_lib.make_table(cols), series
