"""Ch5: path formation between two lit target areas on rough terrain, by incremental
evolution (§5.1-5.4, Table 5.1, Eq 5.1-5.5, Fig 5.1-5.11).

:func:`ch5_path` builds the ``ch5-path`` preset: a preliminary stage in which one robot
learns to walk in Env-1 (fitness_1 only, K_2 = 0, §5.2.3), whose final population seeds the
path formation stages of one setting (20 robots, K_2 = 1):

* setting 1: 1000 generations in Env-1 (the flat square arena with the two targets);
* setting 2: 1000 generations in Env-2, (Δh, ω) = (0.2, 1.0);
* setting 3: 250 generations in Env-1, 250 in Env-2 (0.1, 1.0), 500 in Env-2 (0.2, 1.0),
  each stage continuing the previous one's population (environmental complexification).

Values from the thesis: 20 robots with random initial headings, T = 5000 steps (§5.1.1);
the omnidirectional camera with six sectors, each with a front-LED and a rear-LED channel,
the bottom IR also acting as the ground sensor, no compass (§5.1.2, layout ``'ch5'``, 55
inputs); Elman 55-32-14 without biases, 4002 weights (§5.2.1, Fig 5.4); the (μ, λ)-ES of
Table 5.1 with σ ∈ [0.0005, 0.15], σ0 ~ U(0.004, 0.006) (``strategies.es_params_ch5``), (c,
c') = (0.5, 2.5), G_max = 1000; five trials per setting (§5.3); K_2 = 1 (§5.3) and
K_2 fitness_2 ≫ K_1 fitness_1 (§5.2.3).  Table 5.1 prints μ = 192 and λ = 64, which a
(μ, λ)-ES cannot run (it needs μ < λ) and which contradicts §5.2.1 ("λ = 192 ... tripled
population size" from Ch4's λ = 64): here μ = 64, λ = 192.

Ours, where Ch5 is silent:

* K_1 = 100, a = 1.25, v_max = 0.024 m/step, α = 0.0144 (``fitness.Ch5Params`` gives the
  reasons): K_1 fitness_1 <= 100 · 0.024 ≈ 2.4 against tens to hundreds of arrivals.
* An entry counts only into the other target than the robot visited last
  (``Ch5Params.alternate`` = 1; ``--set fitness.alternate=0`` counts every entry), and a
  robot standing inside an area never counts again.
* The preliminary stage runs :data:`PRELIMINARY_GENERATIONS` = 1000 generations (Table
  5.1's G_max, as Ch4's Exp-0 before Exp-1), T = 5000, one robot at the arena's centre with
  a random heading, in Env-1 itself (§5.2.3: "a single robot ... in Env-1").
* Arena sizes (``arenas.TargetArena``): a 20 m square closed by 1 m walls, targets of
  radius 1.5 m centred at (±6, 0) with a landmark LED 0.3 m above each centre (Fig 5.1 has
  no numbers).  The 20 robots start in a 5 × 4 grid at 1 m spacing around the centre,
  midway between the targets.  Env-2 covers the whole square with the block field of
  ``arenas.Terrain`` (0.5 m blocks).  A landmark lights both colour channels of the sector
  it is in (``CameraConfig.landmark_channel``), so robots can tell it from a robot's LED.
* One evaluation per individual (M = 1, as Table B.1 for Ch4).
* Contact budgets: the defaults (``scene.ContactBudget``: 12 N + 8 = 248 contacts, 1232
  constraint rows for N = 20).  In the rough Env-2 scene (Δh 0.2 / 0.3, ω 1.0 / 1.5) with 20
  robots under random or tripod commands, C MuJoCo reached at most 132 contacts and 564
  rows in 600 control steps, MJX's JAX backend at most 53 live contacts of its 248 slots
  and no overflow flag in 300 steps (docs/results/ch5.md).

The flexibility test (§5.4, Fig 5.9) evaluates the best controller of each trial of each
setting 30 times on 10 terrains (:data:`FLEX_TERRAINS`: Δh ∈ {0, 0.1, 0.2, 0.3} × ω ∈
{0.5, 1.0, 1.5}, Δh = 0 once).  ``mjxswarm analyze evaluate --vary`` makes product sets
only, so the Δh = 0 terrain is one call (Env-1) and the 3 × 3 rough terrains another;
:func:`flexibility_table` joins their tables and adds the ``setting``, ``delta_h``,
``omega`` and ``terrain`` columns that ``analyze compare --group setting --by terrain``
(Kruskal–Wallis, Bonferroni-corrected Mann–Whitney U) and ``analyze figures`` need.
``analyze figures --recording R --last 500`` draws the last 500 steps of a recording (Fig 5.10, 5.11).
scripts/experiments/ch5_path.sh runs all of it.
"""

