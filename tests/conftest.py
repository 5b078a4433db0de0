"""Test configuration for the mjxswarm suite (CPU, JAX backend, tiny scenes).

Compile time dominates this suite (the MJX JAX backend takes 10-30 s to compile one step
function per scene shape on a 2-core CPU), so:

* The suite runs in two pytest-xdist worker processes by default (``-n auto`` capped at 2,
  ``--dist loadfile``: a test file stays in one worker, so its module-scoped fixtures, which
  hold compiled programs, are built once).  The default is set here rather than in
  ``addopts`` so that ``-p no:xdist`` still works; ``-n 0`` runs in this one process, ``-n N``
  or ``--dist ...`` override it.  The files that compile most are handed out first.
* XLA's heavy optimisation passes are off by default (``jax_disable_most_optimizations``);
  that roughly halves compile time and leaves the step's run time about the same.  Set
  ``MJXSWARM_TEST_XLA_OPT=1`` to test the fully optimised programs instead.
* XLA:CPU's classic kernel emitter instead of its MLIR fusion emitters
  (``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false``, set for this process and every
  process the suite starts): the same suite in about half the CPU time.  Its numbers can
  differ from the default emitters' in the last bit, so it stays off when the golden runs
  are selected (``-m golden``: their files were recorded with the default emitters, see
  tests/golden_runs.py), with ``MJXSWARM_TEST_XLA_OPT=1``, and where this jaxlib does not
  know the flag (checked once in a subprocess).
* JAX's persistent compilation cache is on, in a fresh folder per run that the workers and
  every process the suite starts share (``JAX_COMPILATION_CACHE_DIR``), removed at the end: a
  program that several test files (or CLI subprocesses) build is compiled by XLA once per run;
  tracing still runs every time.  Each run still compiles from scratch.
  ``MJXSWARM_TEST_JAX_CACHE=DIR`` keeps the cache in DIR instead (re-runs then skip most
  compiles); a ``JAX_COMPILATION_CACHE_DIR`` set by the caller is left as it is.
* Every jitted function is built once per module (module-scoped fixtures) and its inputs
  are committed to the device first: jit keys its cache on whether an argument is
  committed, and a state assembled eagerly (``jp.zeros``...) is not, while a state that
  comes out of a jitted step is -- mixing the two would compile every step function twice.
"""
from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import jax
import pytest

FULL_XLA = os.environ.get('MJXSWARM_TEST_XLA_OPT', '0') == '1'
if not FULL_XLA:
  jax.config.update('jax_disable_most_optimizations', True)
if os.environ.get('MJXSWARM_TEST_JAX_CACHE'):
  os.environ['JAX_COMPILATION_CACHE_DIR'] = os.environ['MJXSWARM_TEST_JAX_CACHE']
_RUN_CACHE: list = []  # the per-run cache folder this process made (removed at the end)

CLASSIC_EMITTER = '--xla_cpu_use_fusion_emitters=false'


def _is_worker(config) -> bool:
  return hasattr(config, 'workerinput')


def _golden_selected(config) -> bool:
  """Whether the -m expression lets tests/test_golden.py's ``golden`` cases run."""
  expr = (config.getoption('markexpr', '') or '').strip()
  return not expr or 'golden' in expr.replace('not golden', '')


def _jaxlib_takes(flag: str) -> bool:
  env = dict(os.environ, XLA_FLAGS=f"{os.environ.get('XLA_FLAGS', '')} {flag}".strip(), JAX_PLATFORMS='cpu')
  probe = subprocess.run([sys.executable, '-c', 'import jax; jax.numpy.zeros(1).block_until_ready()'],
                         env=env, capture_output=True, timeout=300)
  return probe.returncode == 0


def _use_compile_cache(config):
  """The run's compilation cache (module docstring), set up by the xdist controller (or the
  one pytest process) before the workers start; they, and every subprocess, inherit it."""
  if not _is_worker(config) and not os.environ.get('JAX_COMPILATION_CACHE_DIR'):
    _RUN_CACHE.append(tempfile.mkdtemp(prefix='mjxswarm-xla-'))
    os.environ['JAX_COMPILATION_CACHE_DIR'] = _RUN_CACHE[0]
  if not os.environ.get('JAX_COMPILATION_CACHE_DIR'):
    return
  os.environ.setdefault('JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS', '1')
  jax.config.update('jax_compilation_cache_dir', os.environ['JAX_COMPILATION_CACHE_DIR'])
  jax.config.update('jax_persistent_cache_min_compile_time_secs', float(os.environ['JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS']))


def pytest_configure(config):
  _use_compile_cache(config)
  # Before anything starts JAX's CPU backend (collection imports the test modules), and in the
  # xdist controller before it starts the workers, which inherit the environment.
  if _is_worker(config) or 'xla_cpu_use_fusion_emitters' in os.environ.get('XLA_FLAGS', ''):
    return  # an xdist worker has the controller's environment; or the caller chose
  if FULL_XLA or config.option.collectonly or _golden_selected(config) or not _jaxlib_takes(CLASSIC_EMITTER):
    return
  os.environ['XLA_FLAGS'] = f"{os.environ.get('XLA_FLAGS', '')} {CLASSIC_EMITTER}".strip()


