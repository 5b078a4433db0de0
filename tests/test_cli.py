"""The command line and packaging: what a user types first."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _cli(*args, cwd=None):
  return subprocess.run([sys.executable, '-m', 'mjxswarm.cli', *args], capture_output=True,
                        text=True, cwd=cwd, timeout=300)


def test_info_json_reports_scene_facts(tmp_path):
  out = _cli('info', '--arena', 'step', '--robots', '3', '--json', cwd=tmp_path)
  assert out.returncode == 0, out.stderr
  facts = json.loads(out.stdout)
  for key in ('robots', 'nq', 'nv', 'ngeom', 'contact_budget', 'backend'):
    assert key in facts
  assert facts['robots'] == 3
  assert facts['nq'] == 3 * 19 and facts['nv'] == 3 * 18  # free joint + 12 hinges per robot
  assert facts['contact_budget']['contacts'] == 12 * 3 + 8
  assert facts['backend'] in ('jax', 'warp')


@pytest.mark.parametrize('args, needle', [
    (('info', '--arena', 'moon', '--robots', '2'), '--arena'),
    (('info', '--arena', 'flat', '--robots', '0'), '--robots'),
    (('info', 'no-such-preset'), 'no-such-preset'),
])
def test_bad_input_exits_2_naming_the_argument(args, needle):
  out = _cli(*args)
  assert out.returncode == 2
  assert needle in out.stderr


@pytest.mark.slow
def test_installed_package_finds_its_assets_from_any_directory(tmp_path):
  """A non-editable install carries xml/ as package data (run from an unrelated folder)."""
  target = tmp_path / 'site'
  build = subprocess.run([sys.executable, '-m', 'pip', 'install', '-q', '--no-deps',
                          '--target', str(target), str(ROOT)], capture_output=True, text=True,
                         timeout=600)
  assert build.returncode == 0, build.stderr
  work = tmp_path / 'elsewhere'
  work.mkdir()
  code = ('import mjxswarm, mujoco; from mjxswarm.sim import assets, robot; '
          'p = assets.xml_path("hexapod.xml"); print(p); '
          'm = robot.robot_spec().compile(); print(m.nu)')
  env = dict(os.environ, PYTHONPATH=str(target))
  run = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, cwd=work,
                       env=env, timeout=300)
  assert run.returncode == 0, run.stderr
  path, nu = run.stdout.split()
  assert pathlib.Path(path).is_relative_to(target)  # the installed copy, not the checkout
  assert int(nu) == 12


@pytest.mark.parametrize('layout, size', [('ch4', 56), ('ch5', 55), ('ch7', 68)])
def test_info_layout_reports_obs_size_and_slices(layout, size):
  out = _cli('info', '--layout', layout, '--json')
  assert out.returncode == 0, out.stderr
  d = json.loads(out.stdout)
  assert d['obs_size'] == size
  parts = d['parts']
  assert parts['camera']['start'] == 0 and max(p['stop'] for p in parts.values()) == size
  assert sum(p['size'] for p in parts.values()) == size
  assert ('ground' in parts) == (layout == 'ch5') and ('compass' in parts) == (layout != 'ch5')
  bad = _cli('info', '--layout', 'ch9')
  assert bad.returncode == 2 and "allowed: ['ch3', 'ch4', 'ch5', 'ch6', 'ch7']" in bad.stderr
