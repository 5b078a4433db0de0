"""The command line and packaging: what a user types first.

Argument handling and output are checked by calling ``mjxswarm.cli.main`` in this process (a
subprocess costs 5-10 s of imports); one test runs the installed ``mjxswarm`` script itself,
and one installs the package (not editable) and finds its assets from another folder."""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture
def cli(capsys, monkeypatch):
  """Runs ``mjxswarm.cli.main(args)`` here: (exit code, stdout, stderr).  main() may set
  MUJOCO_GL / PYOPENGL_PLATFORM for the process; they are restored afterwards."""
  from mjxswarm import cli as cli_module
  for var in ('MUJOCO_GL', 'PYOPENGL_PLATFORM'):
    if var in os.environ:
      monkeypatch.setenv(var, os.environ[var])
    else:
      monkeypatch.delenv(var, raising=False)

  def run(*args):
    capsys.readouterr()
    try:
      code = cli_module.main(list(args))
    except SystemExit as e:
      code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err

  return run


def _check_step_facts(facts):
  for key in ('robots', 'nq', 'nv', 'ngeom', 'contact_budget', 'backend'):
    assert key in facts
  assert facts['robots'] == 3
  assert facts['nq'] == 3 * 19 and facts['nv'] == 3 * 18  # free joint + 12 hinges per robot
  assert facts['contact_budget']['contacts'] == 12 * 3 + 8
  assert facts['backend'] in ('jax', 'warp')


def test_scene_facts_from_python_match_the_command_and_name_a_bad_backend(cli):
  """``mjxswarm.sim.diagnostics.scene_facts`` is what ``mjxswarm info`` prints, callable from a
  notebook; a backend other than jax/warp is refused naming the allowed ones."""
  from mjxswarm.sim import arenas, diagnostics, physics, scene
  cfg = scene.SceneConfig(arena=arenas.arena_config('step'), robots=3)
  facts = diagnostics.scene_facts(cfg, physics.PhysicsConfig(), 'jax')
  _check_step_facts(facts)
  code, out, err = cli('info', '--arena', 'step', '--robots', '3', '--impl', 'jax', '--json')
  assert code == 0, err
  assert json.loads(out) == json.loads(json.dumps(facts))
  with pytest.raises(ValueError, match=r"impl: 'cuda'; allowed: \['jax', 'warp'\]"):
    diagnostics.scene_facts(cfg, physics.PhysicsConfig(), 'cuda')


def test_info_json_reports_scene_facts(cli, tmp_path, monkeypatch):
  monkeypatch.chdir(tmp_path)  # needs nothing from the working directory
  code, out, err = cli('info', '--arena', 'step', '--robots', '3', '--json')
  assert code == 0, err
  _check_step_facts(json.loads(out))


def test_info_set_shows_a_variant_before_it_runs(cli):
  """``info PRESET --set K=V`` prints the config an ``evolve``/``train`` with the same items
  would use (every stage, the scene's sizes), and refuses a bad item or a non-preset."""
  code, out, err = cli('info', 'ch5-path', '--setting', '2', '--set', 'sensors.camera.range=8', '--set',
                       'stage1.robots=3', '--json')
  assert code == 0, err
  facts = json.loads(out)
  assert [s['sensors']['camera']['range'] for s in facts['stages']] == [8.0, 8.0]
  assert facts['stages'][1]['robots'] == 3 and facts['nq'] == 3 * 19
  code, out, err = cli('info', 'ch7-line', '--set', 'robots=2', '--json')
  assert code == 0 and json.loads(out)['nq'] == 2 * 19, err
  code, _, err = cli('info', 'ch5-path', '--set', 'sensors.camera.rang=8')
  assert code == 2 and "CameraConfig has no field 'rang'" in err
  code, _, err = cli('info', 'ch5-path', '--set', 'steps=abc')
  assert code == 2 and 'error: --set steps=abc: expected an int\n' in err  # the item named once
  code, _, err = cli('info', 'flat', '--set', 'robots=2')
  assert code == 2 and "'flat' is not a preset" in err


def _installed_script() -> pathlib.Path:
  """The ``mjxswarm`` console script that installing the package put beside this Python."""
  name = 'mjxswarm.exe' if os.name == 'nt' else 'mjxswarm'
  for scheme in (None, f'{os.name}_user'):
    folder = sysconfig.get_path('scripts') if scheme is None else sysconfig.get_path('scripts', scheme)
    if folder and (pathlib.Path(folder) / name).exists():
      return pathlib.Path(folder) / name
  found = shutil.which(name)
  assert found, 'no mjxswarm script installed (pip install -e .)'
  return pathlib.Path(found)


def test_installed_entry_point_runs_the_cli(tmp_path):
  """The ``mjxswarm`` script (project.scripts) starts the same command line in a fresh
  process, from an unrelated folder, and exits 0 with the facts on stdout."""
  run = subprocess.run([str(_installed_script()), 'info', '--arena', 'step', '--robots', '3', '--json'],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
  assert run.returncode == 0, run.stderr
  _check_step_facts(json.loads(run.stdout))


@pytest.mark.parametrize('args, needle', [
    (('info', '--arena', 'moon', '--robots', '2'), '--arena'),
    (('info', '--arena', 'flat', '--robots', '0'), '--robots'),
    (('info', 'no-such-preset'), 'no-such-preset'),
])
def test_bad_input_exits_2_naming_the_argument(cli, args, needle):
  code, out, err = cli(*args)
  assert code == 2, (out, err)
  assert needle in err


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
def test_info_layout_reports_obs_size_and_slices(cli, layout, size):
  code, out, err = cli('info', '--layout', layout, '--json')
  assert code == 0, err
  d = json.loads(out)
  assert d['obs_size'] == size
  parts = d['parts']
  assert parts['camera']['start'] == 0 and max(p['stop'] for p in parts.values()) == size
  assert sum(p['size'] for p in parts.values()) == size
  assert ('ground' in parts) == (layout == 'ch5') and ('compass' in parts) == (layout != 'ch5')
  code, _, err = cli('info', '--layout', 'ch9')
  assert code == 2 and "allowed: ['ch3', 'ch4', 'ch5', 'ch6', 'ch7']" in err
