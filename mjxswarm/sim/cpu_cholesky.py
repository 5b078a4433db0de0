"""Batched Cholesky on the CPU factored one matrix at a time (jaxlib < 0.11.2, few CPUs).

A control step of the MJX JAX backend runs two independent batched Cholesky factorisations:
the implicit-fast integrator's and the Newton solver's.  jaxlib 0.10 lowers each to LAPACK's
``potrf`` through an FFI kernel that splits the batch over XLA's CPU thread pool
(``ParallelBatchMap``) and blocks its pool thread until the parts are done.  When XLA runs
the two kernels at once on a machine with as many pool threads as kernels (2 cores), every
pool thread waits for work queued behind it: the program stops with no CPU use, forever
(``py-spy dump --native``: ``ParallelBatchMap`` under ``lapack_spotrf_ffi`` on every
``tf_XLAEigen`` thread).  jaxlib 0.11.2 runs the factorisation inline.

:func:`install` (called when ``mjxswarm.sim.physics`` is imported) replaces, on the CPU,
where :func:`needed` says so (jaxlib below 0.11.2 and at most :data:`MAX_CPUS` CPUs, or
``MJXSWARM_CPU_CHOLESKY=loop``), the lowering of a *batched* ``cholesky_p`` by a ``lax.map``
over its matrices, each lowered by jaxlib's own LAPACK rule: the kernel runs a batch of one
inline (``ParallelBatchMap`` fans out only a batch larger than its chunk), so no pool thread
waits on the pool.  Each matrix is factored by the same ``potrf`` call as
before, so results are bit for bit those of the batched kernel (tests/test_cpu_cholesky.py);
GPUs are untouched.  ``mjxswarm check`` reports which lowering is in place.
"""

from __future__ import annotations

import os
import re
from typing import Tuple

from jax import lax

FIXED_IN = (0, 11, 2)
"""The first jaxlib whose CPU Cholesky kernel runs inline (no pool wait)."""

_installed = False

ENV = 'MJXSWARM_CPU_CHOLESKY'
"""Environment variable: ``loop`` installs the per-matrix lowering on any jaxlib, ``batched``
keeps jaxlib's batched kernel; unset, :func:`needed` decides."""

MAX_CPUS = 4
"""Unset ``MJXSWARM_CPU_CHOLESKY``, the per-matrix lowering is installed on machines with at
most this many schedulable CPUs: the deadlock needs every pool thread (one per CPU) waiting,
and a step program runs at most two factorisations at once per device."""


def _version(text: str) -> Tuple[int, ...]:
  return tuple(int(p) for p in re.findall(r'\d+', text)[:3])


def needed() -> bool:
  """True where the batched CPU Cholesky can deadlock: jaxlib < 0.11.2 on a machine with at
  most :data:`MAX_CPUS` CPUs, unless ``MJXSWARM_CPU_CHOLESKY`` says otherwise (``loop``:
  always, ``batched``: never; anything else is refused, naming the allowed values)."""
  import jaxlib  # pylint: disable=import-outside-toplevel

  choice = os.environ.get(ENV, '')
  if choice not in ('', 'loop', 'batched'):
    raise ValueError(f"{ENV}={choice!r}; allowed: 'loop', 'batched' or unset")
  if choice:
    return choice == 'loop'
  return _version(jaxlib.__version__) < FIXED_IN and len(os.sched_getaffinity(0)) <= MAX_CPUS


def installed() -> bool:
  """Whether :func:`install` has replaced the CPU lowering in this process."""
  return _installed


def install() -> bool:
  """Lowers batched ``cholesky_p`` on the CPU as a loop over its matrices (see the module
  docstring); a no-op where :func:`needed` is False and when already installed.  Returns
  :func:`installed`.  Must run before the programs that use it are compiled."""
  global _installed  # pylint: disable=global-statement
  if _installed or not needed():
    return _installed
  from jax._src.lax import linalg as jax_linalg  # pylint: disable=import-outside-toplevel
  from jax.interpreters import mlir  # pylint: disable=import-outside-toplevel

  lapack = jax_linalg._cholesky_cpu_lowering  # pylint: disable=protected-access  (jaxlib's own rule)
  prim = lax.linalg.cholesky_p

  def per_matrix(x):
    flat = x.reshape((-1,) + x.shape[-2:])
    return lax.map(prim.bind, flat).reshape(x.shape)

  looped = mlir.lower_fun(per_matrix, multiple_results=False)

  def rule(ctx, operand):
    if len(ctx.avals_in[0].shape) == 2:
      return lapack(ctx, operand)
    return looped(ctx, operand)

  mlir.register_lowering(prim, rule, platform='cpu')
  _installed = True
  return _installed


__all__ = ['FIXED_IN', 'install', 'installed', 'needed']
