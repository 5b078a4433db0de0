"""What a new user meets at the command line: stdout that holds only the command's output
(with or without warp-lang), an unwritable --out refused before anything compiles, messages
while programs compile, Ctrl-C that leaves a run to --resume exactly, and `mjxswarm check`;
and what the thesis says where the docs or presets read it: the body-mounted camera, the
generations of Ch4 Exp-1 and the fields of Ch7."""
import contextlib
import dataclasses
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

INFO = "from mjxswarm import cli; sys.exit(cli.main(['info', '--arena', 'flat', '--json']))"


def _python(code: str, **kw) -> subprocess.CompletedProcess:
  return subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.parametrize('warp', ['installed', 'absent'])
def test_info_json_is_valid_json_with_and_without_warp(warp):
  """Without warp-lang, mujoco-mjx prints "Failed to import warp" on import; it must reach
  stderr, not the JSON on stdout.  ``sys.modules['warp'] = None`` makes ``import warp`` fail
  and ``find_spec('warp')`` answer None, as on an install without warp-lang."""
  absent = "sys.modules['warp'] = None; " if warp == 'absent' else ''
  run = _python(f'import sys; {absent}{INFO}')
  assert run.returncode == 0, run.stderr
  facts = json.loads(run.stdout)
  assert facts['arena'] == 'flat' and facts['warp_available'] == (warp == 'installed')
  if warp == 'absent':
    assert 'Failed to import warp' in run.stderr  # mujoco-mjx's own warning, kept, on stderr


# ----------------------------------------------------------------------------- --out
@pytest.fixture
def nothing_compiles(monkeypatch):
  """Every command's first heavy step fails the test if reached: evolve.evolve (evolve and
  demo), train.train, physics.Env (render)."""
  from mjxswarm.evo import evolve
  from mjxswarm.rl import train
  from mjxswarm.sim import physics

  def reached(*args, **kw):
    raise AssertionError('compilation started although --out cannot be written')

  for module, name in ((evolve, 'evolve'), (train, 'train'), (physics, 'Env')):
    monkeypatch.setattr(module, name, reached)


COMMANDS = {
    'evolve': lambda out: ['evolve', 'demo', '--out', out],
    'train': lambda out: ['train', 'ch7-line', '--out', out],
    'demo': lambda out: ['demo', '--out', out],
    'render': lambda out: ['render', 'flat', '--out', out + '.png'],
}


def _cli(argv, capsys):
  from mjxswarm import cli
  capsys.readouterr()
  with pytest.raises(SystemExit) as e:
    cli.main(argv)
  return e.value.code, capsys.readouterr().err


@pytest.mark.parametrize('command', sorted(COMMANDS))
def test_out_through_a_file_is_refused_before_compiling(command, tmp_path, capsys, nothing_compiles):
  (tmp_path / 'notes.txt').write_text('a file, not a folder')
  code, err = _cli(COMMANDS[command](str(tmp_path / 'notes.txt' / 'run')), capsys)
  assert code == 2
  assert 'argument --out: ' in err and "notes.txt' is a file, not a folder" in err, err
  assert 'Traceback' not in err


@contextlib.contextmanager
def read_only_folder(path: pathlib.Path):
  """``path`` as a folder this process cannot write in: mode 555, and for root (whom modes do
  not stop) the immutable attribute where chattr can set it; skips the test otherwise."""
  path.mkdir()
  path.chmod(0o555)
  immutable = False
  try:
    if os.access(path, os.W_OK) and shutil.which('chattr'):
      immutable = subprocess.run(['chattr', '+i', str(path)], capture_output=True).returncode == 0
    if os.access(path, os.W_OK):
      pytest.skip(f'{path} stays writable for this user')
    yield path
  finally:
    if immutable:
      subprocess.run(['chattr', '-i', str(path)], check=True)
    path.chmod(0o755)


@pytest.mark.parametrize('command', sorted(COMMANDS))
def test_out_under_a_read_only_folder_is_refused_before_compiling(command, tmp_path, capsys, nothing_compiles):
  with read_only_folder(tmp_path / 'ro') as ro:
    code, err = _cli(COMMANDS[command](str(ro / 'sub' / 'run')), capsys)
  assert code == 2
  assert f"argument --out: '{ro / 'sub' / 'run'}" in err and f"no permission to write in '{ro}'" in err, err


