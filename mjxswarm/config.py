"""The one ``--set key=value`` language of every config (evolution, PPO): values are read as
the type of the field they replace, nested dataclass fields are reached by dotted paths, and
an unknown field is refused with the allowed names before anything is compiled; and the one
set of field checks (:func:`check_int`, :func:`check_range`, :func:`check_numbers`,
:func:`check_choice`, :func:`check_leaf` for params pytrees...) that every config's
``__post_init__`` uses."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Collection, Optional, Sequence, TypeVar

import numpy as np

_Config = TypeVar('_Config')


def coerce(old: Any, text: str, key: str) -> Any:
  """``text`` read as the type of the field's current value ``old`` (bool, int, float, a
  tuple of floats as ``a,b,c``; a number, numbers ``a,b,...`` or text for an optional field)."""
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
  if old is None:  # an optional field (e.g. physics.impl): a number or numbers if it reads as one
    for kind in (int, float):
      try:
        return kind(text)
      except ValueError:
        pass
    if ',' in text:  # e.g. sensors.mask.camera_off_x=-inf,12
      try:
        return tuple(float(v) for v in text.split(','))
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
    new = coerce(old, text, key)  # its errors name the item already
  else:
    if not dataclasses.is_dataclass(old):
      raise ValueError(f'--set {key}: {name!r} is a value, not a group')
    new = set_path(old, path[1:], text, key)
  return dataclasses.replace(obj, **{name: new})


# ----------------------------------------------------------------------------- validation
# One set of checks for every config's __post_init__: a bad value raises ValueError naming
# ``Owner.field``, the value and what is allowed, before anything compiles.  Wrong types are
# ValueErrors too (a bool is not a number, None or text is not an int), so one except clause
# catches every refused config.
FLOAT32_MAX = float(np.finfo(np.float32).max)
"""Largest finite float32: a swept number beyond it turns into inf inside the jitted program."""


def is_number(value: Any) -> bool:
  """A real Python or numpy scalar that is not a bool."""
  return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def _range_text(low: Any, high: Any, low_open: bool, high_open: bool) -> str:
  parts = []
  if low is not None:
    parts.append(f"{'>' if low_open else '>='} {low:g}")
  if high is not None:
    parts.append(f"{'<' if high_open else '<='} {high:g}")
  return ' and '.join(parts)


def check_int(owner: str, name: str, value: Any, low: int = 1, note: str = '', high: Optional[int] = None) -> None:
  """``value`` is an int (not a bool) >= ``low`` (and <= ``high`` if given)."""
  if (
    isinstance(value, (bool, np.bool_))
    or not isinstance(value, (int, np.integer))
    or value < low
    or (high is not None and value > high)
  ):
    bound = f'>= {low}' if high is None else f'in {low}..{high}'
    raise ValueError(f'{owner}.{name}={value!r}; must be an int {bound}{note}')


MAX_LAYER_WIDTH = 4096
"""Most units in one layer of a controller or policy network (ours; the thesis's widest is
64): a 4096-unit Elman layer already holds 16.8 M weights, 64 MiB per individual."""

SEED_MAX = 2**32 - 1
"""Largest root seed: without x64, ``jax.random.key`` keeps a seed's low 32 bits, so 2**32
would give seed 0's key."""


def check_seed(owner: str, name: str, value: Any) -> None:
  """A root PRNG seed: an int in 0..SEED_MAX."""
  check_int(owner, name, value, 0, ' (jax.random.key keeps 32 bits)', high=SEED_MAX)


def check_ints(owner: str, obj: Any, names: Sequence[str], low: int = 1) -> None:
  """:func:`check_int` on each field ``names`` of ``obj``."""
  for name in names:
    check_int(owner, name, getattr(obj, name), low)


