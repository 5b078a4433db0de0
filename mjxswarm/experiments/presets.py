"""Every named experiment, in one registry (:data:`EXPERIMENTS`): a name, a kind (``evolve``
or ``train``), its settings and a config factory.  ``mjxswarm evolve NAME``, ``mjxswarm
train NAME``, ``mjxswarm info NAME`` and ``mjxswarm demo`` all look names up here, and a new
experiment is one :func:`register` call with a factory that returns an
:class:`~mjxswarm.evo.configs.EvolveConfig` or a :class:`~mjxswarm.rl.train.TrainConfig`.
Each thesis preset's factory lives in its chapter's module (``mjxswarm.experiments.ch3`` to
``ch7``, with the values and what is ours); this module holds the registry and the demo's
config (:func:`demo`).

``demo`` (ours) — one robot on the flat field evolves an open-loop sine gait (controller
``'sine'``) for the distance it walks along +x in 5 s; a (μ,λ)-ES with self-adaptive
step sizes (Ch4 Algorithm 2's strategy, step sizes scaled for the gait's 37 raw numbers),
λ = 16, μ = 4, 50 generations: a few minutes on a laptop CPU.

``ch4-exp0``, ``ch4-exp1`` -- Ch4 §4.3 (mjxswarm.experiments.ch4): Exp-0 in Env-0, one robot
on the flat field learns to walk along +x (settings 0-A, 0-B, 0-C); Exp-1 in Env-1, ten
robots in the corridor learn to walk and form a line (1-A: 0-C -> 1-A; 1-B: from a fresh
population, 1100 generations; 1-C: seeded, without fitness_2).  Elman 56-64-14, the
(μ,λ)-ES of Table 4.1, Table B.1, five trials.  ``seeded=False`` (``--init-from``): the
Exp-1 stage alone.

``ch7-line`` -- Ch7 line forming with PPO (mjxswarm.experiments.ch7): 10 robots aligned along
x with random headings on the flat field without walls, the block field of §7.5 for D′ and
for D″ after its switch, 5000-step episodes, reward setting A/B/C/D/D1 (D′)/D2 (D″), Table
B.2 PPO, 10 learning trials.  A comma list of A-D (``A,B,C,D``) trains those settings side
by side in one program.

``ch3-step`` -- Ch3 §3.2.4 (mjxswarm.experiments.ch3): the CPG controller evolved by the GA
of Table 3.1 in two phases, Env-1 (the corridor: walk along +x and form a line), then Env-2
(the 0.36 m step) from Env-1's final population, Table 3.2.  Settings A (all parts), B (no
oscillator), C (walking state only), D (one robot in Env-2); five trials.  ``env1-osc``,
``env1-no-osc``: the Env-1 phase alone; ``seeded=False`` (``--init-from``): Env-2 alone.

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
from typing import Any, Callable, Dict, Optional, Tuple, Union

from mjxswarm.sim import arenas, scene, sensors
from mjxswarm.evo import fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.experiments import ch3, ch4, ch5, ch6, ch7
from mjxswarm.rl import rewards
from mjxswarm.rl.train import TrainConfig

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
    ch4.ch4_exp0,
    ch4.EXP0_SETTINGS,
    '0-C',
    combinable=ch4.EXP0_SETTINGS,
    help='Ch4 Exp-0: one robot evolves a gait on the flat field (settings 0-A/0-B/0-C)',
  )
)
register(
  Experiment(
    'ch4-exp1',
    'evolve',
    ch4.ch4_exp1,
    ch4.EXP1_SETTINGS,
    '1-A',
    staged=True,
    help='Ch4 Exp-1: ten robots walk and form a line in the corridor (1-A/1-B/1-C)',
  )
)
register(
  Experiment(
    'ch3-step',
    'evolve',
    ch3.ch3_step,
    ch3.SETTINGS,
    'C',
    combinable=ch3.COMBINABLE,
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
    ch7.ch7_line,
    ch7.SETTINGS,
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
