"""Every named experiment, in one registry (:data:`EXPERIMENTS`): a name, a kind (``evolve``
or ``train``), its settings and a config factory.  ``mjxswarm evolve NAME``, ``mjxswarm
train NAME``, ``mjxswarm info NAME`` and ``mjxswarm demo`` all look names up here, and a new
experiment is one :func:`register` call with a factory that returns an
:class:`~mjxswarm.evo.configs.EvolveConfig` or a :class:`~mjxswarm.rl.train.TrainConfig`.

``demo`` (ours) — one robot on the flat field evolves an open-loop sine gait (controller
``'sine'``) for the distance it walks along +x in 5 s; a (μ,λ)-ES with self-adaptive
step sizes (Ch4 Algorithm 2's strategy, step sizes scaled for the gait's 37 raw numbers),
λ = 16, μ = 4, 50 generations: a few minutes on a laptop CPU.

``ch4-exp0`` — Ch4 Exp-0 in Env-0: one robot on the flat field learns to walk along +x
(settings 0-A, 0-B, 0-C: fitness_1 = f1; f1 δ1 δ2; f1 δ1 δ2 · g).  ``ch4-exp1`` — Ch4 Exp-1
in Env-1: ten robots in the corridor learn to walk and form a line (1-A: seeded with 0-C's
evolved population, i.e. the two stages 0-C -> 1-A; 1-B: the same from a fresh population,
for 1100 generations, "to equalize the computational cost" with 1-A/1-C's 1000 one-robot
generations of 0-C, worth 100 of ten robots, before their 1000 (§4.3.2); 1-C: seeded,
without fitness_2).  Values: Table 4.1 ((μ, λ) = (20, 64), σ0 = 0.005,
σ ∈ [0.0005, 0.15], (c, c') = (0.5, 2.5), G_max = 1000) and Table B.1 (T = 5000, M = 1, the
fitness constants, in mjxswarm.evo.fitness.ch4_params).  Five trials per setting (Fig 4.4).
Ours: in Env-0 the robot starts facing +x (the thesis: it "is evolved to walk in a direction
along the x-axis"); in Env-1 robots start in a grid at random headings (Ch3/Ch4 Env-1).

``ch7-line`` — Ch7 line forming with PPO: 10 robots aligned along x with random headings on
the flat field without walls (§7.2.1 and Fig 7.1 describe none; §7.5 calls it "the flat
field"), the block field of §7.5 for D′ and for D″ after its switch, 5000-step episodes,
reward setting A/B/C/D/D1 (D′)/D2 (D″), Table B.2 PPO, 10 learning trials.  The block
region is §7.5's {−30 ≤ x ≤ 30, −10 ≤ y ≤ 150} with its axes turned to our direction of
travel (+x): 160 m long from 10 m behind the start, 60 m wide, so that the 120 m an episode
can cover at v_max = 0.024 m/step (Table B.3) lies on the blocks (docs/results/ch7.md).  A
comma list of A-D (``A,B,C,D``) trains those settings side by side in one program, 10 trials
each (``TrainConfig.settings``).

``ch3-step`` -- Ch3 §3.2.4: the CPG controller (``'cpg'``, a 56->14 perceptron times a tripod
oscillator, inside the walking/bridge state machine) evolved by the GA of Table 3.1 in two
phases: Env-1 (the corridor, no step: walk along +x and form a line), then Env-2 (the
0.36 m step, re-placement 5 m in front of the face after a climb, smaller heading spread)
from Env-1's final population, with Table 3.2's two columns (``fitness.ch3_params``) and
M = 1 / 3.  Settings A (all parts), B (no oscillator, in both phases: its Env-1 population
is evolved without it), C (walking state only), D (one robot in Env-2); five trials.

``ch6-step`` -- Ch6 §6.1-6.3 (mjxswarm.experiments.ch6): Ch4 Exp-0 0-C and Exp-1 1-A, then
ten robots with the thick shell climb the acute 0.36 m step (re-placed 5 m in front of it
after a climb), Elman 56-64-14, (μ,λ)-ES with (64, 192), T 5000, M 1, ten trials, the Ch6
fitness (mjxswarm.evo.fitness.ch6: K_3 fitness_3 ≫ K_1 fitness_1, K_2 fitness_2) with the
measurement factors Σ, M_kp, M_pn2, M_pn3, M_to (Eq 6.1-6.5) as logged terms; settings: the
step face (acute is Ch6's).  ``seeded=False`` (``--init-from``): the step stage alone.

``ch5-path`` -- Ch5 §5.1-5.3 (mjxswarm.experiments.ch5): path formation between two lit target
areas.  A preliminary stage (one robot walks in Env-1, K_2 = 0) seeds the 20-robot stages of
setting 1 (Env-1, the flat square arena, 1000 generations), 2 (Env-2, blocks (Δh, ω) = (0.2,
1.0), 1000) or 3 (Env-1 250, Env-2 (0.1, 1.0) 250, Env-2 (0.2, 1.0) 500, each from the one
before); omnidirectional camera, ground sensor, no compass (55 inputs), Elman 55-32-14 (4002
weights), (μ,λ)-ES with (64, 192) and σ0 ~ U(0.004, 0.006) (Table 5.1 prints μ and λ
swapped), T 5000, five trials, Eq 5.1-5.5.  ``seeded=False`` (``--init-from``): the
setting's stages alone; setting ``preliminary``: the preliminary stage alone, the run whose
population P_G the three settings start from.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any, Callable, Dict, Optional, Tuple, Union

from mjxswarm.sim import arenas, robot, scene, sensors
from mjxswarm.evo import configs, controllers, fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.experiments import ch5
from mjxswarm.experiments import ch6
from mjxswarm.rl import ppo, rewards, swarm_env, train
from mjxswarm.rl.train import TrainConfig

CH4_EXP0_SETTINGS = ('0-A', '0-B', '0-C')
CH4_EXP1_SETTINGS = ('1-A', '1-B', '1-C')
GENERATIONS = 1000  # Table 4.1 G_max
GENERATIONS_1B = 1100  # §4.3.2: 1-B "is conducted until 1100 generation to equalize the computational cost"
STEPS = 5000  # Table B.1 T (166 s)
TRIALS = 5  # Ch4 Fig 4.4: five trials


def _exp0_stage(setting: str) -> Stage:
  placement = scene.Placement(layout='grid', heading=0.0, heading_spread=0.0, jitter=0.0)
  return Stage(
    name=f'exp0-{setting}',
    scene=scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement),
    fitness='ch4',
    fitness_params=fitness.ch4_params(setting),
    generations=GENERATIONS,
    steps=STEPS,
    evaluations=1,
    sensors=sensors.SensorConfig('ch4'),
  )


def _exp1_stage(setting: str) -> Stage:
  return Stage(
    name=f'exp1-{setting}',
    scene=scene.SceneConfig(arena=arenas.Corridor(), robots=10),
    fitness='ch4',
    fitness_params=fitness.ch4_params(setting),
    generations=GENERATIONS,
    steps=STEPS,
    evaluations=1,
    sensors=sensors.SensorConfig('ch4'),
  )


def _ch4(name: str, stages) -> EvolveConfig:
  return EvolveConfig(
    name=name,
    stages=tuple(stages),
    controller='elman',
    controller_kwargs=(('n_hidden', 64),),
    strategy='es',
    population=64,
    parents=20,
    strategy_params=strategies.es_params_ch4(),
    trials=TRIALS,
  )


def ch4_exp0(setting: str = '0-C') -> EvolveConfig:
  """Ch4 Exp-0 (one robot, flat field, K_2 = 0).  A comma list (``'0-A,0-B,0-C'``): those
  settings as one program (:func:`settings_together`: a paired sweep of ``use_deltas`` and
  ``use_gate``), 5 trials each in the order listed."""
  if isinstance(setting, str) and ',' in setting:
    return settings_together('ch4-exp0', setting, CH4_EXP0_SETTINGS, ch4_exp0, TRIALS)
  if setting not in CH4_EXP0_SETTINGS:
    raise ValueError(f'ch4-exp0 --setting={setting!r}; allowed: {list(CH4_EXP0_SETTINGS)}')
  return _ch4('ch4-exp0', [_exp0_stage(setting)])


def ch4_exp1(setting: str = '1-A', seeded: bool = True) -> EvolveConfig:
  """Ch4 Exp-1 (ten robots, corridor).  1-A and 1-C run 0-C first and continue from its
  population unless ``seeded=False`` (then the caller supplies the population, e.g.
  ``mjxswarm evolve ch4-exp1 --init-from RUN_DIR``); 1-B always starts fresh and runs 1100
  generations (§4.3.2)."""
  if setting not in CH4_EXP1_SETTINGS:
    raise ValueError(f'ch4-exp1 --setting={setting!r}; allowed: {list(CH4_EXP1_SETTINGS)}')
  stages = [_exp1_stage(setting)]
  if setting == '1-B':
    stages = [dataclasses.replace(stages[0], generations=GENERATIONS_1B)]
  elif seeded:
    stages.insert(0, _exp0_stage('0-C'))
  return _ch4('ch4-exp1', stages)


CH3_SETTINGS = ('A', 'B', 'C', 'D', 'env1-osc', 'env1-no-osc')
CH3_ENV1_SETTINGS = {'env1-osc': 'A', 'env1-no-osc': 'B'}
"""The Env-1 phase alone, with the oscillator (the population §3.2.4 gives A, C and D) or
without it (B's), each the controller of the setting it stands for."""
CH3_GENERATIONS = 1000  # Table 3.1 total generations (each phase, ours: see ch3_step)
CH3_POPULATION = 50  # Table 3.1 population size
CH3_TOURNAMENT = 2  # Table 3.1 tournament size
CH3_ELITE = 1  # Table 3.1 elite size
CH3_SIGMA = 0.02  # Table 3.1 scaling parameter σ (Eq 3.1)
CH3_STEPS = {'env1': 1000, 'env2': 800}  # Table 3.2 timesteps per generation T
CH3_EVALUATIONS = {'env1': 1, 'env2': 3}  # Table 3.2 M
CH3_ROBOTS = 10  # Table 3.2 N_r
CH3_TRIALS = 5  # §3.2.4: "Five trials are performed for each setting"
CH3_HEADING_SPREAD = {'env1': math.pi, 'env2': math.pi / 4}
"""Start headings uniform in ± spread (rad).  Env-1: "a random direction" (§3.1.1); Env-2: "a
smaller variance compared with Env-1" with no number, π/4 is ours (the step arena's default)."""
CH3_ROBOT = robot.RobotConfig(joint_range='narrow', carapace=robot.CARAPACE_CLIMB)
"""Ch3's robot: the ``narrow`` joint ranges of Fig 3.3, with the carapace (ours) that makes two
robots side by side a floor a climber stands on (docs/climbing.md: on bare shells a climber
lies on its belly between the stones and never gets up the step)."""


def _ch3_stage(env: str, setting: str) -> Stage:
  """One phase of a Ch3 setting: ``env`` ``'env1'`` (corridor) or ``'env2'`` (step)."""
  robots = controllers.ch3_setting(setting).robots if env == 'env2' else CH3_ROBOTS
  arena = arenas.Corridor() if env == 'env1' else arenas.Step()
  placement = dataclasses.replace(scene.default_placement(arena, robots), heading_spread=CH3_HEADING_SPREAD[env])
  if env == 'env2':  # start on the re-placement line, 5 m before the face (ch3_step's docstring)
    placement = dataclasses.replace(placement, origin=(arena.x_face - arena.replace_back, placement.origin[1]))
  params = fitness.ch3_params(env)  # Table 3.2 as printed, for D's one robot too (docstring)
  return Stage(
    name=f'{env}-{"no-osc" if setting == "B" else "osc"}' if env == 'env1' else f'env2-{setting}',
    scene=scene.SceneConfig(arena=arena, robots=robots, robot=CH3_ROBOT, placement=placement),
    fitness='ch3',
    fitness_params=params,
    generations=CH3_GENERATIONS,
    steps=CH3_STEPS[env],
    evaluations=CH3_EVALUATIONS[env],
    sensors=sensors.SensorConfig('ch3'),
  )


def ch3_step(setting: str = 'C', seeded: bool = True) -> EvolveConfig:
  """Ch3 §3.2.4 setting A/B/C/D: Env-1, then Env-2 from Env-1's final population.

  ``seeded=False`` drops the Env-1 stage, for a run that brings its own population
  (``mjxswarm evolve ch3-step --setting C --init-from RUN_DIR``): A, C and D then share
  one Env-1 run, as §3.2.4 has them ("Controllers with the oscillator evolved in Env-1 are
  used as the initial population at setting A, C, and D").  Settings ``env1-osc`` and
  ``env1-no-osc`` are that Env-1 phase alone (with A's and B's controller), so that::

      mjxswarm evolve ch3-step --setting env1-osc --out runs/ch3-env1
      mjxswarm evolve ch3-step --setting C --init-from runs/ch3-env1 --out runs/ch3-C

  Values: Table 3.1 (G 1000, population 50, tournament 2, elite 1, σ 0.02) and Table 3.2
  (Env-1 / Env-2: T 1000 / 800, N_r 10, c1 1, c2 9.895e-2, α 0.5, S 45, I 20 / 12.5,
  x_step 16.5, K1 50, K2 2e-3 / 4e-4, K3 0 / 3, M 1 / 3).  Ours, where Ch3 is silent:

  * G = 1000 in each phase: Table 3.1's one "total generations" for a GA run in each
    environment (Figs 3.5 and 3.7 each plot one phase's best fitness).
  * Env-1 is the closed corridor (``arenas.Corridor``, x_end = 45 m = S), Env-2 the same
    corridor with the step (``arenas.Step``: face at 15 m, x_step 16.5, re-placement at
    10 m); Fig 3.1 shows both without sizes.
  * Env-2's start grid is centred on the re-placement line, ``x_face - replace_back`` = 10 m
    ("5 m in front of the step", §3.1.1), so its rows are 4-6 m from the face; Env-1's is at
    the corridor's start.  From there (15 m from the face) no robot could reach the face in
    T = 800 steps (26.7 s): the Ch3 oscillator at full amplitude (every perceptron output 1)
    walks about 0.5 m/s on this robot, at most 13 m in T (docs/results/ch3.md).
  * The controller is the setting's in both phases (``controllers.ch3_setting``): the
    genome is the perceptron alone, so B's Env-1 population is evolved without the
    oscillator and A, C, D's with it (§3.2.4); C's Env-1 phase also runs without the bridge
    state, which on the flat field only freezes a robot that another one stands on.
  * D: the Env-1 phase has Table 3.2's 10 robots (the population A and C start from),
    Env-2 one robot with Table 3.2's values as printed.  c2 cancels the start value of Eq
    3.2's sum over N_r = 10 robots; one robot's sum is a tenth of it, so with the printed c2
    D's fitness_1 stays 0 and only fitness_2 and fitness_3 drive it.  Scaling c2 by N_r / 10
    (``--set stage1.fitness.c2=9.895e-3``) is a labelled extra, not the thesis's setting.
  * Start headings :data:`CH3_HEADING_SPREAD`; the robot :data:`CH3_ROBOT`; x_t and the δ1,
    δ2 constants as ``fitness.Ch3Params`` documents.
  """
  if isinstance(setting, str) and ',' in setting:
    return settings_together('ch3-step', setting, CH3_SETTINGS, lambda n: ch3_step(n, seeded), CH3_TRIALS)
  if setting not in CH3_SETTINGS:
    raise ValueError(f'ch3-step --setting={setting!r}; allowed: {list(CH3_SETTINGS)}')
  if setting in CH3_ENV1_SETTINGS:
    setting = CH3_ENV1_SETTINGS[setting]
    stages = [_ch3_stage('env1', setting)]
  else:
    stages = [_ch3_stage('env2', setting)]
    if seeded:
      stages.insert(0, _ch3_stage('env1', setting))
  cpg = controllers.ch3_setting(setting).controller
  return EvolveConfig(
    name='ch3-step',
    stages=tuple(stages),
    controller='cpg',
    controller_kwargs=(('use_oscillator', cpg.use_oscillator), ('use_bridge', cpg.use_bridge)),
    strategy='ga',
    population=CH3_POPULATION,
    tournament=CH3_TOURNAMENT,
    elite=CH3_ELITE,
    strategy_params=strategies.GAParams(sigma=CH3_SIGMA),
    trials=CH3_TRIALS,
  )


CH3_COMBINABLE = ('A', 'C')
"""The Ch3 settings that run side by side in one program (``--setting A,C``): the same scene,
the same Env-1 population, and controllers that differ only in a switch (``use_bridge``); B
has its own Env-1 population and controller, D one robot."""


def settings_together(
  preset: str, setting: str, allowed: Tuple[str, ...], make: Callable[[str], EvolveConfig], trials: int
) -> EvolveConfig:
  """A comma list of a preset's settings (``'A,C'``) as one program: a paired sweep of what
  tells their configs apart -- fitness params (``fitness.<field>``, ``stage<k>.fitness.<field>``
  with several stages) and controller switches (``controller.<name>``) -- with ``trials``
  trials per setting in the order listed.  The sweep is derived from the settings' own
  configs (``make(name)``) and checked: every trial's config (``configs.trial_config``) must be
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
  if any(plain(configs.trial_config(together, i * trials)) != plain(m) for i, m in enumerate(made)):
    raise refused
  return together


def _joined_name(names) -> str:
  """``['env2-A', 'env2-C']`` -> ``'env2-A,C'``: the shared prefix, then each one's rest."""
  if len(set(names)) == 1:
    return names[0]
  head = os.path.commonprefix(list(names))
  return head + ','.join(n[len(head) :] for n in names)


CH7_SETTINGS = rewards.SETTINGS


def ch7_line(setting: str = 'D') -> TrainConfig:
  """Ch7 line forming (PPO): reward setting A/B/C/D on the flat field, D1 (D′) on the block
  field, D2 (D″: flat, then the block field after 70 episodes), no walls (module docstring),
  Table B.2 PPO, 10 learning trials.  A comma list of A-D (``'A,B,C,D'``): those settings side
  by side in one program, 10 trials each (``TrainConfig.settings``)."""
  if isinstance(setting, str) and ',' in setting:
    settings = train.split_settings(setting)
    train.check_settings('ch7-line --setting', settings, shown=repr(setting))
    task = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'flat'), setting=settings[0])
    return TrainConfig(name='ch7-line', task=task, ppo=ppo.PPOConfig(auto_reset=False), seeds=10, settings=settings)
  if setting not in CH7_SETTINGS:
    raise ValueError(f'ch7-line --setting={setting!r}; allowed: {list(CH7_SETTINGS)}')
  task = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'rough' if setting == 'D1' else 'flat'), setting=setting)
  rough = swarm_env.SwarmTask(scene=swarm_env.ch7_scene(10, 'rough'), setting=setting) if setting == 'D2' else None
  return TrainConfig(name='ch7-line', task=task, ppo=ppo.PPOConfig(auto_reset=False), seeds=10, rough_task=rough)


