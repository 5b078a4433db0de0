"""What every command line of the package shares (``mjxswarm``, ``mjxswarm analyze``,
``mjxswarm demo``): a parser that refuses abbreviated options, and the ``--compile-cache``
argument.  Imports nothing heavy, so ``--help`` stays fast."""

from __future__ import annotations

import argparse
import os
from typing import Any


def argument_parser(**kwargs: Any) -> argparse.ArgumentParser:
  """An ``ArgumentParser`` without prefix matching (``--set`` must not read as ``--setting``,
  nor ``--gen`` as ``--generations``); pass it as ``add_subparsers(parser_class=...)`` too."""
  return argparse.ArgumentParser(allow_abbrev=False, **kwargs)


def compile_cache_arg(p: argparse.ArgumentParser) -> None:
  """``--compile-cache DIR`` (default ``$MJXSWARM_COMPILE_CACHE``, else off)."""
  p.add_argument(
    '--compile-cache',
    default=os.environ.get('MJXSWARM_COMPILE_CACHE'),
    metavar='DIR',
    help='keep compiled programs in DIR (JAX persistent compilation cache): a later run of the same '
    'shape starts without recompiling (default: $MJXSWARM_COMPILE_CACHE, else off)',
  )
