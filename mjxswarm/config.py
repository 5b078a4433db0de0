"""The one ``--set key=value`` language of every config (evolution, PPO): values are read as
the type of the field they replace, nested dataclass fields are reached by dotted paths, and
an unknown field is refused with the allowed names before anything is compiled."""
from __future__ import annotations

import dataclasses
from typing import Sequence


def coerce(old, text: str, key: str):
  """``text`` read as the type of the field's current value ``old`` (bool, int, float, a
  tuple of floats as ``a,b,c``; a number or text for an optional field)."""
  if isinstance(old, bool):
    if text.lower() in ('1', 'true', 'yes'):
      return True
    if text.lower() in ('0', 'false', 'no'):
      return False
    raise ValueError(f'--set {key}={text}: expected true/false')
  if isinstance(old, int):
    return int(text)
  if isinstance(old, float):
    return float(text)
  if isinstance(old, tuple):
    return tuple(float(v) for v in text.split(','))
  if old is None:  # an optional field (e.g. physics.impl): a number if it reads as one
    for kind in (int, float):
      try:
        return kind(text)
      except ValueError:
        pass
  return text


def set_path(obj, path: Sequence[str], text: str, key: str):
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