DEMO_GENERATIONS = 50
DEMO_STEPS = 150  # 5 s at 30 Hz


def demo() -> EvolveConfig:
  """The built-in demo (ours): a sine gait evolved for distance along +x, one robot, flat."""
  placement = scene.Placement(layout='grid', heading=0.0, heading_spread=0.0, jitter=0.0)
  stage = Stage(
    name='demo',
    scene=scene.SceneConfig(arena=arenas.Flat(), robots=1, placement=placement),
    fitness='distance',
    fitness_params=fitness.DistanceParams(),
    generations=DEMO_GENERATIONS,
    steps=DEMO_STEPS,
    evaluations=1,
    sensors=sensors.SensorConfig('ch4'),
  )
  # Step sizes for raw gait numbers of order 1 (Table 4.1's 0.005 suits network weights).
  es = strategies.ESParams(sigma_init=0.3, sigma_min=0.01, sigma_max=1.0)
  return EvolveConfig(
    name='demo',
    stages=(stage,),
    controller='sine',
    controller_kwargs=(),
    strategy='es',
    population=16,
    parents=4,
    strategy_params=es,
    trials=1,
    chunk=5,
  )


# ----------------------------------------------------------------------------- registry
KINDS = ('evolve', 'train')


@dataclasses.dataclass(frozen=True)
class Experiment:
  """One named experiment.

  Attributes:
    name: the CLI name (``ch4-exp0``).
    kind: ``'evolve'`` (factory returns an EvolveConfig) or ``'train'`` (a TrainConfig).
    factory: ``factory()`` or, with ``settings``, ``factory(setting)`` -> config; with
      ``staged``, it also takes ``seeded=`` (whether the seeding stages are included), with
      settings or without.
    settings: allowed settings (empty: none); ``default`` the one used when none is given.
    combinable: settings that may also be given as a comma list (``A,B,C,D``), trained side by
      side in one program; the factory takes the list and checks it.
    staged: the factory takes ``seeded``.
    help: one line for ``mjxswarm info --list``.
  """

  name: str
  kind: str
  factory: Callable[..., Any]
  settings: Tuple[str, ...] = ()
  default: Optional[str] = None
  combinable: Tuple[str, ...] = ()
  staged: bool = False
  help: str = ''

  def __post_init__(self):
    if self.kind not in KINDS:
      raise ValueError(f'Experiment({self.name}).kind={self.kind!r}; allowed: {list(KINDS)}')
    if self.settings and self.default not in self.settings:
      raise ValueError(f'Experiment({self.name}).default={self.default!r}; allowed: {list(self.settings)}')
    if not self.settings and self.default is not None:
      raise ValueError(f'Experiment({self.name}).default={self.default!r}; it has no settings')

  def make(self, setting: Optional[str] = None, seeded: bool = True) -> Union[EvolveConfig, TrainConfig]:
    """The config of ``setting`` (the default if None); ``seeded`` as in :func:`preset`."""
    if not self.settings:
      if setting is not None:
        raise ValueError(f'{self.name} --setting={setting!r}; {self.name} has no settings')
      return self.factory(seeded=seeded) if self.staged else self.factory()
    setting = self.default if setting is None else setting
    if self.combinable and isinstance(setting, str) and ',' in setting:
      return self.factory(setting, seeded=seeded) if self.staged else self.factory(setting)
    if setting not in self.settings:
      raise ValueError(f'{self.name} --setting={setting!r}; allowed: {list(self.settings)}')
    return self.factory(setting, seeded=seeded) if self.staged else self.factory(setting)


