"""How a run's configuration was made: a preset, its setting and the command line's overrides,
stored beside the run as ``recipe.json`` so that an analysis can rebuild the exact config
(``config.json`` holds the run's facts, not every scene field).

    r = Recipe('evolve', 'ch4-exp1', '1-A', overrides=('steps=1000',), trials=5)
    config = r.config()                 # the EvolveConfig the run used
    r.save(run_dir);  Recipe.load(run_dir).config(['evaluations=4'])
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from typing import Any, Optional, Sequence, Tuple

from mjxswarm import runio
from mjxswarm.experiments import presets

FILE = 'recipe.json'
KINDS = ('evolve', 'train')


@dataclasses.dataclass(frozen=True)
class Recipe:
  """A preset plus overrides (see ``mjxswarm evolve --help`` / ``mjxswarm train --help``).

  Attributes:
    kind: ``'evolve'`` or ``'train'``.
    preset, setting: the registry name and its setting (None: the preset's default).
    overrides: ``--set`` items, in order.
    sweep: ``--sweep`` items ``KEY=V1,V2,...`` (evolve).
    trials: ``--trials`` (evolve) or ``--seeds`` (train); None keeps the preset's.
    seeded: whether the preset's seeding stages run (False for a run begun from
      ``--init-genome`` / ``--init-from``, which starts at the later stages).
  """

  kind: str
  preset: str
  setting: Optional[str] = None
  overrides: Tuple[str, ...] = ()
  sweep: Tuple[str, ...] = ()
  trials: Optional[int] = None
  seeded: bool = True

  def __post_init__(self):
    if self.kind not in KINDS:
      raise ValueError(f'Recipe.kind={self.kind!r}; allowed: {list(KINDS)}')
    presets.get(self.preset, self.kind)
    object.__setattr__(self, 'overrides', tuple(self.overrides))
    object.__setattr__(self, 'sweep', tuple(self.sweep))

  def config(self, extra: Sequence[str] = ()) -> Any:
    """The config this recipe makes, with ``extra`` overrides after its own."""
    made = presets.preset(self.preset, self.setting, seeded=self.seeded)
    items = list(self.overrides) + list(extra)
    if self.kind == 'train':
      from mjxswarm.rl import train  # pylint: disable=import-outside-toplevel

      if self.trials is not None:
        made = dataclasses.replace(made, seeds=self.trials)
      return train.apply_overrides(made, items)
    from mjxswarm.evo import configs  # pylint: disable=import-outside-toplevel

    if self.trials is not None:  # per point of the preset's own sweep (ch3-step --setting A,C)
      made = dataclasses.replace(made, trials=self.trials * math.prod(len(v) for _, v in made.sweep))
    made = configs.apply_overrides(made, items)
    if self.sweep:  # after the preset's own sweep points, a product with them
      sweep = parse_sweep(self.sweep)
      made = dataclasses.replace(
        made, sweep=made.sweep + sweep, trials=made.trials * math.prod(len(v) for _, v in sweep)
      )
    return made

  def save(self, run_dir: os.PathLike, resume: bool = False) -> pathlib.Path:
    """Writes ``run_dir/recipe.json`` (creating the folder): the first write into a run
    directory, before anything compiles.  A resumed run keeps the recipe it has (one begun by
    an older version, which has none, gets this one).  ValueError naming ``--out`` if the
    folder cannot be written."""
    path = pathlib.Path(run_dir) / FILE
    if resume and path.exists():
      return path
    try:
      path.parent.mkdir(parents=True, exist_ok=True)
      runio.atomic_write(path, json.dumps(dataclasses.asdict(self), indent=2))
    except OSError as e:
      raise ValueError(f'argument --out: {run_dir}: {e.strerror or e}') from None
    return path

  def resumed(self, run_dir: os.PathLike, budget: Optional[int] = None) -> 'Recipe':
    """This command's recipe continuing the run in ``run_dir`` (``--resume``): the recipe the
    run was begun with, its overrides first and then this one's (a later item wins), its
    sweep and trials where this one gives none, so a resume need not repeat the items the run
    was begun with (a staged preset's per-stage generations, a reduced T).  ``budget``
    (evolve's ``--generations N``, which this recipe's overrides hold as ``generations=N``)
    sets every stage, as when the run began; where that would change a stage the run began
    with another length (per-stage ``stage<k>.generations`` items), N is the run's new total
    instead and the last stage gets what the earlier stages leave.  A run directory without a
    recipe.json (an older version's) resumes with this recipe alone.  ValueError if the run
    was begun as another preset or setting, or if ``budget`` does not reach the last stage."""
    if not (pathlib.Path(run_dir) / FILE).is_file():
      return self
    begun = Recipe.load(run_dir)
    if (begun.kind, begun.preset, begun.setting) != (self.kind, self.preset, self.setting):
      raise ValueError(
        f'argument --resume: {run_dir} was begun as {begun.preset} --setting {begun.setting}; '
        f'this command names {self.preset} --setting {self.setting}'
      )
    merged = dataclasses.replace(
      self,
      overrides=begun.overrides + self.overrides,
      sweep=self.sweep or begun.sweep,
      trials=begun.trials if self.trials is None else self.trials,
    )
    if budget is None:
      return merged
    stages, began = merged.config().stages, begun.config().stages
    if len(stages) == 1 or all(a.generations == b.generations for a, b in zip(stages[:-1], began[:-1])):
      return merged
    merged = dataclasses.replace(
      merged, overrides=begun.overrides + tuple(it for it in self.overrides if it != f'generations={budget}')
    )
    stages = merged.config().stages
    earlier = sum(st.generations for st in stages[:-1])
    if budget <= earlier:
      raise ValueError(
        f'argument --generations: {budget} does not reach the last stage of {run_dir}, whose earlier '
        f'stages have {earlier} generations; allowed: more than {earlier}'
      )
    return dataclasses.replace(
      merged, overrides=merged.overrides + (f'stage{len(stages) - 1}.generations={budget - earlier}',)
    )

  @classmethod
  def load(cls, run_dir: os.PathLike) -> 'Recipe':
    """The recipe of a run directory; ValueError saying what to pass instead if it has none."""
    path = pathlib.Path(run_dir) / FILE
    if not path.is_file():
      raise ValueError(
        f'{run_dir}: no {FILE} (a run of an older version, or not a run directory); '
        'name its preset with --preset (and --setting, --set as the run had them)'
      )
    try:
      data = json.loads(path.read_text())
      return cls(**data)
    except (ValueError, TypeError) as e:
      raise ValueError(f'{path}: not a recipe ({e})') from None


def parse_sweep(items: Sequence[str]) -> tuple:
  """``('KEY=V1,V2', ...)`` -> ``((KEY, (V1, V2)), ...)``; ValueError naming a bad item."""
  sweep = []
  for item in items:
    key, eq, values = item.partition('=')
    if not eq or not key.strip() or not all(v.strip() for v in values.split(',')):
      raise ValueError(f'--sweep {item!r}: expected KEY=V1,V2,... (no empty value)')
    sweep.append((key.strip(), tuple(v.strip() for v in values.split(','))))
  return tuple(sweep)