def check_range(
  owner: str,
  name: str,
  value: Any,
  low: Optional[float] = None,
  high: Optional[float] = None,
  *,
  low_open: bool = False,
  high_open: bool = False,
  allow_inf: bool = False,
  float32: bool = False,
  whole: bool = False,
  note: str = '',
) -> None:
  """``value`` is a real number (not a bool), never NaN, finite unless ``allow_inf`` (then an
  infinity is allowed where the bounds allow it), within ``low``/``high`` (``*_open``:
  strictly); ``float32``: finite as a float32 too (a jitted program's precision);
  ``whole``: a whole number (as a float, e.g. an exponent applied to negative bases)."""
  ok = is_number(value) and not math.isnan(value)
  if ok and not allow_inf:
    ok = math.isfinite(value) and (not float32 or abs(value) <= FLOAT32_MAX)
  if ok and whole:
    ok = math.isfinite(value) and float(value).is_integer()
  if ok and low is not None:
    ok = value > low if low_open else value >= low
  if ok and high is not None:
    ok = value < high if high_open else value <= high
  if not ok:
    what = 'a number' if allow_inf else 'a whole number' if whole else 'a finite number'
    if float32 and is_number(value) and math.isfinite(value) and abs(value) > FLOAT32_MAX:
      what += f' within float32 (|x| <= {FLOAT32_MAX:.3g})'
    bounds = _range_text(low, high, low_open, high_open)
    raise ValueError(f'{owner}.{name}={value!r}; must be {what}{" " + bounds if bounds else ""}{note}')


def check_finite(owner: str, name: str, value: Any, note: str = '') -> None:
  """``value`` is a finite real number (not a bool)."""
  check_range(owner, name, value, note=note)


def check_positive(owner: str, name: str, value: Any, note: str = '') -> None:
  """``value`` is a finite number > 0."""
  check_range(owner, name, value, 0.0, low_open=True, note=note)


def check_numbers(
  owner: str,
  name: str,
  value: Any,
  length: Optional[int] = None,
  low: Optional[float] = None,
  high: Optional[float] = None,
  *,
  low_open: bool = False,
  allow_inf: bool = False,
  note: str = '',
) -> None:
  """``value`` is a tuple of ``length`` (any if None) numbers, each as :func:`check_range`."""
  count = 'a tuple' if length is None else f'a tuple of {length}'
  if not isinstance(value, tuple) or (length is not None and len(value) != length):
    bounds = _range_text(low, high, low_open, False)
    raise ValueError(
      f'{owner}.{name}={value!r}; must be {count} {"numbers" if allow_inf else "finite numbers"}'
      f'{" " + bounds if bounds else ""}{note}'
    )
  for i, v in enumerate(value):
    try:
      check_range(owner, name, v, low, high, low_open=low_open, allow_inf=allow_inf)
    except ValueError:
      bounds = _range_text(low, high, low_open, False)
      raise ValueError(
        f'{owner}.{name}={value!r}: element {i} is {v!r}; must be {count} '
        f'{"numbers" if allow_inf else "finite numbers"}{" " + bounds if bounds else ""}{note}'
      ) from None


def check_bool(owner: str, name: str, value: Any) -> None:
  """``value`` is True or False (not 0/1 or a string)."""
  if not isinstance(value, (bool, np.bool_)):
    raise ValueError(f'{owner}.{name}={value!r}; allowed: [True, False]')


def check_instance(owner: str, name: str, value: Any, kind: Any, optional: bool = False) -> None:
  """``value`` is an instance of ``kind`` (a class or a tuple of classes), or None if ``optional``."""
  if optional and value is None:
    return
  if not isinstance(value, kind):
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = ' or '.join(k.__name__ for k in kinds) + (' or None' if optional else '')
    raise ValueError(f'{owner}.{name}={value!r}; must be a {names}')


