"""Configuration of an evolution (thesis Ch3 §3.2, Ch4 §4.2, Ch5 §5.2): :class:`Stage` (one
scene, sensors, fitness and number of generations), :class:`EvolveConfig` (controller,
strategy, stages, trials), the ``--set`` overrides and sweeps (a preset's settings side by
side as one sweep: :func:`settings_together`), and :class:`Params` -- what a sweep varies
without recompiling (strategy and per-stage fitness params, the controller's switches, per trial).

Frozen dataclasses, validated at construction: a bad value raises ``ValueError`` naming the
field and the allowed values before anything compiles.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import jax
import jax.numpy as jp
import numpy as np
from flax import struct

from mjxswarm import config as config_lib, runio, sharding
from mjxswarm.evo import controllers, fitness as fitness_lib, strategies
from mjxswarm.sim import physics, scene as scene_lib, sensors

STRATEGIES = ('es', 'ga')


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
    config_lib.check_instance('Stage', 'name', self.name, str)
    owner = f'Stage({self.name})'
    config_lib.check_instance(owner, 'scene', self.scene, scene_lib.SceneConfig)
    config_lib.check_choice(owner, 'fitness', self.fitness, sorted(fitness_lib.FITNESSES))
    want = fitness_lib.PARAMS.get(self.fitness)
    if want is not None and not isinstance(self.fitness_params, want):
      raise ValueError(
        f'{owner}.fitness_params is a {type(self.fitness_params).__name__}; {owner}.fitness='
        f'{self.fitness!r} needs a {want.__name__}'
      )
    elif self.fitness_params is None or isinstance(self.fitness_params, (str, bytes, bool, int, float)):
      raise ValueError(f'{owner}.fitness_params={self.fitness_params!r}; must be the fitness\'s params pytree')
    config_lib.check_ints(owner, self, ('generations', 'steps', 'evaluations'))
    config_lib.check_instance(owner, 'sensors', self.sensors, sensors.SensorConfig)
    config_lib.check_instance(owner, 'physics', self.physics, physics.PhysicsConfig)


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
      trial ``t`` running point ``t // (trials // points)`` (:func:`sweep_points`).  A
      key ``k1:k2`` with values ``v1:v2`` varies several keys together (paired, not a
      product): ``('fitness.use_deltas:fitness.use_gate', ('0:0', '1:0', '1:1'))`` is Ch4
      Exp-0's three settings.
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
    config_lib.check_instance('EvolveConfig', 'name', self.name, str)
    if not isinstance(self.stages, tuple) or not all(isinstance(s, Stage) for s in self.stages):
      raise ValueError(f'EvolveConfig.stages={self.stages!r}; must be a tuple of Stage')
    if not self.stages:
      raise ValueError('EvolveConfig.stages is empty; give at least one Stage')
    config_lib.check_choice('EvolveConfig', 'strategy', self.strategy, list(STRATEGIES))
    config_lib.check_choice('EvolveConfig', 'controller', self.controller, sorted(controllers.CONTROLLERS))
    if not (
      isinstance(self.controller_kwargs, tuple)
      and all(isinstance(kv, tuple) and len(kv) == 2 and isinstance(kv[0], str) for kv in self.controller_kwargs)
    ):
      raise ValueError(
        f'EvolveConfig.controller_kwargs={self.controller_kwargs!r}; must be a tuple of (field name, value) pairs'
      )
    config_lib.check_ints('EvolveConfig', self, ('population', 'trials', 'chunk', 'parents', 'tournament'))
    config_lib.check_int('EvolveConfig', 'elite', self.elite, 0)
    config_lib.check_seed('EvolveConfig', 'seed', self.seed)
    if not isinstance(self.sweep, tuple):
      raise ValueError(f'EvolveConfig.sweep={self.sweep!r}; must be a tuple of (key, (value, ...)) pairs')
    want = strategies.ESParams if self.strategy == 'es' else strategies.GAParams
    if not isinstance(self.strategy_params, want):
      raise ValueError(
        f'EvolveConfig.strategy_params is {type(self.strategy_params).__name__}; '
        f"strategy {self.strategy!r} needs {want.__name__}"
      )
    sizes = {s.sensors.obs_size for s in self.stages}
    if len(sizes) != 1:
      raise ValueError(
        f'EvolveConfig.stages have observation sizes {sorted(sizes)}; one genome needs one layout size across stages'
      )
    strategies.check_params(self.strategy_params, 'EvolveConfig.strategy_params')
    if self.strategy == 'es' and not self.parents < self.population:
      raise ValueError(
        f'EvolveConfig.parents={self.parents}, EvolveConfig.population={self.population}; '
        'a (μ,λ)-ES needs mu < lam: parents < population'
      )
    if self.strategy == 'ga' and not (self.tournament <= self.population and self.elite < self.population):
      raise ValueError(
        f'EvolveConfig.tournament={self.tournament}, EvolveConfig.elite={self.elite}, '
        f'EvolveConfig.population={self.population}; the GA needs tournament <= population and '
        'elite < population'
      )
    for stage in self.stages:
      _check_no_nan(f'Stage({stage.name}).fitness_params', stage.fitness_params)
    try:
      self.make_controller()
    except ValueError as e:  # e.g. controller='cpg' with the default (Elman) controller_kwargs
      raise ValueError(
        f'EvolveConfig.controller={self.controller!r}, EvolveConfig.controller_kwargs={self.controller_kwargs!r}: {e}'
      ) from None
    self.strategy_config  # validates μ < λ, tournament, elite
    sharding.check('EvolveConfig', 'population', self.population, self.devices)
    if self.sweep:
      sweep_points(self)  # validates keys, values and trials before anything compiles

  @property
  def obs_size(self) -> int:
    return self.stages[0].sensors.obs_size

  @property
  def strategy_config(self) -> Union[strategies.ESConfig, strategies.GAConfig]:
    dim = self.make_controller().genome_size
    if self.strategy == 'es':
      return strategies.ESConfig(dim=dim, mu=self.parents, lam=self.population)
    return strategies.GAConfig(dim=dim, population=self.population, tournament=self.tournament, elite=self.elite)

  def make_strategy(self) -> strategies.Strategy:
    """The strategy of this config (:func:`strategies.make_es` / :func:`strategies.make_ga`)."""
    scfg = self.strategy_config
    return strategies.make_es(scfg) if self.strategy == 'es' else strategies.make_ga(scfg)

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
    out = dict(
      name=self.name,
      obs_size=self.obs_size,
      genome_size=ctrl.genome_size,
      controller=self.controller,
      controller_config=dataclasses.asdict(ctrl.config),
      strategy=self.strategy,
      population=self.population,
      trials=self.trials,
      devices=self.devices,
      generations=self.generations,
      robots=self.stages[-1].scene.robots,
      strategy_params=runio.plain(self.strategy_params),
    )
    if self.sweep:
      out['sweep'] = {k: list(v) for k, v in self.sweep}
      out['sweep_points'] = [p for p, _ in sweep_points(self)]
    if self.strategy == 'es':
      out['parents'] = self.parents
      out['tau'] = float(strategies.tau(self.strategy_params, ctrl.genome_size))
      out['tau_prime'] = float(strategies.tau_prime(self.strategy_params, ctrl.genome_size))
    else:
      out.update(tournament=self.tournament, elite=self.elite)
    out['stages'] = [
      dict(
        name=s.name,
        arena=s.scene.arena.name,
        robots=s.scene.robots,
        generations=s.generations,
        steps=s.steps,
        evaluations=s.evaluations,
        layout=s.sensors.layout,
        sensors=runio.plain(dataclasses.asdict(s.sensors)),
        fitness=s.fitness,
        fitness_params=runio.plain(s.fitness_params),
        heading_spread=s.scene.placement.heading_spread,
        robot=dataclasses.asdict(s.scene.robot),
        physics=dataclasses.asdict(s.physics),
      )
      for s in self.stages
    ]
    return out


def _check_no_nan(owner: str, params: Any) -> None:
  """A NaN in a fitness constant makes every individual NaN: refuse it, naming the field."""
  leaves, _ = jax.tree_util.tree_flatten_with_path(params)
  for path, leaf in leaves:
    if np.isnan(np.asarray(leaf, np.float64)).any():
      name = '.'.join(str(getattr(k, 'name', getattr(k, 'key', k))) for k in path)
      raise ValueError(f'{owner}.{name}={leaf!r}; must not be NaN')


STAGE_KEYS = ('generations', 'steps', 'evaluations', 'robots')


def apply_overrides(config: EvolveConfig, items: Sequence[str]) -> EvolveConfig:
  """``key=value`` overrides (CLI ``--set``).  Keys:

  * an EvolveConfig field (``trials``, ``population``, ``parents``, ``chunk``, ``seed``...);
    ``strategy=ga`` (or ``es``) switches the strategy with its default params, applied first;
  * ``es.<field>`` / ``ga.<field>``: strategy params (``es.sigma_max=0.1``);
  * ``fitness.<field>[.<field>]``: fitness params of every stage (``fitness.k2=0``,
    ``fitness.delta.c3=100``); ``physics.<field>``, ``sensors.<field>``: every stage;
  * ``steps``, ``generations``, ``evaluations``, ``robots``: every stage; prefix
    ``stage<k>.`` for one stage (``stage0.generations=20``, ``stage1.fitness.k2=0``).
  """
  # `strategy=ga` / `strategy=es` first: it brings that strategy's default params (GA: Table
  # 3.1, ES: Table 4.1), which later `ga.*` / `es.*` items then change
  switch = [it for it in items if it.partition('=')[0].strip() == 'strategy']
  if switch:
    new = switch[-1].partition('=')[2].strip()
    if new not in STRATEGIES:
      raise ValueError(f'--set strategy={new}: allowed: {list(STRATEGIES)}')
    if new != config.strategy:
      params = strategies.GAParams() if new == 'ga' else strategies.es_params_ch4()
      config = dataclasses.replace(config, strategy=new, strategy_params=params)
    items = [it for it in items if it not in switch]
  top = {}  # EvolveConfig fields, applied together (population and parents constrain each other)
  strategy = {}  # strategy params field -> (value, text), applied together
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
      names = {f.name for f in dataclasses.fields(config.strategy_params)}
      if len(path) != 2 or path[1] not in names:
        raise ValueError(
          f'--set {key}: {type(config.strategy_params).__name__} has no field {".".join(path[1:])!r}; '
          f'allowed: {sorted(names)}'
        )
      strategy[path[1]] = (config_lib.coerce(getattr(config.strategy_params, path[1]), text, key), text)
      continue
    elif path[0] == 'controller' and len(path) == 2:
      config = _set_controller_field(config, path[1], text, key)
      continue
    elif len(path) == 1 and path[0] not in STAGE_KEYS:
      if path[0] not in fields or path[0] in ('stages', 'strategy_params', 'sweep'):
        allowed = sorted(set(fields) - {'stages', 'strategy_params', 'sweep'}) + list(STAGE_KEYS)
        raise ValueError(
          f'--set {key}: no such setting; allowed: {allowed}, or es.*, ga.*, '
          'fitness.*, physics.*, sensors.*, stage<k>.*'
        )
      top[path[0]] = config_lib.coerce(getattr(config, path[0]), text, key)
      continue
    new_stages = list(config.stages)
    for k in stages:
      s = new_stages[k]
      if path[0] == 'robots':
        s = dataclasses.replace(s, scene=dataclasses.replace(s.scene, robots=config_lib.coerce(1, text, key)))
      elif path[0] == 'fitness':
        try:
          s = dataclasses.replace(s, fitness_params=config_lib.set_path(s.fitness_params, path[1:], text, key))
        except ValueError as e:
          if str(e).startswith('--set'):
            raise
          raise ValueError(f'Stage({s.name}).fitness_params.{".".join(path[1:])}={text}: {e}') from None
      elif path[0] in ('physics', 'sensors', 'scene'):
        s = dataclasses.replace(s, **{path[0]: config_lib.set_path(getattr(s, path[0]), path[1:], text, key)})
      else:
        s = config_lib.set_path(s, path, text, key)
      new_stages[k] = s
    config = dataclasses.replace(config, stages=tuple(new_stages))
  if strategy:
    # applied together: sigma_min <= sigma_init <= sigma_max constrain each other
    try:
      params = dataclasses.replace(config.strategy_params, **{k: v for k, (v, _) in strategy.items()})
    except ValueError as e:
      given = ' '.join(f'{k}={t}' for k, (_, t) in strategy.items())
      raise ValueError(f'EvolveConfig.strategy_params.{given}: {e}') from None
    config = dataclasses.replace(config, strategy_params=params)
  if top:
    config = dataclasses.replace(config, **top)
  return config


def _set_controller_field(config: EvolveConfig, name: str, text: str, key: str) -> EvolveConfig:
  """``--set controller.<field>=value``: one field of the controller's config
  (``controller_kwargs``), its type that of the controller's current value."""
  current = config.make_controller().config
  names = sorted(f.name for f in dataclasses.fields(current))
  if name not in names:
    raise ValueError(f'--set {key}: the {config.controller} controller has no field {name!r}; allowed: {names}')
  kwargs = dict(config.controller_kwargs)
  kwargs[name] = config_lib.coerce(getattr(current, name), text, key)
  try:
    return dataclasses.replace(config, controller_kwargs=tuple(kwargs.items()))
  except ValueError as e:
    raise ValueError(f'--set {key}={text}: {e}') from None


