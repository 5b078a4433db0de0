"""Test configuration for the mjxswarm suite (CPU, JAX backend, tiny scenes).

Compile time dominates this suite (the MJX JAX backend takes 10-30 s to compile one step
function per scene shape on a 2-core CPU), so:

* XLA's heavy optimisation passes are off by default (``jax_disable_most_optimizations``);
  that roughly halves compile time and leaves the step's run time about the same.  Set
  ``MJXSWARM_TEST_XLA_OPT=1`` to test the fully optimised programs instead.
* ``MJXSWARM_TEST_JAX_CACHE=DIR`` turns on JAX's persistent compilation cache in DIR
  (re-runs then skip most compiles).  Off by default so CI always compiles from scratch.
* Every jitted function is built once per module (module-scoped fixtures) and its inputs
  are committed to the device first: jit keys its cache on whether an argument is
  committed, and a state assembled eagerly (``jp.zeros``...) is not, while a state that
  comes out of a jitted step is -- mixing the two would compile every step function twice.
"""
from __future__ import annotations

import os

import jax

if os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') != '1':
  jax.config.update('jax_disable_most_optimizations', True)
if os.environ.get('MJXSWARM_TEST_JAX_CACHE'):
  jax.config.update('jax_compilation_cache_dir', os.environ['MJXSWARM_TEST_JAX_CACHE'])
  jax.config.update('jax_persistent_cache_min_compile_time_secs', 1.0)