def check_choice(owner: str, name: str, value: Any, allowed: Collection[Any]) -> None:
  """``value`` is one of ``allowed`` (a bool only where ``allowed`` holds one: True == 1)."""
  try:
    ok = value in allowed
  except TypeError:  # an unhashable value against a set or dict of names
    ok = False
  if ok and isinstance(value, (bool, np.bool_)):
    ok = any(isinstance(a, bool) for a in allowed)
  if not ok:
    shown = sorted(allowed, key=str) if not isinstance(allowed, (list, tuple)) else list(allowed)
    raise ValueError(f'{owner}.{name}={value!r}; allowed: {shown}')


def check_leaf(
  owner: str,
  name: str,
  value: Any,
  low: Optional[float] = None,
  high: Optional[float] = None,
  *,
  low_open: bool = False,
  high_open: bool = False,
  allow_inf: bool = False,
  whole: bool = False,
  note: str = '',
) -> None:
  """:func:`check_range` (float32) for a number field of a params pytree (a
  ``flax.struct.dataclass`` that sweeps stack and ``jax.vmap`` maps over).

  JAX rebuilds such pytrees with tracers, shape structs or placeholders in place of the
  numbers (inside ``jit``, ``vmap``, ``eval_shape``), and ``__post_init__`` runs then too, so
  only numbers and plain non-numbers (text, None, a bool, a container) are judged here; a
  numpy array element by element; a jax array is left alone (its values came from checked
  numbers, or are checked where the config that holds them is built)."""
  kw = dict(low_open=low_open, high_open=high_open, allow_inf=allow_inf, whole=whole, float32=True)
  if isinstance(value, np.ndarray) and value.dtype.kind in 'iuf':
    for v in value.reshape(-1).tolist():
      try:
        check_range(owner, name, v, low, high, **kw)
      except ValueError as e:
        raise ValueError(f'{owner}.{name}: an element {str(e).split("=", 1)[1]}') from None
    return
  plain = (str, bytes, bool, np.bool_, list, dict, set, tuple, np.ndarray)
  if is_number(value) or value is None or isinstance(value, plain):
    check_range(owner, name, value, low, high, note=note, **kw)


def check_leaves(owner: str, obj: Any, names: Sequence[str], low: Optional[float] = None, **kw: Any) -> None:
  """:func:`check_leaf` on each field ``names`` of ``obj`` (a dotted name reaches into a
  nested pytree: ``'posture.c5'``); ``kw`` as for :func:`check_leaf`."""
  for name in names:
    value = obj
    for part in name.split('.'):
      value = getattr(value, part)
    check_leaf(owner, name, value, low, **kw)


def check_vector(owner: str, name: str, value: Any, length: int, low: Optional[float] = None, **kw: Any) -> None:
  """A params-pytree field that is a tuple of ``length`` numbers (each :func:`check_leaf`),
  or a single array leaf (left to :func:`check_leaf`)."""
  if isinstance(value, (tuple, list)) or is_number(value):
    if is_number(value) or len(value) != length:
      raise ValueError(f'{owner}.{name}={value!r}; must be a tuple of {length} numbers')
    for v in value:
      try:
        check_leaf(owner, name, v, low, **kw)
      except ValueError as e:
        raise ValueError(f'{owner}.{name}={value!r}: {e}') from None
  else:
    check_leaf(owner, name, value, low, **kw)


def check_curve(owner: str, name: str, curve: Any, kind: type) -> None:
  """A δ-curve field (``measures.stepinfo.DeltaCurve`` as ``kind``, Ch4 Eq 4.4, App. A.8):
  min(c4 / (1 + c5 χ^γ), 1) · a + b stays finite for χ >= 0 when c4, c5 >= 0, γ > 0 and
  a, b are finite."""
  check_instance(owner, name, curve, kind)
  check_leaf(owner, f'{name}.c4', curve.c4, 0.0)
  check_leaf(owner, f'{name}.c5', curve.c5, 0.0)
  check_leaf(owner, f'{name}.gamma', curve.gamma, 0.0, low_open=True)
  check_leaf(owner, f'{name}.a', curve.a)
  check_leaf(owner, f'{name}.b', curve.b)