def with_params(
  config: EvolveConfig,
  strategy_params: Union[strategies.ESParams, strategies.GAParams],
  fitness_params: Sequence[Any],
  switches: Optional[dict] = None,
) -> EvolveConfig:
  """``config`` with these strategy and per-stage fitness params and, if given, controller
  switch values (``{name: value}``, :attr:`mjxswarm.evo.controllers.Controller.switches`):
  what :class:`Params` carries."""
  stages = tuple(dataclasses.replace(s, fitness_params=f) for s, f in zip(config.stages, fitness_params))
  config = dataclasses.replace(config, strategy_params=strategy_params, stages=stages)
  if switches:
    kwargs = dict(config.controller_kwargs)
    kwargs.update({name: bool(float(v) > 0.5) for name, v in switches.items()})
    config = dataclasses.replace(config, controller_kwargs=tuple(kwargs.items()))
  return config


def sweep_points(config: EvolveConfig) -> list:
  """``[(point, config), ...]``: each point of ``config.sweep`` (a ``{key: value}`` dict, the
  product of the value lists) and the sweep-free config it runs.  Raises ``ValueError``
  naming the key for a bad key or value, a key that changes more than ``Params``, or
  ``trials`` not divisible by the number of points."""
  base = dataclasses.replace(config, sweep=())
  keys, choices = [], []
  for entry in config.sweep:
    if not (isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[1], tuple) and entry[1]):
      raise ValueError(f'EvolveConfig.sweep entry {entry!r}: expected (key, (value, ...)) with at least one value')
    names = str(entry[0]).split(':')
    keys += names
    each = []
    for v in entry[1]:
      parts = str(v).split(':') if len(names) > 1 else [str(v)]
      if len(parts) != len(names):
        raise ValueError(
          f'EvolveConfig.sweep {entry[0]}={v}: {len(names)} keys paired, so each value needs {len(names)} '
          "parts joined by ':'"
        )
      each.append(dict(zip(names, parts)))
    choices.append(each)
  if len(set(keys)) != len(keys):
    raise ValueError(f'EvolveConfig.sweep: key given twice in {keys}')
  switches = controllers.switch_values(base.make_controller())
  kept = [s.fitness_params for s in base.stages]
  plain = with_params(base, base.strategy_params, kept, switches)
  points = []
  for parts in itertools.product(*choices):
    point = {k: v for part in parts for k, v in part.items()}
    try:
      cfg = apply_overrides(base, [f'{k}={v}' for k, v in point.items()])
    except ValueError as e:
      raise ValueError(f'EvolveConfig.sweep: {e}') from None
    if with_params(cfg, base.strategy_params, kept, switches) != plain:
      raise ValueError(
        f'EvolveConfig.sweep: {sorted(point)} change more than the strategy/fitness '
        'params; a sweep may only vary es.*, ga.*, fitness.* values and the controller\'s '
        f'switches (controller.{{{",".join(switches) or "none"}}}): one program for every trial'
      )
    points.append((point, cfg))
  if config.trials % len(points):
    raise ValueError(
      f'EvolveConfig.trials={config.trials} does not split over the sweep\'s '
      f'{len(points)} points; use a multiple of {len(points)}'
    )
  return points