from __future__ import annotations

import os
import re
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from mjxswarm.analysis import table as table_lib
from mjxswarm.config import check_choice
from mjxswarm.evo import fitness, strategies
from mjxswarm.evo.configs import EvolveConfig, Stage
from mjxswarm.sim import arenas, scene, sensors

SETTINGS = ('1', '2', '3')
"""The thesis's path formation settings (§5.2.3)."""
PRELIMINARY = 'preliminary'
"""The setting that is the preliminary stage alone: one run whose final population P_G every
path setting starts from (``--init-from``), as §5.2.3 has it."""
PRESET_SETTINGS = SETTINGS + (PRELIMINARY,)
"""What ``mjxswarm evolve ch5-path --setting`` accepts."""
ROBOTS = 20  # §5.1.1: "a total of 20 robots"
STEPS = 5000  # §5.1.1: "The task period is set as 5000 timesteps"
TRIALS = 5  # §5.3: "five evolution trials are conducted for Setting 1 to Setting 3"
GENERATIONS = 1000  # Table 5.1 G_max
PRELIMINARY_GENERATIONS = 1000  # ours (module docstring)
PARENTS = 64  # μ (§5.2.1; Table 5.1 prints μ and λ swapped)
POPULATION = 192  # λ (§5.2.1: "λ = 192")
HIDDEN = 32  # §5.2.1, Fig 5.4: 55-32-14
WEIGHTS = 4002  # §5.2.1: "A total of 4002 synaptic weights are optimized"
EVALUATIONS = 1  # M (ours, Table B.1)
FLEX_EVALUATIONS = 30  # §5.4: "Each controller is evaluated 30 times"
TRAJECTORY_STEPS = 500  # §5.4, Fig 5.10: "trajectories are plotted for the last 500 timesteps"

ENV2 = (0.2, 1.0)
"""(Δh, ω) of Env-2 in settings 2 and 3 (§5.2.3)."""
STAGES = {
  '1': ((None, GENERATIONS),),
  '2': ((ENV2, GENERATIONS),),
  '3': ((None, 250), ((0.1, 1.0), 250), (ENV2, 500)),
}
"""Setting -> its path formation stages ((Δh, ω) or None for Env-1, generations), §5.2.3."""
FLEX_DELTA_H = (0.0, 0.1, 0.2, 0.3)
FLEX_OMEGA = (0.5, 1.0, 1.5)
FLEX_TERRAINS = ((0.0, None),) + tuple((dh, w) for dh in FLEX_DELTA_H[1:] for w in FLEX_OMEGA)
"""The 10 terrains of the flexibility test (§5.4): (Δh, ω), ω None where Δh = 0."""


def env1() -> arenas.TargetArena:
  """Env-1: the square arena with two target areas on a flat floor (Fig 5.1)."""
  return arenas.TargetArena()


def env2(delta_h: float, omega: float) -> arenas.TargetArena:
  """Env-2: the same arena whose floor is the block field of height span ``delta_h`` and
  frequency ``omega`` over the whole square (Fig 5.1, 5.2)."""
  side = arenas.TargetArena.side
  half = 0.5 * side
  return arenas.TargetArena(terrain=arenas.Terrain(delta_h=delta_h, omega=omega, region=(-half, half, -half, half)))


def terrain_label(delta_h: float, omega: Optional[float]) -> str:
  """``'dh=0.2 w=1'`` (``'dh=0'`` for the flat floor, where ω means nothing)."""
  return f'dh={delta_h:g}' if delta_h == 0 else f'dh={delta_h:g} w={omega:g}'


def _stage(name: str, arena: arenas.TargetArena, robots: int, generations: int, stage: str) -> Stage:
  return Stage(
    name=name,
    scene=scene.SceneConfig(arena=arena, robots=robots),
    fitness='ch5',
    fitness_params=fitness.ch5_params(stage),
    generations=generations,
    steps=STEPS,
    evaluations=EVALUATIONS,
    sensors=sensors.SensorConfig('ch5'),
  )


def preliminary_stage() -> Stage:
  """§5.2.3's preliminary evolution: one robot walks in Env-1 with fitness_1 only (K_2 = 0)."""
  return _stage('preliminary', env1(), 1, PRELIMINARY_GENERATIONS, 'preliminary')