def test_check_writable_accepts_a_creatable_path_and_creates_nothing(tmp_path):
  from mjxswarm import runio
  runio.check_writable(tmp_path / 'a' / 'b.png', folder=False)
  runio.check_writable(tmp_path / 'c' / 'd')
  assert list(tmp_path.iterdir()) == []
  with pytest.raises(ValueError, match='is a folder, not a file'):
    runio.check_writable(tmp_path, folder=False)


@pytest.mark.parametrize('command', ['evolve', 'train'])
def test_compile_cache_through_a_file_is_refused_before_compiling(command, tmp_path, capsys, nothing_compiles):
  (tmp_path / 'notes.txt').write_text('a file, not a folder')
  argv = COMMANDS[command](str(tmp_path / 'run')) + ['--compile-cache', str(tmp_path / 'notes.txt')]
  code, err = _cli(argv, capsys)
  assert code == 2
  assert 'argument --compile-cache: ' in err and "notes.txt' is a file, not a folder" in err, err


_CACHED = """
import sys, jax, jax.numpy as jp
from jax._src import monitoring
from mjxswarm import runio
hits = []
monitoring.register_event_listener(lambda e, **kw: hits.append(e) if e.endswith('cache_hits') else None)
runio.enable_compile_cache(sys.argv[1])
f = jax.jit(lambda x: jp.cumsum(jp.sin(x) ** 2))
y = float(f(jp.arange(5.0))[-1])
print(len(hits), y)
"""


def test_compile_cache_lets_a_second_process_read_the_program_instead_of_compiling(tmp_path):
  """runio.enable_compile_cache (``--compile-cache``): the first process writes the compiled
  program to the folder, a second one finds it there (a cache hit) and computes the same."""
  run = lambda: subprocess.run([sys.executable, '-c', _CACHED, str(tmp_path / 'xla')], capture_output=True,
                               text=True, timeout=300, check=True).stdout.split()
  first = run()
  assert first[0] == '0' and any((tmp_path / 'xla').iterdir())
  second = run()
  assert int(second[0]) >= 1 and second[1] == first[1]


# ----------------------------------------------------------------------------- messages
def test_runner_says_what_it_compiles_and_how_long_it_took(capsys):
  from mjxswarm import runio
  with runio.Runner(None, total=2, desc='ch4-exp0', unit='gen') as loop:
    with loop.compiling('the stage program'):
      pass
  err = capsys.readouterr().err
  assert 'ch4-exp0: compiling the stage program …' in err and 'ch4-exp0: compiled in 0.0 s' in err
  with runio.Runner(None, total=2, progress=False) as loop:  # no bar, no messages
    with loop.compiling('the stage program'):
      pass
  assert capsys.readouterr().err == ''


def test_time_limit_is_a_deadline_judged_by_the_last_chunk():
  """--max-minutes under a job's wall-time limit: the first chunk always runs; another starts
  only if a chunk as long as the last one (scaled by the driver's ratio of their work, plus
  the longest compilation if it has one ahead) would end by the limit."""
  from mjxswarm import runio

  with runio.Runner(None, total=10, progress=False, time_limit_s=5.0) as loop:
    assert loop.more()  # nothing has run: the first chunk starts whatever the limit
    loop.record(1, 1.0)
    assert loop.more()  # about 0 s gone, a 1 s chunk ends well before 5 s
    loop.record(1, 6.0)
    assert not loop.more()  # a 6 s chunk would end past 5 s, though only about 0 s are gone
  with runio.Runner(None, total=10, progress=False, time_limit_s=0.0) as loop:
    assert loop.more()
    loop.record(1, 0.0)
    assert not loop.more()
  with runio.Runner(None, total=10, progress=False, time_limit_s=5.0) as loop:
    loop.compiled(3.5)  # a compilation timed
    loop.record(1, 1.0)
    assert loop.more(compiles=True)  # 1 s + 3.5 s of compiling ahead end by 5 s
    assert loop.more(scale=2.0)  # a chunk twice as long, already compiled: 2 s
    assert not loop.more(scale=2.0, compiles=True)  # a new stage, twice the work: 5.5 s