# ----------------------------------------------------------------------------- two workers
WORKERS = 2
# Handed out first (longest first), so that the two workers finish at about the same time;
# the other files follow in collection order.  Only the schedule depends on this list.
HEAVY_FIRST = ('test_evolve.py', 'test_train.py', 'test_physics.py', 'test_demo.py', 'test_sensors.py',
               'test_ppo.py', 'test_controllers.py', 'test_climbing.py')


@pytest.hookimpl(tryfirst=True)  # before xdist resolves -n
def pytest_cmdline_main(config):
  opt = config.option
  if getattr(opt, 'numprocesses', 0) is None and not _is_worker(config):  # xdist loaded, no -n given
    opt.numprocesses = 'auto'
    opt.maxprocesses = opt.maxprocesses or WORKERS
    if opt.dist == 'no':
      opt.dist = 'loadfile'
      opt.loadscopereorder = False  # keep the order below (xdist would sort files by test count)


def _heavy_rank(item) -> int:
  name = item.path.name
  return HEAVY_FIRST.index(name) if name in HEAVY_FIRST else len(HEAVY_FIRST)


# ----------------------------------------------------------------------------- sharded runs
# tests/test_sharding.py compares sharded and unsharded runs in a separate process with 4
# forced host devices (the device count is fixed when JAX starts).  That process compiles four
# programs, mostly on one core, so it is started as soon as collection shows a test needs it
# and runs beside the rest of the suite; the `sharded` fixture waits for its result.
#
# Under xdist every worker collects every test, so the run goes through a folder that the
# controller hands to all workers: the first process to claim the folder starts the run, whose
# wrapper writes the output and, last, the exit code there; whichever worker runs
# test_sharding.py waits for that file.  The process that made the folder (the controller, or
# the one pytest process without xdist) stops a run that is still going at the end and
# removes the folder.
_SHARDED: dict = {}
_WRAPPER = '''
import os, subprocess, sys
folder, script = sys.argv[1:]
with open(os.path.join(folder, 'out'), 'w') as out, open(os.path.join(folder, 'err'), 'w') as err:
  rc = subprocess.call([sys.executable, script], stdout=out, stderr=err, stdin=subprocess.DEVNULL)
with open(os.path.join(folder, 'rc.part'), 'w') as f:
  f.write(str(rc))
os.replace(os.path.join(folder, 'rc.part'), os.path.join(folder, 'rc'))
'''


def _sharded_folder(config) -> pathlib.Path:
  if _is_worker(config):
    return pathlib.Path(config.workerinput['mjxswarm_sharded'])
  if 'folder' not in _SHARDED:
    _SHARDED['folder'] = pathlib.Path(tempfile.mkdtemp(prefix='mjxswarm-sharded-'))
  return _SHARDED['folder']


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
  """xdist controller, once per worker: the shared folder of the sharded runs."""
  node.workerinput['mjxswarm_sharded'] = str(_sharded_folder(node.config))


def _start_sharded_runs(config):
  folder = _sharded_folder(config)
  try:
    os.close(os.open(folder / 'claimed', os.O_CREAT | os.O_EXCL | os.O_WRONLY))
  except FileExistsError:
    return  # started by this or another process
  flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count=4".strip()
  env = dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS='cpu')
  script = pathlib.Path(__file__).parent / 'sharded_runs.py'
  proc = subprocess.Popen([sys.executable, '-c', _WRAPPER, str(folder), str(script)], env=env,
                          stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                          start_new_session=True)  # its own process group, stopped as one
  (folder / 'pid').write_text(str(proc.pid))


@pytest.hookimpl(trylast=True)  # after -m / -k deselection
def pytest_collection_modifyitems(session, config, items):
  del session
  if not config.option.collectonly and any('sharded' in getattr(item, 'fixturenames', ()) for item in items):
    _start_sharded_runs(config)
  if _is_worker(config):
    items.sort(key=_heavy_rank)  # stable: the same order in every worker, files kept together


def pytest_sessionfinish(session, exitstatus):
  del exitstatus
  for folder in _RUN_CACHE:
    shutil.rmtree(folder, ignore_errors=True)
  folder = _SHARDED.get('folder')
  if folder is None or _is_worker(session.config):
    return
  pid = folder / 'pid'
  if pid.exists() and not (folder / 'rc').exists():
    try:
      os.killpg(int(pid.read_text()), signal.SIGKILL)
    except ProcessLookupError:
      pass
  shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope='session')
def sharded(request):
  """Results of tests/sharded_runs.py (sharded vs unsharded evolution and PPO)."""
  if 'out' not in _SHARDED:
    _start_sharded_runs(request.config)
    folder = _sharded_folder(request.config)
    deadline = time.monotonic() + 1800
    while not (folder / 'rc').exists():
      assert time.monotonic() < deadline, 'tests/sharded_runs.py took more than 30 minutes'
      time.sleep(0.5)
    rc, out, err = ((folder / name).read_text() for name in ('rc', 'out', 'err'))
    assert rc == '0', err[-3000:]
    assert 'devices 4' in err
    _SHARDED['out'] = json.loads(out.strip().splitlines()[-1])
  return _SHARDED['out']
