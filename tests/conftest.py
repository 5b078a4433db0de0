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

import json
import os
import pathlib
import subprocess
import sys

import jax
import pytest

if os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') != '1':
  jax.config.update('jax_disable_most_optimizations', True)
if os.environ.get('MJXSWARM_TEST_JAX_CACHE'):
  jax.config.update('jax_compilation_cache_dir', os.environ['MJXSWARM_TEST_JAX_CACHE'])
  jax.config.update('jax_persistent_cache_min_compile_time_secs', 1.0)


# ----------------------------------------------------------------------------- sharded runs
# tests/test_sharding.py compares sharded and unsharded runs in a separate process with 4
# forced host devices (the device count is fixed when JAX starts).  That process compiles four
# programs, mostly on one core, so it is started as soon as collection shows a test needs it
# and runs beside the rest of the suite; the `sharded` fixture waits for its result.
_SHARDED: dict = {}


def _start_sharded_runs():
  if 'proc' not in _SHARDED:
    env = dict(os.environ, XLA_FLAGS='--xla_force_host_platform_device_count=4', JAX_PLATFORMS='cpu')
    script = pathlib.Path(__file__).parent / 'sharded_runs.py'
    _SHARDED['proc'] = subprocess.Popen([sys.executable, str(script)], env=env, text=True,
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.hookimpl(trylast=True)  # after -m / -k deselection
def pytest_collection_modifyitems(session, config, items):
  del session, config
  if any('sharded' in getattr(item, 'fixturenames', ()) for item in items):
    _start_sharded_runs()


def pytest_sessionfinish(session, exitstatus):
  del session, exitstatus
  proc = _SHARDED.get('proc')
  if proc is not None and proc.poll() is None:
    proc.kill()


@pytest.fixture(scope='session')
def sharded():
  """Results of tests/sharded_runs.py (sharded vs unsharded evolution and PPO)."""
  _start_sharded_runs()
  if 'out' not in _SHARDED:
    out, err = _SHARDED['proc'].communicate(timeout=1800)
    assert _SHARDED['proc'].returncode == 0, err[-3000:]
    assert 'devices 4' in err
    _SHARDED['out'] = json.loads(out.strip().splitlines()[-1])
  return _SHARDED['out']
