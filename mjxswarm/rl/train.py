"""PPO training of a shared swarm policy (thesis Ch7; CLI ``mjxswarm train``).

``TrainConfig`` = a :class:`~mjxswarm.rl.swarm_env.SwarmTask` + a :class:`~mjxswarm.rl.ppo.PPOConfig` +
the number of seeds.  :func:`train` runs all seeds as one vmapped program, the updates in
jitted chunks (``Trainer.run``), with metrics.csv (per update and seed), atomic checkpoints,
exact ``resume`` and a progress bar.  Setting D″ (``'D2'``) trains on the flat corridor and
moves to the rough region after ``switch_episode`` episodes (Ch7 §7.5: 70): the second task
starts fresh episodes and keeps the policy, the optimiser and the observation statistics.

Several reward settings of one task (A-D, ``TrainConfig.settings``) train side by side in the
same program: len(settings) × seeds trainings, setting-major (training i is setting
i // seeds, seed i % seeds, with the PRNG key of seed i % seeds of a single-setting run), each
actor's :class:`~mjxswarm.rl.rewards.RewardParams` carried in its env state
(``SwarmEnv.with_reward_params``), so the compiled program is the same whatever the settings.
metrics.csv then has a ``setting`` column beside ``seed`` (the training index).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import pathlib
import time
from typing import TYPE_CHECKING, Any, Iterable, Optional, Sequence, Tuple

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.rl import ppo, rewards, swarm_env
from mjxswarm import config as config_lib, runio

if TYPE_CHECKING:
  from mjxswarm.sim.physics import PhysicsConfig
  from mjxswarm.sim.scene import SceneConfig


@dataclasses.dataclass(frozen=True)
class TrainConfig:
  """Attributes:
  name: preset name.
  task: the swarm task (scene, sensors, episode length, reward setting).
  ppo: PPO settings (Table B.2; ``auto_reset`` must be False: the swarm env restarts its
    own episodes so that the episode counter of setting C survives).
  seeds: independent trainings (vmapped; Ch7: 10 learning trials per setting).
  chunk: updates per jitted chunk (metrics and checkpoints between chunks).
  seed: root seed.
  rough_task: for D″, the task used after ``switch_episode`` episodes.
  settings: () (the task's setting alone), or two or more of ``rewards.FLAT_SETTINGS`` (A-D)
    trained side by side in one program, ``seeds`` trainings each (:attr:`trainings`,
    setting-major); ``task.setting`` is the first.  Setting s rewards with the task's
    ``reward_params`` and s's ``use_*`` flags (:meth:`reward_params_of`), so ``--set
    reward.<field>`` applies to every setting and the flags are not overridden.
  """

  name: str
  task: swarm_env.SwarmTask
  ppo: ppo.PPOConfig
  seeds: int = 1
  chunk: int = 10
  seed: int = 0
  rough_task: Optional[swarm_env.SwarmTask] = None
  switch_episode: int = 70
  settings: Tuple[str, ...] = ()

  def __post_init__(self):
    config_lib.check_instance('TrainConfig', 'name', self.name, str)
    config_lib.check_instance('TrainConfig', 'task', self.task, swarm_env.SwarmTask)
    config_lib.check_instance('TrainConfig', 'ppo', self.ppo, ppo.PPOConfig)
    config_lib.check_instance('TrainConfig', 'rough_task', self.rough_task, swarm_env.SwarmTask, optional=True)
    config_lib.check_ints('TrainConfig', self, ('seeds', 'chunk'))
    config_lib.check_seed('TrainConfig', 'seed', self.seed)
    config_lib.check_int('TrainConfig', 'switch_episode', self.switch_episode, 0)
    if self.ppo.auto_reset:
      raise ValueError('TrainConfig.ppo.auto_reset=True; the swarm env restarts its own episodes: use False')
    if self.settings != ():
      self._check_settings()
    p = self.ppo
    samples = p.horizon * p.actors * (self.task.scene.robots if p.agent_sampling == 'all' else 1)
    if samples % p.minibatch_size:
      raise ValueError(
        f'TrainConfig.ppo.minibatch_size={p.minibatch_size} must divide the {samples} '
        f'samples of one update (horizon × actors{" × robots" if p.agent_sampling == "all" else ""})'
      )

  def _check_settings(self):
    check_settings('TrainConfig.settings', self.settings)
    if self.task.setting != self.settings[0]:
      raise ValueError(
        f'TrainConfig.task.setting={self.task.setting!r}; allowed: {self.settings[0]!r}, the first of '
        f'TrainConfig.settings={self.settings!r}'
      )
    if self.rough_task is not None:
      raise ValueError('TrainConfig.rough_task is set; allowed with TrainConfig.settings: None (D″ trains alone)')
    own = rewards.setting_flags(self.task.setting)
    for name, value in own.items():
      if getattr(self.task.reward_params, name) != value:
        raise ValueError(
          f'TrainConfig.task.reward_params.{name}={getattr(self.task.reward_params, name)!r}; allowed with '
          f'TrainConfig.settings: {value!r} (setting {self.task.setting}\'s: each setting sets {", ".join(own)})'
        )

  @property
  def trainings(self) -> int:
    """Trainings in the program: ``seeds`` per setting."""
    return self.seeds * max(1, len(self.settings))

  @property
  def training_settings(self) -> Tuple[str, ...]:
    """The reward setting of each training (setting-major: training i is setting i // seeds)."""
    return tuple(s for s in (self.settings or (self.task.setting,)) for _ in range(self.seeds))

  @property
  def setting_label(self) -> str:
    """The setting, or the settings as a comma list (``--setting A,B,C,D``)."""
    return ','.join(self.settings) if self.settings else self.task.setting

  def reward_params_of(self, setting: str) -> rewards.RewardParams:
    """The :class:`~mjxswarm.rl.rewards.RewardParams` that ``setting``'s trainings reward with."""
    allowed = self.settings or (self.task.setting,)
    config_lib.check_choice('TrainConfig.reward_params_of', 'setting', setting, allowed)
    if not self.settings:
      return self.task.reward_params
    return dataclasses.replace(self.task.reward_params, **rewards.setting_flags(setting))

  @property
  def scene(self) -> SceneConfig:  # for `mjxswarm info <preset>`
    return self.task.scene

  @property
  def physics(self) -> PhysicsConfig:
    return self.task.physics

  @property
  def switch_update(self) -> Optional[int]:
    """First update on the rough task (D″), from the episode length and horizon."""
    if self.rough_task is None:
      return None
    return int(math.ceil(self.switch_episode * self.task.episode_steps / self.ppo.horizon))

  def facts(self) -> dict:
    """What config.json holds (a resume must match it).  With ``settings``: also ``settings``,
    ``trainings`` and ``training_settings``, and ``reward_params`` per setting."""
    t = self.task
    many = bool(self.settings)
    return dict(
      name=self.name,
      setting=self.setting_label,
      **(dict(settings=list(self.settings)) if many else {}),
      obs_size=t.sensors.obs_size,
      robots=t.scene.robots,
      arena=t.scene.arena.name,
      robot=dataclasses.asdict(t.scene.robot),
      physics=dataclasses.asdict(t.physics),
      actors=self.ppo.actors,
      horizon=self.ppo.horizon,
      episode_steps=t.episode_steps,
      total_steps=self.ppo.total_steps,
      updates=self.ppo.updates,
      seeds=self.seeds,
      **(dict(trainings=self.trainings, training_settings=list(self.training_settings)) if many else {}),
      ppo=dataclasses.asdict(self.ppo),
      reward_params=(
        {s: runio.plain(self.reward_params_of(s)) for s in self.settings} if many else runio.plain(t.reward_params)
      ),
      rough_after_episode=self.switch_episode if self.rough_task is not None else None,
    )


def check_settings(owner: str, settings: Sequence[str], shown: Optional[str] = None) -> None:
  """``settings`` can train side by side: two or more distinct names of
  ``rewards.FLAT_SETTINGS``; ``ValueError`` naming ``owner`` (``=shown``, default the
  tuple) and the allowed values."""
  allowed = list(rewards.FLAT_SETTINGS)
  what = f'{owner}={settings!r}' if shown is None else f'{owner}={shown}'
  if not isinstance(settings, tuple) or not all(isinstance(s, str) for s in settings):
    raise ValueError(f'{what}; must be a tuple of setting names, two or more of {allowed}')
  for s in settings:
    if s in rewards.SETTINGS and s not in allowed:
      raise ValueError(
        f'{what}: {s!r} cannot train beside other settings (it changes the terrain, so it trains alone); '
        f'allowed in a list: {allowed}'
      )
    if s not in allowed:
      raise ValueError(f'{what}: unknown setting {s!r}; allowed in a list: {allowed}')
  if len(set(settings)) != len(settings):
    twice = sorted({s for s in settings if settings.count(s) > 1})
    raise ValueError(f'{what}: {", ".join(twice)} given twice; allowed: each of {allowed} once')
  if len(settings) < 2:
    raise ValueError(f'{what}; allowed: two or more of {allowed} (one setting: leave it empty)')


def split_settings(text: str) -> Tuple[str, ...]:
  """``'A,B,C,D'`` -> ``('A', 'B', 'C', 'D')`` (spaces around a name are dropped)."""
  return tuple(s.strip() for s in text.split(','))


def apply_overrides(config: TrainConfig, items: Iterable[str]) -> TrainConfig:
  """``key=value`` overrides (CLI ``--set``): ``seeds``, ``chunk``, ``seed``,
  ``switch_episode``; ``ppo.<field>`` (``ppo.total_steps=200000``); ``episode_steps``,
  ``robots``; ``reward.<field>``; ``physics.<field>`` (``physics.impl=jax``).  All are
  applied together, then validated."""
  top, ppo_changes, task_changes, scene_changes, reward_changes, physics_changes = {}, {}, {}, {}, {}, {}

  def check(obj, name, key):
    fields = {f.name for f in dataclasses.fields(obj)}
    if name not in fields:
      raise ValueError(f'--set {key}: {type(obj).__name__} has no field {name!r}; allowed: {sorted(fields)}')
    return getattr(obj, name)

  for item in items:
    if '=' not in item:
      raise ValueError(f'--set {item!r}: expected key=value')
    key, text = item.split('=', 1)
    path = key.strip().split('.')
    if len(path) == 1 and path[0] in ('seeds', 'chunk', 'seed', 'switch_episode'):
      top[path[0]] = config_lib.coerce(getattr(config, path[0]), text, key)
    elif len(path) == 2 and path[0] == 'ppo':
      ppo_changes[path[1]] = config_lib.coerce(check(config.ppo, path[1], key), text, key)
    elif key == 'episode_steps':
      task_changes['episode_steps'] = config_lib.coerce(1, text, key)
    elif key == 'robots':
      scene_changes['robots'] = config_lib.coerce(1, text, key)
    elif len(path) == 2 and path[0] == 'reward':
      reward_changes[path[1]] = config_lib.coerce(check(config.task.reward_params, path[1], key), text, key)
    elif len(path) == 2 and path[0] == 'physics':
      old = check(config.task.physics, path[1], key)
      physics_changes[path[1]] = config_lib.coerce(old, text, key)
    else:
      raise ValueError(
        f'--set {key}: unknown; allowed: seeds, chunk, seed, switch_episode, '
        'episode_steps, robots, ppo.<field>, reward.<field>, physics.<field>'
      )

  def task(t):
    if t is None:
      return None
    return dataclasses.replace(
      t,
      scene=dataclasses.replace(t.scene, **scene_changes),
      reward_params=dataclasses.replace(t.reward_params, **reward_changes),
      physics=dataclasses.replace(t.physics, **physics_changes),
      **task_changes,
    )

  return dataclasses.replace(
    config,
    ppo=dataclasses.replace(config.ppo, **ppo_changes),
    task=task(config.task),
    rough_task=task(config.rough_task),
    **top,
  )


# ----------------------------------------------------------------------------- driver
def _key_free(state):
  """TrainState with its typed key as raw key data (for serialisation)."""
  return state.replace(key=jax.random.key_data(state.key))


def _with_key(state):
  return state.replace(key=jax.random.wrap_key_data(state.key))


def _saved(state):
  """What a checkpoint holds: the state less the swarm's next-episode starts, which every
  update redraws before it reads them (``SwarmEnv.prepare``, first thing in ``ppo``'s update):
  they are one of the two ``mjx.Data`` per actor, so a checkpoint of the Ch7 program is about
  half the size, and a resumed run is still the uninterrupted one."""
  return _key_free(state.replace(env_state=state.env_state.replace(start=None)))


def _restored(tree, template):
  """A TrainState from ``_saved``'s tree: the starts are zeros of the template's shapes (the
  next update overwrites them)."""
  zeros = jax.tree.map(lambda t: jp.zeros(t.shape, t.dtype), template.env_state.start)
  return _with_key(tree.replace(env_state=tree.env_state.replace(start=zeros)))


def stack_params(params: Sequence[rewards.RewardParams]) -> rewards.RewardParams:
  """``params`` stacked on a leading axis (one entry per training or policy); their static
  ``window`` must agree."""
  windows = sorted({p.window for p in params})
  if len(windows) != 1:
    raise ValueError(f'stack_params: RewardParams.window differs ({windows}); allowed: one window for all')
  return jax.tree.map(lambda *xs: jp.stack([jp.asarray(x) for x in xs]), *params)


def training_reward_params(config: TrainConfig) -> Optional[rewards.RewardParams]:
  """Each training's RewardParams stacked (leading axis ``config.trainings``) for a run with
  ``settings``; None for a single-setting run (its params are the task's, constants of the
  program)."""
  if not config.settings:
    return None
  return stack_params([config.reward_params_of(s) for s in config.training_settings])


class Programs:
  """The compiled programs of one training's shape (PPO config, seeds, settings, task): per
  task the swarm env, the PPO trainer and its jitted ``init`` and chunk runs, built on first
  use and kept for the object's lifetime (a resume, or D″'s two tasks, reuse them)."""

  def __init__(self, config: TrainConfig):
    self.ppo, self.seeds, self.settings = config.ppo, config.seeds, config.settings
    self.trainings = config.trainings
    self.reward_params = training_reward_params(config)
    self._params_of = _params_key(config)
    self._tasks: dict = {}

  def compatible(self, config: TrainConfig) -> bool:
    return (config.ppo, config.seeds, config.settings, _params_key(config)) == (
      self.ppo,
      self.seeds,
      self.settings,
      self._params_of,
    )

  def task(self, task: swarm_env.SwarmTask) -> Tuple[swarm_env.SwarmEnv, ppo.Trainer, dict]:
    """(env, trainer, cache) of ``task``; cache: ``'init'`` (seeds-stacked keys -> TrainState;
    with settings, each training's env state carries its RewardParams) and compiled runs by
    chunk length."""
    if task not in self._tasks:
      env = swarm_env.SwarmEnv(task, actors=self.ppo.actors * self.trainings)
      trainer = ppo.make_trainer(self.ppo, env)
      if self.reward_params is None:
        init = jax.jit(jax.vmap(trainer.init))
      else:

        def one(key, params):
          state = trainer.init(key)
          each = jax.vmap(env.with_reward_params, in_axes=(0, None))  # every actor of the training
          return state.replace(env_state=each(state.env_state, params))

        init = functools.partial(jax.jit(jax.vmap(one)), params=self.reward_params)
      self._tasks[task] = (env, trainer, {'init': init})
    return self._tasks[task]


def _params_key(config: TrainConfig) -> tuple:
  """What a program's ``init`` binds: each setting's RewardParams (nothing without settings)."""
  return tuple(config.reward_params_of(s) for s in config.settings)


def _rows(metrics, u0: int, steps_per_update: int, settings: Sequence[str] = ()) -> list:
  """metrics.csv rows of a chunk starting at update ``u0``: per update and seed, its metrics and
  ``env_steps``, the seed's env steps after that update (curves of runs with other actor counts
  compare on it: ``analyze figures --x env_steps``).  ``settings``: each training's setting, a
  ``setting`` column after ``seed`` (the training index) in a run with several."""
  m = jax.tree.map(np.asarray, metrics)
  flat = {k: v for k, v in m.items() if k != 'info'}
  flat.update({f'info_{k}': v for k, v in m['info'].items()})
  seeds, length = next(iter(flat.values())).shape[:2]
  return [
    dict(
      update=u0 + i,
      seed=s,
      **(dict(setting=settings[s]) if settings else {}),
      env_steps=(u0 + i + 1) * steps_per_update,
      **{k: float(v[s, i]) for k, v in flat.items()},
    )
    for i in range(length)
    for s in range(seeds)
  ]


def last_reward(metrics: dict) -> float:
  """The mean per-step env reward of the last update in ``metrics`` ((seeds, updates) arrays),
  over the seeds: what the progress bar and ``mjxswarm train``'s last line report."""
  r = metrics.get('reward')
  return float(np.nanmean(np.asarray(r)[:, -1])) if r is not None and np.size(r) else float('nan')


def progress_line(metrics: dict) -> str:
  """The progress bar's text after a chunk: :func:`last_reward` and the mean return of the
  episodes that ended in the chunk (nan: none ended)."""
  r = np.asarray(metrics['episode_return'])
  ret = float(np.nanmean(r)) if np.isfinite(r).any() else float('nan')
  return f'reward/step {last_reward(metrics):.4g}  episode return {ret:.4g}'


def _on_rough(config: TrainConfig, update: int) -> bool:
  return config.switch_update is not None and update >= config.switch_update


def _task_at(config: TrainConfig, update: int) -> swarm_env.SwarmTask:
  return config.rough_task if _on_rough(config, update) else config.task


def _seed_keys(config: TrainConfig):
  """One key per training: seed k's of ``seeds``, for every setting (a run with settings
  reproduces the single-setting runs of the same ``seed`` and ``seeds``)."""
  keys = jax.random.split(jax.random.key(config.seed), config.seeds)
  return keys if not config.settings else keys[np.arange(config.trainings) % config.seeds]


def _state_template(config: TrainConfig, programs: Programs, update: int) -> ppo.TrainState:
  """Shapes of the seeds-stacked TrainState saved after ``update`` (on the task it ran on)."""
  _, tr, cache = programs.task(_task_at(config, update - 1))
  if not config.settings:
    return jax.eval_shape(jax.vmap(tr.init), _seed_keys(config))
  return jax.eval_shape(cache['init'], _seed_keys(config))


def _load(config: TrainConfig, programs: Programs, run_dir: pathlib.Path):
  """(next update, seeds-stacked TrainState) of a run directory's checkpoint."""
  u = runio.checkpoint_meta(run_dir)['update']
  tmpl = _state_template(config, programs, u)
  saved = jax.eval_shape(_saved, tmpl)
  return u, _restored(runio.load_tree(run_dir / 'checkpoint.msgpack', saved), tmpl)


def train(
  config: TrainConfig,
  run_dir: Optional[os.PathLike] = None,
  resume: bool = False,
  progress: bool = True,
  stop_after: Optional[int] = None,
  time_limit_s: Optional[float] = None,
  programs: Optional[Programs] = None,
) -> Tuple[ppo.TrainState, dict]:
  """All seeds, all updates; returns (final TrainState (seeds-stacked), metrics dict of
  (seeds, updates) arrays of this call).  ``stop_after``: stop after that many updates of this
  call; ``time_limit_s``: stop before a chunk that would end past this wall time
  (compilation included), judged by the last chunk's time; both leave a checkpoint to
  ``resume`` from.  ``programs``: compiled programs of an earlier call with the same PPO
  config and seeds (:class:`Programs`), to compile nothing again."""
  programs = Programs(config) if programs is None else programs
  if not programs.compatible(config):
    raise ValueError('train: programs were built for another PPO config, number of seeds or settings')
  run_dir = None if run_dir is None else pathlib.Path(run_dir)
  total = config.ppo.updates
  keys = _seed_keys(config)
  state, u = None, 0
  if run_dir is not None:
    run_dir.mkdir(parents=True, exist_ok=True)
    runio.check_resume(run_dir, runio.as_json(config.facts()), resume)
  if resume:
    u = runio.checkpoint_meta(run_dir)['update']
  all_metrics = []
  with runio.Runner(
    run_dir,
    total=total,
    initial=u,
    desc=f'{config.name} {config.setting_label}',
    unit='update',
    progress=progress,
    stop_after=stop_after,
    time_limit_s=time_limit_s,
  ) as loop:  # its clock (the time limit's) includes the first state and its compilation
    if resume:
      u, state = _load(config, programs, run_dir)
      runio.truncate_csv(run_dir / 'metrics.csv', 'update', u)
    else:
      with loop.compiling("the first state (every actor's reset)"):
        state = jax.block_until_ready(programs.task(_task_at(config, 0))[2]['init'](keys))
    while u < total and loop.more():
      _, tr, cache = programs.task(_task_at(config, u))
      if u > 0 and u == config.switch_update:  # D'': fresh episodes on the rough task
        fresh = cache['init'](keys)
        state = fresh.replace(
          net=state.net, opt_state=state.opt_state, obs_stats=state.obs_stats, update=state.update, key=state.key
        )
      end = total if _on_rough(config, u) or config.switch_update is None else min(config.switch_update, total)
      length = min(config.chunk, end - u)
      fresh = length not in cache  # to compile now, so this chunk is its program's first run
      if fresh:
        with loop.compiling(f'the PPO program (chunks of {length} update{"s" if length > 1 else ""})'):
          cache[length] = jax.jit(jax.vmap(lambda s, n=length, r=tr: r.run(s, n))).lower(state).compile()
      t_chunk = time.perf_counter()
      state, metrics = cache[length](state)
      metrics = jax.tree.map(np.asarray, metrics)  # waits for the chunk
      all_metrics.append(metrics)
      loop.record(
        length,
        time.perf_counter() - t_chunk,
        _rows(metrics, u, config.ppo.horizon * config.ppo.actors, config.training_settings if config.settings else ()),
        _saved(state),
        progress_line(metrics),
        first=fresh,
        update=u + length,
      )
      u += length
  wall = loop.wall_s
  merged = jax.tree.map(lambda *x: np.concatenate(x, axis=1), *all_metrics) if all_metrics else {}
  if run_dir is not None:
    per_update = config.ppo.horizon * config.ppo.actors * config.trainings
    steps = loop.done * per_update
    # the steady rate: the chunks that were not a program's first run, each timed to its results
    chunk_s = loop.chunk_times
    update_s, warmup_s = loop.steady()
    steady = not math.isnan(warmup_s)  # some chunk was not a first run
    runio.atomic_write(
      run_dir / 'summary.json',
      json.dumps(
        dict(
          updates_done=u,
          updates=total,
          wall_s=wall,
          env_steps_this_call=steps,
          environment=runio.environment(programs.task(_task_at(config, max(u - 1, 0)))[0].env.impl),
          env_steps_per_s=steps / wall if wall > 0 else None,
          first_chunk_s=chunk_s[0][1] if chunk_s else None,
          warmup_s=round(warmup_s, 2) if steady else None,
          env_steps_per_s_after_first_chunk=per_update / update_s if steady else None,
          env_steps_per_s_per_seed_after_first_chunk=(
            config.ppo.horizon * config.ppo.actors / update_s if steady else None
          ),
          **(dict(training_settings=list(config.training_settings)) if config.settings else {}),
        ),
        indent=2,
      ),
    )
    plot_training(
      run_dir / 'metrics.csv',
      run_dir / 'training.png',
      config.ppo.horizon * config.ppo.actors,
      title=f'{config.name} {config.setting_label}',
    )
  return state, merged


def plot_training(csv_path: os.PathLike, png_path: os.PathLike, steps_per_update: int, title: str = '') -> None:
  """Learning curves of a run's metrics.csv against env steps (per seed), mean ± sd over
  seeds (per setting, with a ``setting`` column): the per-step reward and its r1/r2 parts,
  the episode return, the losses, the entropy, and the clip fraction and approx-KL.  Columns a
  run lacks are left out."""

  def panels(cols):
    have = lambda *names: [c for c in names if c in cols]
    return [
      ('reward per step', have('reward', 'info_r1', 'info_r2')),
      ('episode return', have('episode_return')),
      ('losses', have('policy_loss', 'value_loss')),
      ('policy entropy', have('entropy')),
      ('clip fraction, approx-KL', have('clip_fraction', 'approx_kl')),
    ]

  runio.plot_curves(
    csv_path,
    png_path,
    'update',
    'seed',
    panels,
    'env steps per seed',
    title,
    runs='seed(s)',
    x_of=lambda u: (u + 1) * steps_per_update,
    symlog=('losses',),
    group_col='setting',
  )


# ----------------------------------------------------------------------------- evaluation
def load_run(config: TrainConfig, run_dir: os.PathLike, programs: Optional[Programs] = None) -> ppo.TrainState:
  """The (seeds-stacked) TrainState of a run directory's checkpoint."""
  return _load(config, Programs(config) if programs is None else programs, pathlib.Path(run_dir))[1]


def load_policy(
  config: TrainConfig, run_dir: os.PathLike, programs: Optional[Programs] = None
) -> Tuple[Any, ppo.ObsStats, int]:
  """(net, obs_stats, update): the seeds-stacked policy of a run directory's checkpoint and the
  update it was saved after.  Only the policy is read (it precedes the physics state in a
  checkpoint), so a policy trained on one physics backend loads on the other (Warp on a GPU,
  the JAX backend on a CPU)."""
  run_dir = pathlib.Path(run_dir)
  u = runio.checkpoint_meta(run_dir)['update']
  tmpl = _state_template(config, Programs(config) if programs is None else programs, u)
  net, _, obs_stats = runio.load_tree(
    run_dir / 'checkpoint.msgpack', (tmpl.net, tmpl.opt_state, tmpl.obs_stats), prefix=True
  )
  return net, obs_stats, u


def initial_policy(config: TrainConfig, programs: Optional[Programs] = None) -> Tuple[Any, ppo.ObsStats]:
  """(net, obs_stats): the seeds-stacked untrained policies that a run of ``config`` starts
  from (update 0, the same weights as ``train``'s first state)."""
  _, tr, _ = (Programs(config) if programs is None else programs).task(_task_at(config, 0))
  return jax.vmap(tr.init_policy)(_seed_keys(config))
