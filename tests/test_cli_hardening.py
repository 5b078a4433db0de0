"""What a new user meets at the command line: stdout that holds only the command's output
(with or without warp-lang), an unwritable --out refused before anything compiles, messages
while programs compile, Ctrl-C that leaves a run to --resume exactly, and `mjxswarm check`."""
import contextlib
import json
import os
import pathlib
import shutil
import subprocess
import sys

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