def test_steady_rate_leaves_each_programs_first_run_out():
  """A program's first run (MuJoCo Warp builds its kernels then) is left out of the rate; its
  excess over the rate is the warm-up.  Without later runs there is no steady rate to tell."""
  import math

  from mjxswarm import runio

  with runio.Runner(None, total=20, progress=False) as loop:
    assert all(math.isnan(x) for x in loop.steady())  # nothing ran
    loop.record(5, 156.0, first=True)  # Ch5's setting 2 on a fresh H200: 86 s of kernel builds
    rate, warmup = loop.steady()
    assert rate == 156.0 / 5 and math.isnan(warmup)  # one first run: no steady rate yet
    loop.record(5, 70.0)
    loop.record(4, 56.0)
    loop.record(1, 15.0, first=True)  # a shorter chunk: another program, 1 s above the rate
    assert loop.steady() == (14.0, 86.0 + 1.0)
  with runio.Runner(None, total=20, progress=False) as loop:
    loop.record(2, 3.0)
    loop.record(2, 5.0)  # programs compiled earlier: no first runs, no warm-up
    assert loop.steady() == (2.0, 0.0)


def test_train_bar_and_last_line_report_the_same_reward(tmp_path, capsys, monkeypatch):
  """The bar after a chunk and ``mjxswarm train``'s last line both show the last update's mean
  per-step reward over the seeds (the bar once showed the chunk's mean)."""
  import types

  import numpy as np

  from mjxswarm import cli
  from mjxswarm.rl import train

  reward = np.array([[0.1, 0.2, 0.9], [0.3, 0.4, 0.5]])  # (seeds, updates): last update 0.7
  metrics = dict(reward=reward, episode_return=np.full_like(reward, np.nan))
  assert train.progress_line(metrics).startswith('reward/step 0.7 ')
  monkeypatch.setattr(train, 'train', lambda *a, **k: (types.SimpleNamespace(update=np.array([3, 3])), metrics))
  assert cli.main(['train', 'ch7-line', '--seeds', '2', '--out', str(tmp_path / 'x')]) == 0
  assert 'reward/step 0.7 (last update, mean over seeds)' in capsys.readouterr().out


# ----------------------------------------------------------------------------- Ctrl-C
@pytest.fixture
def python_sigint():
  """Python's own SIGINT handler (KeyboardInterrupt) for the test, whatever ran it."""
  old = signal.signal(signal.SIGINT, signal.default_int_handler)
  yield
  signal.signal(signal.SIGINT, old)


def test_a_second_ctrl_c_waits_until_the_checkpoint_is_whole(tmp_path, monkeypatch, python_sigint):
  """Two Ctrl-C between the checkpoint's arrays and its JSON: the first stops the loop after
  this chunk, the second is held until the JSON is written, then raised; the handler is put
  back on close."""
  import numpy as np

  from mjxswarm import runio
  real = runio.save_tree

  def save_tree_then_ctrl_c(path, tree):
    real(path, tree)
    for _ in range(2):
      os.kill(os.getpid(), signal.SIGINT)

  monkeypatch.setattr(runio, 'save_tree', save_tree_then_ctrl_c)
  loop = runio.Runner(tmp_path, total=4, progress=False)
  assert loop.more()
  with pytest.raises(KeyboardInterrupt):
    loop.record(2, 0.1, [dict(generation=0, best=1.0)], {'x': np.arange(3, dtype=np.int32)}, generation=2)
  assert runio.checkpoint_meta(tmp_path) == dict(generation=2)
  saved = runio.load_tree(tmp_path / 'checkpoint.msgpack', {'x': np.zeros(3, np.int32)})
  np.testing.assert_array_equal(saved['x'], np.arange(3))
  assert not loop.more()
  with pytest.raises(KeyboardInterrupt):
    loop.close()
  assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


TINY_EVOLVE = ['evolve', 'demo', '--generations', '40', '--set', 'population=8', '--set', 'parents=2',
               '--set', 'steps=30', '--set', 'chunk=2']
"""The demo preset at a size whose 20 chunks take seconds after a compile of ~20 s."""


# `python -m mjxswarm` with Python's SIGINT handler, as in a terminal, even where the test
# runner's process ignores SIGINT (which a child would inherit)
AS_IN_A_TERMINAL = ("import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
                    "runpy.run_module('mjxswarm', run_name='__main__', alter_sys=True)")


