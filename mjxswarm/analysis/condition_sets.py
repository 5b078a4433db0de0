"""Named sets of re-evaluation conditions, so that an analysis of the thesis is one command
(``mjxswarm analyze evaluate RUN --conditions ch3-ablation``):

* ``ch3-steps`` -- Ch3 §3.3 Fig 3.10/3.11, the flexibility test: the seven steps the best
  controller of setting C climbs, ``step1``..``step7``;
* ``ch3-ablation`` -- Ch3 §3.4 Table 3.3 and Fig 3.14: the sensor settings I–IX;
* ``ch3-alpha-beta`` -- Ch3 §3.4 Fig 3.12/3.13: I, α (camera off in the long region α before
  the step) and β (camera off in the short region β in front of it).

Every condition is a list of ``--set`` overrides of the evaluated stage (prefixed
``stage<k>.`` in a config of several stages), so it runs through the same
:class:`~mjxswarm.analysis.evaluate.Reevaluator` as ``--vary`` conditions; the sensor settings
differ only in ``sensors.mask.*`` and share one compiled program, each step compiles its own
(its scene differs).

Fig 3.10 gives steps 2 and 3 (0.45 and 0.54 m) and 6 and 7 (acute and obtuse faces) in words;
the rest is ours (:data:`STEPS`): the faces' angle (60° between the top and an acute face,
120° for an obtuse one; the text gives none) and steps 4 and 5, which the text calls
"advanced tasks" without defining them: the 0.36 m step in a corridor half as wide (2 m, at
most two robots abreast at the face) and twice as wide (8 m, the walls no longer gather the
swarm at the face).  The α/β boundary (:data:`BETA_LENGTH`) is ours too.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Dict, List, NamedTuple, Optional, Sequence, Tuple

from mjxswarm.analysis.evaluate import Condition
from mjxswarm.evo import configs
from mjxswarm.sim import arenas, sensors

FACE_ANGLE = 60.0
"""Degrees between the step's top and its face for steps 6 (acute) and 7 (obtuse: 180° − 60°);
ours, Fig 3.10 draws them without numbers (``arenas.Step.face_angle``)."""
NARROW_WIDTH = 2.0
"""Corridor width (m) of step 4 (ours): half the standard 4 m."""
WIDE_WIDTH = 8.0
"""Corridor width (m) of step 5 (ours): twice the standard 4 m."""
BETA_LENGTH = 1.5
"""Length (m) of region β, the stretch just before the step's face (Fig 3.12 draws β much
shorter than α; ours): the camera is off at x >= x_face − 1.5 m in setting β, at x below it in
α.  Env-2's robots start, and are re-placed after a climb, at x_face − replace_back = 10 m: in α,
3.5 m before β (ch3-step's start grid spans 9-11 m)."""


class Step(NamedTuple):
  """One step of Fig 3.10: its label, what it is, and its ``scene.*`` overrides."""

  label: str
  what: str
  overrides: Tuple[str, ...]


def _arena(height: float = 0.36, face: str = 'vertical', angle: float = FACE_ANGLE) -> Tuple[str, ...]:
  return (f'scene.arena.height={height:g}', f'scene.arena.face={face}', f'scene.arena.face_angle={angle:g}')


STEPS: Tuple[Step, ...] = (
  Step('step1', '0.36 m, vertical face (Env-2, Fig 3.10 step 1)', _arena()),
  Step('step2', '0.45 m (Fig 3.10 step 2)', _arena(0.45)),
  Step('step3', '0.54 m (Fig 3.10 step 3)', _arena(0.54)),
  # placement first: the start grid must fit the narrow corridor before it narrows
  Step(
    'step4',
    f'0.36 m in a {NARROW_WIDTH:g} m corridor (ours: Fig 3.10 step 4, an "advanced task")',
    ('scene.placement.columns=2', f'scene.arena.width={NARROW_WIDTH:g}') + _arena(),
  ),
  Step(
    'step5',
    f'0.36 m in a {WIDE_WIDTH:g} m corridor (ours: Fig 3.10 step 5, an "advanced task")',
    (f'scene.arena.width={WIDE_WIDTH:g}',) + _arena(),
  ),
  Step('step6', f'0.36 m, acute face ({FACE_ANGLE:g}°, ours; Fig 3.10 step 6)', _arena(face='acute')),
  Step('step7', f'0.36 m, obtuse face ({180 - FACE_ANGLE:g}°, ours; Fig 3.10 step 7)', _arena(face='obtuse')),
)

ABLATION = ('I', 'II', 'III', 'IV', 'V', 'VI', 'VII', 'VIII', 'IX')
"""Ch3 §3.4's sensor settings (``sensors.ablation``); I is the reference of Table 3.3."""
ALPHA_BETA = ('I', 'alpha', 'beta')


class ConditionSet(NamedTuple):
  """A named set: where the thesis has it, and its builder ``(config or None) -> conditions``."""

  name: str
  cite: str
  help: str
  build: Callable[[Optional[configs.EvolveConfig]], List[Condition]]


def _prefix(config: Optional[configs.EvolveConfig]) -> str:
  """The override prefix of the evaluated (last) stage: ``stage<k>.`` when there are several."""
  if config is None or len(config.stages) == 1:
    return ''
  return f'stage{len(config.stages) - 1}.'


def _step_arena(config: Optional[configs.EvolveConfig], name: str) -> Optional[arenas.Step]:
  """The evaluated stage's step arena (None without a config); a config without one is refused."""
  if config is None:
    return None
  arena = config.stages[-1].scene.arena
  if not isinstance(arena, arenas.Step):
    raise ValueError(
      f'--conditions {name}: the evaluated stage ({config.stages[-1].name}) has the {arena.name!r} arena; '
      'this set is for the step arena (ch3-step)'
    )
  return arena


def _steps(config: Optional[configs.EvolveConfig]) -> List[Condition]:
  _step_arena(config, 'ch3-steps')
  pre = _prefix(config)
  return [Condition(s.label, tuple(pre + o for o in s.overrides), (('step', s.label[4:]),)) for s in STEPS]


def mask_overrides(mask: sensors.SensorMask) -> Tuple[str, ...]:
  """``sensors.mask.<field>=<value>`` for every field of ``mask`` that differs from the default
  (all sensors on); ``camera_off_x`` as ``lo,hi``."""
  out = []
  for f in dataclasses.fields(sensors.SensorMask):
    value = getattr(mask, f.name)
    if value == f.default:
      continue
    if isinstance(value, bool):
      text = str(value).lower()
    elif isinstance(value, tuple):
      text = ','.join(repr(float(v)) for v in value)  # every digit: the region is exact
    else:
      text = str(value)
    out.append(f'sensors.mask.{f.name}={text}')
  return tuple(out)


def split_x(config: Optional[configs.EvolveConfig]) -> float:
  """The α/β boundary: ``BETA_LENGTH`` before the evaluated step's face (13.5 m for the standard
  step; the standard step without a config)."""
  arena = _step_arena(config, 'ch3-alpha-beta') or arenas.Step()
  return arena.face_front - BETA_LENGTH


def _masks(settings: Sequence[str], config: Optional[configs.EvolveConfig]) -> List[Condition]:
  pre = _prefix(config)
  x = split_x(config) if any(s in ('alpha', 'beta') for s in settings) else 12.0
  out = []
  for s in settings:
    # 'I' has no overrides: the config's own sensors, all on in every preset
    overrides = tuple(pre + o for o in mask_overrides(sensors.ablation(s, split_x=x)))
    out.append(Condition(s, overrides, (('sensors', s),)))
  return out


SETS: Dict[str, ConditionSet] = {
  s.name: s
  for s in (
    ConditionSet(
      'ch3-steps',
      'Ch3 §3.3, Fig 3.10-3.11',
      'the seven steps of the flexibility test (step1..step7)',
      _steps,
    ),
    ConditionSet(
      'ch3-ablation',
      'Ch3 §3.4, Table 3.3, Fig 3.14',
      'the sensor settings I-IX (reference I)',
      lambda config: _masks(ABLATION, config),
    ),
    ConditionSet(
      'ch3-alpha-beta',
      'Ch3 §3.4, Fig 3.12-3.13',
      'sensor settings I, alpha (camera off in region alpha) and beta (camera off in region beta)',
      lambda config: _masks(ALPHA_BETA, config),
    ),
  )
}
NAMES = tuple(SETS)


def condition_set(name: str, config: Optional[configs.EvolveConfig] = None) -> List[Condition]:
  """The conditions of set ``name`` for ``config`` (its last stage is the one evaluated; None:
  a one-stage step config).  Raises ValueError for an unknown name (listing :data:`NAMES`),
  for a step set on a config without a step arena, and for a condition whose overrides the
  config refuses, before anything is compiled."""
  if name not in SETS:
    raise ValueError(f'--conditions {name!r}: unknown condition set; allowed: {list(NAMES)}')
  conds = SETS[name].build(config)
  if config is not None:
    for c in conds:
      try:
        configs.apply_overrides(config, list(c.overrides))
      except ValueError as e:
        raise ValueError(f'--conditions {name}, condition {c.label!r}: {e}') from None
  return conds


def combine(named: Sequence[Condition], other: Sequence[Condition]) -> List[Condition]:
  """Every condition of ``named`` with every one of ``other`` (``evaluate.conditions(vary,
  fixed)``): ``other``'s overrides (fixed, then varied) before the named condition's, the label
  ``'NAMED OTHER'`` (``'NAMED'`` when ``other`` varies nothing) and the value columns of both."""
  out = []
  for o in other:
    for n in named:
      label = f'{n.label} {o.label}' if o.values else n.label
      out.append(Condition(label, tuple(o.overrides) + tuple(n.overrides), tuple(n.values) + tuple(o.values)))
  return out


def describe() -> List[Dict[str, str]]:
  """One line per set (``name``, ``cite``, ``help``), for ``--help`` and the docs."""
  return [dict(name=s.name, cite=s.cite, help=s.help) for s in SETS.values()]


__all__ = [
  'ABLATION',
  'ALPHA_BETA',
  'BETA_LENGTH',
  'FACE_ANGLE',
  'NAMES',
  'NARROW_WIDTH',
  'SETS',
  'STEPS',
  'WIDE_WIDTH',
  'ConditionSet',
  'Step',
  'combine',
  'condition_set',
  'describe',
  'mask_overrides',
  'split_x',
]