def path_stages(setting: str) -> Tuple[Stage, ...]:
  """The path formation stages of ``setting`` (:data:`STAGES`), 20 robots, K_2 = 1."""
  if setting not in SETTINGS:
    raise ValueError(f'ch5-path --setting={setting!r}; allowed: {list(SETTINGS)}')
  out = []
  for terrain, generations in STAGES[setting]:
    if terrain is None:
      out.append(_stage('env1', env1(), ROBOTS, generations, 'path'))
    else:
      out.append(_stage(f'env2-dh{terrain[0]:g}-w{terrain[1]:g}', env2(*terrain), ROBOTS, generations, 'path'))
  return tuple(out)


def ch5_path(setting: str = '1', seeded: bool = True) -> EvolveConfig:
  """Ch5 setting 1/2/3 (module docstring): the preliminary stage, then the setting's stages.

  ``seeded=False`` drops the preliminary stage, for a run that brings its own population
  (``mjxswarm evolve ch5-path --setting 2 --init-from RUN_DIR``), so that the settings
  share one preliminary population P_G as §5.2.3 has them.  Setting :data:`PRELIMINARY` is
  that preliminary stage alone (also with ``seeded=False``, when it starts from a population
  of its own): the run whose final population the settings' ``--init-from`` names."""
  check_choice('ch5_path', 'setting', setting, list(PRESET_SETTINGS))
  if setting == PRELIMINARY:
    stages = (preliminary_stage(),)
  else:
    stages = path_stages(setting)
    if seeded:
      stages = (preliminary_stage(),) + stages
  config = EvolveConfig(
    name='ch5-path',
    stages=stages,
    controller='elman',
    controller_kwargs=(('n_hidden', HIDDEN),),
    strategy='es',
    population=POPULATION,
    parents=PARENTS,
    strategy_params=strategies.es_params_ch5(),
    trials=TRIALS,
  )
  if config.make_controller().genome_size != WEIGHTS:  # §5.2.1's count pins the network shape
    raise ValueError(
      f'ch5-path: the Elman network has {config.make_controller().genome_size} weights; §5.2.1 has {WEIGHTS}'
    )
  return config


# ----------------------------------------------------------------------------- analysis
PathLike = Union[str, os.PathLike]
_SETTING_LABEL = re.compile(r'setting([0-9]+)')


def flexibility_table(tables: Sequence[PathLike], out: Optional[PathLike] = None) -> table_lib.Table:
  """The flexibility test's tables (``analyze evaluate`` CSVs: the Δh = 0 call and the rough
  terrains' call) as one table with four more columns: ``setting`` (the number after
  ``setting`` in the controller label, e.g. ``OUT/flex/setting2.npy:4`` -> 2), ``delta_h``
  and ``omega`` (from a varied ``...terrain.delta_h`` / ``...terrain.omega`` column; 0 and
  NaN for a table without them, the flat floor) and ``terrain`` (:func:`terrain_label`).
  Written to ``out`` if given.  ValueError for a label without a setting or tables whose
  other columns differ."""
  parts = []
  for path in tables:
    t = table_lib.read_csv(path)
    n = table_lib.rows(t)
    if 'controller' not in t:
      raise ValueError(f'flexibility_table: {path} has no controller column; columns: {", ".join(t)}')
    settings = []
    for label in t['controller']:
      found = _SETTING_LABEL.findall(str(label))
      if not found:
        raise ValueError(
          f'flexibility_table: controller {label!r} of {path} names no setting; '
          'label the genome files setting1.npy, setting2.npy, ...'
        )
      settings.append(float(found[-1]))
    varied = {k: t.pop(k) for k in list(t) if k.endswith('terrain.delta_h') or k.endswith('terrain.omega')}
    dh = next((v for k, v in varied.items() if k.endswith('delta_h')), np.zeros(n))
    om = next((v for k, v in varied.items() if k.endswith('omega')), np.full(n, np.nan))
    dh, om = np.asarray(dh, np.float64), np.asarray(om, np.float64)
    om = np.where(dh == 0, np.nan, om)
    t['setting'] = np.asarray(settings)
    t['delta_h'] = dh
    t['omega'] = om
    t['terrain'] = np.asarray([terrain_label(a, b) for a, b in zip(dh, om)], dtype=str)
    parts.append(t)
  result = table_lib.concat(parts)
  if out is not None:
    table_lib.write_csv(out, result)
  return result