def _mjxswarm(*argv) -> subprocess.Popen:
  env = dict(os.environ, JAX_DISABLE_MOST_OPTIMIZATIONS='1')  # the same for every run compared
  return subprocess.Popen([sys.executable, '-c', AS_IN_A_TERMINAL, *argv], cwd=ROOT, env=env, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.mark.slow
def test_a_checkpoint_reads_back_whole_or_by_its_leading_leaves(tmp_path):
  """``load_tree`` checks the count of arrays; with ``prefix`` it reads the leading subtree
  alone (a PPO policy ahead of the physics state) and still checks their shapes."""
  from mjxswarm import runio

  tree = ({'w': np.arange(6, dtype=np.float32).reshape(2, 3)}, np.int32(4), {'physics': np.zeros(5, np.float32)})
  runio.save_tree(tmp_path / 't.msgpack', tree)
  head = runio.load_tree(tmp_path / 't.msgpack', (np.zeros((2, 3), np.float32), np.int32(0)), prefix=True)
  np.testing.assert_array_equal(head[0], tree[0]['w'])
  assert int(head[1]) == 4
  with pytest.raises(ValueError, match='3 arrays, the configuration needs 2'):
    runio.load_tree(tmp_path / 't.msgpack', (np.zeros((2, 3), np.float32), np.int32(0)))
  with pytest.raises(ValueError, match=r'array 0 has shape \(2, 3\), expected \(3, 2\)'):
    runio.load_tree(tmp_path / 't.msgpack', (np.zeros((3, 2), np.float32),), prefix=True)
  with pytest.raises(ValueError, match='3 arrays, the configuration needs 4'):
    runio.load_tree(tmp_path / 't.msgpack', [np.zeros(1, np.float32)] * 4, prefix=True)


def test_ctrl_c_leaves_a_run_that_resumes_to_the_uninterrupted_one(tmp_path):
  """SIGINT once the first checkpoint exists: a clean exit (130, no traceback, how to resume);
  ``--resume`` then ends with metrics.csv and best genomes bit-identical to an uninterrupted
  run of the same seed, which says what it compiles and how long it took."""
  cut, whole = tmp_path / 'cut', tmp_path / 'whole'
  reference = _mjxswarm(*TINY_EVOLVE, '--out', str(whole))  # alongside, with its progress bar
  run = _mjxswarm(*TINY_EVOLVE, '--out', str(cut), '--no-progress')
  deadline = time.monotonic() + 240
  while not (cut / 'checkpoint.json').exists():
    assert run.poll() is None and time.monotonic() < deadline, run.communicate()
    time.sleep(0.02)
  run.send_signal(signal.SIGINT)
  _, err = run.communicate(timeout=240)
  assert run.returncode == 130, err
  assert 'Traceback' not in err and 'run the same command with --resume' in err, err
  stopped = json.loads((cut / 'checkpoint.json').read_text())
  assert stopped['generation'] < 40, stopped  # it stopped early: the resume has work to do
  rest = _mjxswarm(*TINY_EVOLVE, '--out', str(cut), '--no-progress', '--resume')
  assert rest.wait(timeout=300) == 0, rest.communicate()
  _, ref_err = reference.communicate(timeout=300)
  assert reference.returncode == 0, ref_err
  assert 'demo: compiling the stage program' in ref_err and 'demo: compiled in ' in ref_err
  assert (cut / 'metrics.csv').read_text() == (whole / 'metrics.csv').read_text()
  for name in ('best_genomes.npy', 'best_fitness.npy', 'checkpoint.msgpack'):
    assert (cut / name).read_bytes() == (whole / name).read_bytes(), name


# ----------------------------------------------------------------------------- check
def test_check_reports_the_set_up_and_a_finite_smoke_step(capsys):
  from mjxswarm import cli
  from mjxswarm.sim import physics
  assert cli.main(['check', '--json']) == 0
  facts = json.loads(capsys.readouterr().out)
  assert facts['jax_backend'] == jax_backend() and facts['devices']
  assert (facts['warp_lang'] is not None) == physics.warp_available()
  assert facts['physics_backend'] == physics.default_impl()
  from mjxswarm.sim import cpu_cholesky
  assert facts['cpu_cholesky'] == ('per matrix' if cpu_cholesky.needed() else 'batched')
  smoke = facts['smoke_run']
  assert smoke['ok'] and smoke['finite'] and smoke['flags'] == [] and smoke['impl'] == facts['physics_backend']
  assert smoke['first_s'] > smoke['step_s'] > 0  # the first call compiles
  if facts['jax_backend'] == 'cpu':
    assert any("mjxswarm[cuda,warp]" in h for h in facts['hints'])


def jax_backend() -> str:
  import jax
  return jax.default_backend()


@pytest.mark.parametrize('smoke, needle', [
    (RuntimeError('no CUDA device'), 'failed: RuntimeError: no CUDA device'),
    (dict(ok=False, finite=False, flags=['nonfinite'], first_s=9.0, step_s=0.01), 'state NOT finite, flags nonfinite'),
])
def test_check_exits_1_when_the_smoke_run_fails(smoke, needle, capsys, monkeypatch):
  from mjxswarm import cli
  from mjxswarm.sim import diagnostics

  def smoke_run(impl):
    if isinstance(smoke, Exception):
      raise smoke
    return dict(smoke, impl=impl)

  monkeypatch.setattr(diagnostics, 'smoke_run', smoke_run)
  assert cli.main(['check']) == 1
  out = capsys.readouterr().out
  assert needle in out and out.rstrip().endswith('FAILED')


# ----------------------------------------------------------------------------- camera frame
def test_camera_bearing_is_taken_in_the_tilted_torso_frame():
  """docs/sensors.md: the camera is attached to the torso (Ch7 §7.2.2), so on a rolled robot
  its sectors tilt with it.  Robot 0 rolled 45° about its front axis sees robot 1's front LED
  (ahead and to the left) in the sector of the torso-frame bearing, which is not the sector
  a levelled (yaw-only) camera would light."""
  import math
  import types

  import jax.numpy as jp
  import mujoco
  import numpy as np

  from mjxswarm.sim import arenas, scene, sensors
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=2))
  s = sensors.Sensors(sc, sensors.SensorConfig('ch4'))
  d = mujoco.MjData(sc.model)
  a, b = sc.index.root_qpos
  d.qpos[a:a + 7] = [0, 0, 0.3, math.cos(math.pi / 8), 0, math.sin(math.pi / 8), 0]  # front +y, rolled 45°
  d.qpos[b:b + 7] = [-0.9, 0.9, 0.1, 1, 0, 0, 0]
  mujoco.mj_forward(sc.model, d)
  data = types.SimpleNamespace(site_xpos=jp.asarray(d.site_xpos), site_xmat=jp.asarray(d.site_xmat.reshape(-1, 3, 3)),
                               xpos=jp.asarray(d.xpos))
  cam = np.asarray(s.camera(data, jp.asarray([[False, False], [True, False]])))  # robot 1's front LED on
  rel = d.site_xpos[np.asarray(sc.index.led_site)[1, 0]] - d.site_xpos[sc.index.camera_site[0]]
  torso = d.site_xmat[sc.index.camera_site[0]].reshape(3, 3).T @ rel
  front = d.site_xmat[sc.index.camera_site[0]].reshape(3, 3)[:, 1]
  yaw = math.atan2(-front[0], front[1])  # the front's heading from +y; a levelled frame turns by it only
  level = np.array([[math.cos(yaw), math.sin(yaw), 0], [-math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]) @ rel

  def sector(local):  # 120° in 6 sectors, 0 rightmost; bearing 0 ahead (+y), + to the left (-x)
    return int((math.degrees(math.atan2(-local[0], local[1])) + 60) // 20)

  assert sector(torso) != sector(level)
  assert np.argwhere(cam[0]).tolist() == [[0, sector(torso), 0]]


# ----------------------------------------------------------------------------- preset fidelity
def test_ch4_exp1_settings_cost_the_same_robot_generations():
  """§4.3.2: 1-B runs "until 1100 generation to equalize the computational cost" with 1-A and
  1-C, which spend 1000 one-robot generations of 0-C before their 1000 ten-robot ones."""
  from mjxswarm.experiments import ch4

  def cost(setting, **kw):
    return sum(s.generations * s.scene.robots for s in ch4.ch4_exp1(setting, **kw).stages)

  assert [s.generations for s in ch4.ch4_exp1('1-B').stages] == [1100]
  assert [s.generations for s in ch4.ch4_exp1('1-A').stages] == [1000, 1000]
  assert cost('1-A') == cost('1-B') == cost('1-C') == 11_000
  assert [s.generations for s in ch4.ch4_exp1('1-C', seeded=False).stages] == [1000]


@pytest.mark.parametrize('setting', ['A', 'B', 'C', 'D', 'D1', 'D2'])
def test_ch7_fields_have_no_walls_and_the_blocks_lie_along_the_walk(setting):
  """Ch7 describes no walls (§7.2.1, §7.5: "the flat field", "the rough terrain field"); the
  block field lies under everything a line of robots can walk along +x in an episode at
  v_max (Table B.3), and D″'s two phases differ only in the ground."""
  from mjxswarm.experiments import ch7
  from mjxswarm.sim import arenas, scene
  config = ch7.ch7_line(setting)
  tasks = [config.task] + ([config.rough_task] if config.rough_task is not None else [])
  assert [type(t.scene.arena) for t in tasks] == {'D1': [arenas.Rough], 'D2': [arenas.Flat, arenas.Rough]}.get(
      setting, [arenas.Flat])
  for task in tasks:
    model = scene.build_scene(task.scene).model
    assert not [model.geom(i).name for i in range(model.ngeom) if 'wall' in model.geom(i).name]
    if isinstance(task.scene.arena, arenas.Rough):
      x0, x1, y0, y1 = task.scene.arena.terrain.region
      slots = scene.start_slots(task.scene)
      reach = task.episode_steps * task.reward_params.v_max  # 120 m
      assert x0 < slots[:, 0].min() and slots[:, 0].max() + reach <= x1
      assert y0 < slots[:, 1].min() and slots[:, 1].max() < y1
  if setting == 'D2':
    assert dataclasses.replace(tasks[1].scene, arena=tasks[0].scene.arena) == tasks[0].scene


def test_refusals_after_parsing_are_one_line_and_exit_2(tmp_path, capsys):
  """A config that parses but is refused when the run is set up (a batch too big for memory,
  more devices than JAX sees) ends in one line on stderr and exit 2, not a traceback."""
  from mjxswarm import cli

  for item, needle in (('population=1000000000', 'GiB'), ('devices=2', 'devices=2')):
    rc = cli.main(['evolve', 'ch4-exp0', '--set', item, '--out', str(tmp_path / item.split('=')[0])])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and 'Traceback' not in err, err
    assert err.strip().startswith('mjxswarm evolve: error:') and len(err.strip().splitlines()) == 1


def test_a_ppo_batch_too_big_for_memory_is_refused_before_compiling(tmp_path, capsys):
  """`mjxswarm train` with more parallel scenes than fit: the memory estimate refuses it (one
  line, exit 2) before the env is built or anything compiles."""
  from mjxswarm import cli

  t0 = time.perf_counter()
  args = ['train', 'ch7-line', '--set', 'ppo.actors=10000000', '--set', 'ppo.total_steps=100000000000']
  rc = cli.main(args + ['--out', str(tmp_path / 'run')])
  err = capsys.readouterr().err
  assert rc == 2 and 'GiB' in err and 'PPOConfig.actors' in err and 'Traceback' not in err, err
  assert time.perf_counter() - t0 < 30  # no compilation


@pytest.mark.parametrize(
  'argv',
  [
    ['info', 'ch7-line', '--sett', 'D'],  # not read as --setting (nor as --set)
    ['evolve', 'demo', '--gen', '2', '--out', 'x'],
    ['analyze', 'compare', 't.csv', '--val', 'total', '--out', 'x'],
    ['demo', '--gen', '2'],
  ],
)
def test_an_abbreviated_option_is_refused_not_read_as_another(argv, capsys, nothing_compiles):
  """`--set` must not silently become `--setting` (nor `--gen` `--generations`): argparse's
  prefix matching is off in every command."""
  code, err = _cli(argv, capsys)
  assert code == 2 and 'unrecognized arguments' in err, err
