"""What a new user meets at the command line: stdout that holds only the command's output
(with or without warp-lang), an unwritable --out refused before anything compiles, messages
while programs compile, Ctrl-C that leaves a run to --resume exactly, and `mjxswarm check`."""
import json
import os
import pathlib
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