@struct.dataclass
class Params:
  """What a sweep may vary without recompiling: strategy and per-stage fitness params, and the
  controller's switches (``{name: 0/1}``, :attr:`mjxswarm.evo.controllers.Controller.switches`).

  ``per_trial``: every leaf has a leading trial axis (one value per trial, a sweep), instead
  of one value shared by all trials."""

  strategy: Any
  fitness: Tuple[Any, ...]
  controller: Any = struct.field(default_factory=dict)  # {switch: float32}, Controller.switches
  per_trial: bool = struct.field(pytree_node=False, default=False)


def default_params(config: EvolveConfig) -> Params:
  """The config's own params, shared by every trial (``config.sweep`` is not applied)."""
  return Params(
    strategy=config.strategy_params,
    fitness=tuple(s.fitness_params for s in config.stages),
    controller=controllers.switch_values(config.make_controller()),
  )


def trial_params(config: EvolveConfig) -> Params:
  """The params :func:`evolve` runs with: per-trial (leading axis ``trials``), trial ``t``
  holding sweep point ``t // (trials // points)``, or the config's own params in every trial
  without a sweep.  Runs with and without a sweep therefore share one compiled program."""
  if not config.sweep:
    return broadcast_params(default_params(config), config.trials)
  points = [default_params(cfg) for _, cfg in sweep_points(config)]
  each = config.trials // len(points)
  stacked = jax.tree.map(lambda *xs: jp.repeat(jp.stack([jp.asarray(x) for x in xs]), each, axis=0), *points)
  return stacked.replace(per_trial=True)