EXPERIMENTS: Dict[str, Experiment] = {}
"""Name -> :class:`Experiment`; filled by :func:`register`."""


def register(experiment: Experiment) -> Experiment:
  """Adds ``experiment`` (a name is registered once and must not be an arena's)."""
  if experiment.name in arenas.ARENAS:
    raise ValueError(f'register: {experiment.name!r} is an arena name; arenas: {sorted(arenas.ARENAS)}')
  if experiment.name in EXPERIMENTS and EXPERIMENTS[experiment.name] != experiment:
    raise ValueError(f'register: experiment {experiment.name!r} is already registered')
  EXPERIMENTS[experiment.name] = experiment
  return experiment


register(
  Experiment(
    'demo', 'evolve', demo, help='one robot evolves an open-loop sine gait on the flat field (minutes on a CPU)'
  )
)
register(
  Experiment(
    'ch4-exp0',
    'evolve',
    ch4_exp0,
    CH4_EXP0_SETTINGS,
    '0-C',
    combinable=CH4_EXP0_SETTINGS,
    help='Ch4 Exp-0: one robot evolves a gait on the flat field (settings 0-A/0-B/0-C)',
  )
)
register(
  Experiment(
    'ch4-exp1',
    'evolve',
    ch4_exp1,
    CH4_EXP1_SETTINGS,
    '1-A',
    staged=True,
    help='Ch4 Exp-1: ten robots walk and form a line in the corridor (1-A/1-B/1-C)',
  )
)
register(
  Experiment(
    'ch3-step',
    'evolve',
    ch3_step,
    CH3_SETTINGS,
    'C',
    combinable=CH3_COMBINABLE,
    staged=True,
    help='Ch3: GA-evolved CPG controllers, ten robots walk in the corridor, then climb the 0.36 m step over each other (A/B/C/D; env1-osc/env1-no-osc: Env-1 alone)',
  )
)
register(
  Experiment(
    'ch6-step',
    'evolve',
    ch6.ch6_step,
    ch6.FACES,
    'acute',
    staged=True,
    help='Ch6: from the Ch4 line (0-C, 1-A), ten thick-shell robots climb the acute step; factors Σ, M_kp, M_pn2, M_pn3, M_to',
  )
)
register(
  Experiment(
    'ch5-path',
    'evolve',
    ch5.ch5_path,
    ch5.PRESET_SETTINGS,
    '1',
    staged=True,
    help='Ch5: 20 robots form a path between two lit targets, flat (1), rough (2) or flat -> rough (3); preliminary: the one-robot walking stage alone, whose population the settings share',
  )
)
register(
  Experiment(
    'ch7-line',
    'train',
    ch7_line,
    CH7_SETTINGS,
    'D',
    combinable=rewards.FLAT_SETTINGS,
    help='Ch7: PPO, ten robots walk along x and form a line on a field without walls (reward settings A/B/C/D/D1/D2)',
  )
)


def get(name: str, kind: Optional[str] = None) -> Experiment:
  """The experiment ``name`` (of ``kind`` if given); ``ValueError`` names the allowed ones."""
  allowed = sorted(n for n, e in EXPERIMENTS.items() if kind is None or e.kind == kind)
  if name not in allowed:
    other = EXPERIMENTS[name].kind if name in EXPERIMENTS else None
    what = f'preset {name!r} is for `mjxswarm {other}`' if other else f'unknown preset {name!r}'
    raise ValueError(f'{what}; allowed: {allowed}' + (f' ({kind} presets)' if kind else ''))
  return EXPERIMENTS[name]


def preset(name: str, setting: Optional[str] = None, seeded: bool = True) -> Union[EvolveConfig, TrainConfig]:
  """The config of preset ``name`` (its default setting if ``setting`` is None).
  ``seeded=False``: a staged preset (ch4-exp1 1-A/1-C) without its first stage, for a run
  that brings its own population (``--init-from``); other presets are unaffected."""
  return get(name).make(setting, seeded=seeded)
