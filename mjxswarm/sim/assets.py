"""Locate the MJCF assets shipped with the package (``xml/`` in the repository).

The repository keeps robot and arena files in ``xml/`` at its top level; ``mjxswarm/xml`` is
a symbolic link to it, declared as package data in ``pyproject.toml``, so an installed copy
finds them with ``importlib.resources`` from any working directory.
"""

from __future__ import annotations

import importlib.resources
import pathlib


def xml_path(name: str) -> pathlib.Path:
  """Absolute path of an MJCF file shipped with mjxswarm, e.g. ``xml_path('hexapod.xml')``."""
  root = importlib.resources.files('mjxswarm').joinpath('xml')
  path = pathlib.Path(str(root / name))
  if not path.is_file():
    available = sorted(p.name for p in root.iterdir() if p.name.endswith('.xml'))
    raise FileNotFoundError(f'no asset {name!r} in mjxswarm/xml; available: {available}')
  return path