def broadcast_params(params: Params, trials: int) -> Params:
  """Shared params as per-trial ones (every trial the same): one compiled program serves both."""
  return jax.tree.map(lambda x: jp.broadcast_to(jp.asarray(x), (trials,) + jp.shape(x)), params).replace(per_trial=True)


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


def sweep_label(point: dict) -> str:
  """``'key=value key2=value2'``: a sweep point as metrics.csv's ``sweep`` column holds it."""
  return ' '.join(f'{k}={v}' for k, v in point.items())


def settings_together(
  preset: str, setting: str, allowed: Tuple[str, ...], make: Callable[[str], EvolveConfig], trials: int
) -> EvolveConfig:
  """A comma list of a preset's settings (``'A,C'``) as one program: a paired sweep of what
  tells their configs apart -- fitness params (``fitness.<field>``, ``stage<k>.fitness.<field>``
  with several stages) and controller switches (``controller.<name>``) -- with ``trials``
  trials per setting in the order listed.  The sweep is derived from the settings' own
  configs (``make(name)``) and checked: every trial's config (:func:`trial_config`) must be
  its setting's, up to stage names and the trial count; settings that differ in anything else
  (scene, robots, controller structure, stages) are refused, naming them."""
  names = [n.strip() for n in setting.split(',')]
  if len(names) < 2 or len(set(names)) != len(names) or not set(names) <= set(allowed):
    raise ValueError(
      f'{preset} --setting={setting!r}; a comma list takes two or more distinct settings of {list(allowed)}'
    )
  made = [make(n) for n in names]
  refused = ValueError(
    f'{preset} --setting={setting!r}: a comma list takes settings whose configs differ only in fitness params '
    'and controller switches, so that they share one program; these differ in more: run each alone'
  )
  base, keys, parts = made[0], [], []
  if any(len(m.stages) != len(base.stages) for m in made):
    raise refused
  for k, stage in enumerate(base.stages):
    prefix = 'fitness' if len(base.stages) == 1 else f'stage{k}.fitness'
    for f in dataclasses.fields(stage.fitness_params):
      parts.append([repr(getattr(m.stages[k].fitness_params, f.name)) for m in made])
      keys.append(f'{prefix}.{f.name}')
  for name in base.make_controller().switches:
    parts.append([repr(bool(getattr(m.make_controller().config, name))) for m in made])
    keys.append(f'controller.{name}')
  keys, parts = [k for k, p in zip(keys, parts) if len(set(p)) > 1], [p for p in parts if len(set(p)) > 1]
  if not keys:
    raise refused
  stages = tuple(
    dataclasses.replace(st, name=_joined_name([m.stages[k].name for m in made])) for k, st in enumerate(base.stages)
  )
  values = tuple(':'.join(p[i] for p in parts) for i in range(len(names)))
  try:
    together = dataclasses.replace(base, stages=stages, trials=trials * len(names), sweep=((':'.join(keys), values),))
  except ValueError:
    raise refused from None
  plain = lambda c: dataclasses.replace(
    c, trials=trials, stages=tuple(dataclasses.replace(st, name='') for st in c.stages)
  )
  if any(plain(trial_config(together, i * trials)) != plain(m) for i, m in enumerate(made)):
    raise refused
  return together


def _joined_name(names: Sequence[str]) -> str:
  """``['env2-A', 'env2-C']`` -> ``'env2-A,C'``: the shared prefix, then each one's rest."""
  if len(set(names)) == 1:
    return names[0]
  head = os.path.commonprefix(list(names))
  return head + ','.join(n[len(head) :] for n in names)
