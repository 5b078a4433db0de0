"""The one ``--set key=value`` language of every config (evolution, PPO): values are read as
the type of the field they replace, nested dataclass fields are reached by dotted paths, and
an unknown field is refused with the allowed names before anything is compiled; and the one
set of field checks (:func:`check_int`, :func:`check_positive`, :func:`check_choice`) that
every config's ``__post_init__`` uses."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Collection, Sequence, TypeVar

import numpy as np

_Config = TypeVar('_Config')


def coerce(old: Any, text: str, key: str) -> Any:
  """``text`` read as the type of the field's current value ``old`` (bool, int, float, a
  tuple of floats as ``a,b,c``; a number or text for an optional field)."""
  if isinstance(old, bool):
    if text.lower() in ('1', 'true', 'yes'):
      return True
    if text.lower() in ('0', 'false', 'no'):
      return False
    raise ValueError(f'--set {key}={text}: expected true/false')
  try:
    if isinstance(old, int):
      return int(text)
    if isinstance(old, float):
      return float(text)
    if isinstance(old, tuple):
      values = tuple(float(v) for v in text.split(','))
      if len(old) and len(values) != len(old):
        raise ValueError(f'--set {key}={text}: expected {len(old)} comma-separated numbers')
      return values
  except ValueError as e:
    if str(e).startswith('--set'):
      raise
    kind = 'an int' if isinstance(old, int) else 'a number' if isinstance(old, float) else 'numbers a,b,...'
    raise ValueError(f'--set {key}={text}: expected {kind}') from None
  if old is None:  # an optional field (e.g. physics.impl): a number if it reads as one
    for kind in (int, float):
      try:
        return kind(text)
      except ValueError:
        pass
  return text


def set_path(obj: _Config, path: Sequence[str], text: str, key: str) -> _Config:
  """``obj`` (a frozen dataclass) with the field at ``path`` (nested names) set from ``text``;
  an unknown name is refused with the allowed ones, naming ``key``."""
  if not path:
    raise ValueError(f'--set {key}: empty path')
  name = path[0]
  fields = {f.name for f in dataclasses.fields(obj)}
  if name not in fields:
    raise ValueError(f'--set {key}: {type(obj).__name__} has no field {name!r}; allowed: {sorted(fields)}')
  old = getattr(obj, name)
  if len(path) == 1:
    try:
      new = coerce(old, text, key)
    except ValueError as e:
      raise ValueError(f'--set {key}={text}: {e}') from None
  else:
    if not dataclasses.is_dataclass(old):
      raise ValueError(f'--set {key}: {name!r} is a value, not a group')
    new = set_path(old, path[1:], text, key)
  return dataclasses.replace(obj, **{name: new})


# ----------------------------------------------------------------------------- validation
# One set of checks for every config's __post_init__: a bad value raises ValueError naming
# ``Owner.field``, the value and what is allowed, before anything compiles.
def check_int(owner: str, name: str, value: Any, low: int = 1, note: str = '') -> None:
  """``value`` is an int (not a bool) >= ``low``."""
  if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
    raise ValueError(f'{owner}.{name}={value!r}; must be an int >= {low}{note}')


def check_ints(owner: str, obj: Any, names: Sequence[str], low: int = 1) -> None:
  """:func:`check_int` on each field ``names`` of ``obj``."""
  for name in names:
    check_int(owner, name, getattr(obj, name), low)


def check_positive(owner: str, name: str, value: Any, note: str = '') -> None:
  """``value`` is a finite number > 0."""
  if (
    isinstance(value, bool)
    or not isinstance(value, (int, float, np.number))
    or not (math.isfinite(value) and value > 0)
  ):
    raise ValueError(f'{owner}.{name}={value!r}; must be finite and > 0{note}')


def check_choice(owner: str, name: str, value: Any, allowed: Collection[Any]) -> None:
  """``value`` is one of ``allowed``."""
  if value not in allowed:
    shown = sorted(allowed, key=str) if not isinstance(allowed, (list, tuple)) else list(allowed)
    raise ValueError(f'{owner}.{name}={value!r}; allowed: {shown}')
