"""The ``mjxswarm`` command: ``info``, ``check``, ``render``, ``evolve``, ``train`` and ``demo``.

``mjxswarm info --arena step --robots 10 --json`` prints a scene's facts without compiling
any JAX code; ``mjxswarm check`` checks the set-up (devices, backends, a one-step physics
smoke run); ``mjxswarm render step --robots 10 --steps 15 --out step.png`` settles a
swarm with zero action and saves a picture; ``mjxswarm evolve PRESET`` / ``mjxswarm train
PRESET`` run an experiment; ``mjxswarm demo ...`` hands its arguments to
``mjxswarm.experiments.demo.main`` (the ``demo`` preset through the evolution engine).

A scene is named by an arena (``--arena`` or the positional ``preset``) or by a preset of
the one registry ``mjxswarm.experiments.presets.EXPERIMENTS``.  Bad input exits with code 2
before anything is compiled, naming the argument and the allowed values.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from typing import Callable, List, Optional

import numpy as np

from mjxswarm import cliargs


def _experiments():
  from mjxswarm.experiments import presets  # pylint: disable=import-outside-toplevel

  return presets


def _recipes():
  from mjxswarm.experiments import recipes  # pylint: disable=import-outside-toplevel

  return recipes


# --------------------------------------------------------------------------- arguments
def _int_in(lo: int, hi: Optional[int] = None) -> Callable[[str], int]:
  """argparse type: an int in lo..hi (hi None: no upper bound)."""
  allowed = f'an int >= {lo}' if hi is None else f'an int in {lo}..{hi}'

  def parse(text: str) -> int:
    try:
      n = int(text)
    except ValueError:
      raise argparse.ArgumentTypeError(f'must be {allowed}, got {text!r}') from None
    if n < lo or (hi is not None and n > hi):
      raise argparse.ArgumentTypeError(f'must be {allowed}, got {n}')
    return n

  return parse


_robots, _nonneg, _pixels = _int_in(1), _int_in(0), _int_in(16, 8192)


def _minutes(text: str) -> float:
  """argparse type of --max-minutes: a finite number > 0."""
  try:
    v = float(text)
  except ValueError:
    raise argparse.ArgumentTypeError(f'must be a number of minutes > 0, got {text!r}') from None
  if not (math.isfinite(v) and v > 0):
    raise argparse.ArgumentTypeError(f'must be a finite number of minutes > 0, got {text}')
  return v


def _vec3(text: str) -> tuple:
  try:
    v = tuple(float(t) for t in text.split(','))
  except ValueError:
    v = ()
  if len(v) != 3:
    raise argparse.ArgumentTypeError(f'must be three comma-separated numbers x,y,z, got {text!r}')
  return v


def _scene_args(p: argparse.ArgumentParser, *, positional_help: str):
  from mjxswarm.sim import arenas, robot

  p.add_argument('preset', nargs='?', default=None, metavar='preset', help=positional_help)
  p.add_argument('--arena', choices=sorted(arenas.ARENAS), default=None, help='arena (default: flat, or the preset\'s)')
  p.add_argument(
    '--robots', type=_robots, default=None, metavar='N', help='number of robots, >= 1 (default: 1, or the preset\'s)'
  )
  p.add_argument(
    '--joint-range',
    choices=sorted(robot.JOINT_RANGES),
    default=None,
    help='joint-range variant (default: wide; narrow is Ch3)',
  )
  p.add_argument(
    '--shell', choices=sorted(robot.SHELLS), default=None, help='shell variant (default: normal; thick is Ch6)'
  )
  p.add_argument(
    '--impl',
    choices=['jax', 'warp'],
    default=None,
    help='physics backend (default: warp on a GPU with warp-lang, else jax)',
  )


def build_parser() -> argparse.ArgumentParser:
  from mjxswarm.sim import arenas, render

  parser = cliargs.argument_parser(prog='mjxswarm', description='Swarms of hexapod robots on MuJoCo MJX.')
  parser.add_argument('--version', action='version', version=f'mjxswarm {_version("mjxswarm")}')
  sub = parser.add_subparsers(
    dest='command', metavar='{info,check,render,evolve,train,demo,analyze}', parser_class=cliargs.argument_parser
  )
  sub.required = True
  names = f'an arena ({", ".join(sorted(arenas.ARENAS))}) or a preset'

  info = sub.add_parser(
    'info',
    help='print the facts of a scene (no compilation)',
    description='Print the facts of a scene: sizes, contact budget, '
    'physics backend and versions.  Compiles no JAX code.',
  )
  _scene_args(info, positional_help=f'{names}; `mjxswarm info --list` lists them')
  info.add_argument('--json', action='store_true', help='print one JSON object')
  info.add_argument('--list', action='store_true', help='list the arenas and presets and exit')
  info.add_argument(
    '--setting', default=None, help="a preset's setting (e.g. 0-A, 1-C; ch7-line: D, or a comma list A,B,C,D)"
  )
  info.add_argument(
    '--layout',
    default=None,
    metavar='NAME',
    help='print an observation layout instead (ch3, ch4, ch5, ch6, ch7): obs_size, the slice of every part, the camera',
  )
  info.add_argument(
    '--set',
    action='append',
    default=[],
    metavar='KEY=VALUE',
    help="a preset's values after evolve's / train's --set overrides, e.g. sensors.camera.range=8 (repeatable)",
  )
  info.set_defaults(handler=_cmd_info, parser=info)

  rnd = sub.add_parser(
    'render',
    help='settle a swarm and save a PNG',
    description='Reset a scene with --seed, step it --steps control steps '
    'with zero action (the robots settle onto their feet), save a PNG.',
  )
  _scene_args(rnd, positional_help=names)
  rnd.add_argument('--out', required=True, metavar='FILE.png', help='output PNG path')
  rnd.add_argument(
    '--steps',
    type=_nonneg,
    default=15,
    metavar='K',
    help='control steps (30 Hz) with zero action before rendering (default 15)',
  )
  rnd.add_argument('--seed', type=int, default=0, help='reset key seed (default 0)')
  rnd.add_argument('--width', type=_pixels, default=960, help='image width (default 960)')
  rnd.add_argument('--height', type=_pixels, default=540, help='image height (default 540)')
  rnd.add_argument(
    '--camera',
    default='overview',
    metavar='CAM',
    help=f'camera: {", ".join(render.CAMERAS)} (default overview: the swarm and the arena\'s targets or step)',
  )
  rnd.add_argument('--lookat', type=_vec3, default=None, metavar='X,Y,Z', help='override the camera target point (m)')
  rnd.add_argument('--distance', type=float, default=None, help='override camera distance (m)')
  rnd.add_argument('--azimuth', type=float, default=None, help='override camera azimuth (deg)')
  rnd.add_argument('--elevation', type=float, default=None, help='override camera elevation (deg, negative looks down)')
  rnd.add_argument(
    '--fovy', type=float, default=None, help='vertical field of view (deg, default 45); narrow (e.g. 12) is telephoto'
  )
  rnd.add_argument(
    '--leds',
    choices=['off', 'front', 'rear', 'both'],
    default='off',
    help='LED switches held during the steps (default off)',
  )
  rnd.set_defaults(handler=_cmd_render, parser=rnd)

  evo = sub.add_parser(
    'evolve',
    help='run a thesis evolution preset',
    description='Evolve controllers with a preset (mjxswarm info --list): '
    'all trials in one vmapped program, generations in jitted chunks, a run '
    'directory with config.json, metrics.csv, checkpoints, best genomes, '
    'fitness.png.',
  )
  evo.add_argument('preset', help='an evolution preset (`mjxswarm info --list`: ch3-step, ch4-exp0, ch4-exp1, ...)')
  evo.add_argument('--setting', default=None, help='the preset setting (e.g. 0-C, 1-A; `mjxswarm info PRESET`)')
  evo.add_argument(
    '--trials',
    type=_int_in(1),
    default=None,
    help='independent trials (vmapped; per point with --sweep, and per setting of a list: --setting A,C)',
  )
  evo.add_argument(
    '--generations', type=_int_in(1), default=None, help='generations of every stage (default: the preset, 1000)'
  )
  evo.add_argument(
    '--set',
    action='append',
    default=[],
    metavar='KEY=VALUE',
    help='override a config value, e.g. steps=300, es.sigma_max=0.1, fitness.k2=0, stage1.generations=50 (repeatable)',
  )
  evo.add_argument(
    '--sweep',
    action='append',
    default=[],
    metavar='KEY=V1,V2,...',
    help='run these values of a strategy/fitness parameter side by side in the '
    'same vmapped program, --trials trials each (repeatable: the product), e.g. '
    'fitness.delta.posture.c5=1.5e-4,2.86e-5; metrics.csv gets a sweep column',
  )
  evo.add_argument('--out', default=None, metavar='DIR', help='run directory (default runs/<preset>-<setting>)')
  evo.add_argument('--resume', action='store_true', help='continue the run in --out from its checkpoint')
  evo.add_argument(
    '--init-from',
    default=None,
    metavar='DIR[:T,...]',
    help="start from an earlier run's final population (e.g. Exp-1 from Exp-0); :T,... only those "
    'of its trials (e.g. one sweep point of it)',
  )
  evo.add_argument(
    '--init-genome',
    default=None,
    metavar='FILE.npy[:ROW[,ROW...]]',
    help='start every trial around a saved genome (a row of an earlier run\'s '
    'best_genomes.npy; without :ROW one row per trial, or a single genome; '
    ':4,3,7 picks those rows, one per trial)',
  )
  evo.add_argument('--impl', choices=['jax', 'warp'], default=None, help='physics backend')
  evo.add_argument(
    '--max-minutes',
    type=_minutes,
    default=None,
    help='stop before a chunk that would end past this wall time (judged by the last chunk, scaled to the next '
    "one's control steps, plus a compilation where one is ahead; at least one runs), leaving a checkpoint to --resume",
  )
  evo.add_argument('--no-progress', action='store_true', help='no progress bar')
  cliargs.compile_cache_arg(evo)
  evo.set_defaults(handler=_cmd_evolve, parser=evo)

  trn = sub.add_parser(
    'train',
    help='train a shared swarm policy with PPO (Ch7)',
    description='PPO for the swarm: all seeds in one vmapped program, updates '
    'in jitted chunks, a run directory with config.json, metrics.csv and '
    'checkpoints.',
  )
  trn.add_argument('preset', help='a PPO preset (ch7-line)')
  trn.add_argument(
    '--setting',
    default=None,
    help='the preset\'s setting (ch7-line: reward setting A, B, C, D, D1 (D′), D2 (D″); default D), '
    'or a comma list of A-D (e.g. A,B,C,D): those settings side by side in one program, --seeds each',
  )
  trn.add_argument('--seeds', type=_int_in(1), default=None, help='learning trials (vmapped; per setting)')
  trn.add_argument(
    '--set',
    action='append',
    default=[],
    metavar='KEY=VALUE',
    help='override, e.g. ppo.total_steps=200000, episode_steps=500, reward.k2=0.5',
  )
  trn.add_argument('--out', default=None, metavar='DIR')
  trn.add_argument('--resume', action='store_true')
  trn.add_argument('--impl', choices=['jax', 'warp'], default=None)
  trn.add_argument(
    '--max-minutes',
    type=_minutes,
    default=None,
    help='stop before a chunk that would end past this wall time (judged by the last chunk; at least one runs), leaving a checkpoint to --resume',
  )
  trn.add_argument('--no-progress', action='store_true')
  cliargs.compile_cache_arg(trn)
  trn.set_defaults(handler=_cmd_train, parser=trn)

  chk = sub.add_parser(
    'check',
    help='check the set-up: devices, backends, a one-step physics smoke run',
    description='Print the devices JAX sees, its backend, whether warp-lang is installed and '
    'which physics backend runs would use, then run one control step of a tiny scene (one '
    'robot on the flat field, two scenes vmapped) on it and say how long it took and whether '
    'the state stayed finite.  Exits 1 if the smoke run fails.',
  )
  chk.add_argument(
    '--impl', choices=['jax', 'warp'], default=None, help='physics backend to check (default: the one runs would use)'
  )
  chk.add_argument('--json', action='store_true', help='print one JSON object')
  chk.set_defaults(handler=_cmd_check, parser=chk)

  # listed for --help only: main() hands these commands their arguments before parsing
  sub.add_parser('demo', help='run the demo (arguments go to mjxswarm.experiments.demo)', add_help=False)
  sub.add_parser(
    'analyze',
    help='re-evaluate, compare, plot, film and report runs (arguments go to mjxswarm.analyze)',
    add_help=False,
  )
  return parser


# --------------------------------------------------------------------------- scenes
def _preset_error(parser, name: str):
  from mjxswarm.sim import arenas

  parser.error(
    f'argument preset: unknown preset {name!r}; allowed: arenas {sorted(arenas.ARENAS)}, '
    f'presets {sorted(_experiments().EXPERIMENTS)}'
  )


def _preset_config(args, parser):
  """The positional preset's config at ``--setting``, with ``--set`` overrides where the
  command has them (``info``); a bad setting or item is a usage error naming it."""
  sets = list(getattr(args, 'set', None) or [])
  try:
    if not sets:
      return _experiments().preset(args.preset, getattr(args, 'setting', None))
    kind = _experiments().get(args.preset).kind
    return _recipes().Recipe(kind=kind, preset=args.preset, setting=args.setting, overrides=sets).config()
  except ValueError as e:
    parser.error(str(e))


def _resolve(args, parser, made=None):
  """(SceneConfig, PhysicsConfig) from the positional preset (its config ``made`` where the
  caller has built it already) and the explicit flags."""
  from mjxswarm.sim import arenas, physics, scene

  scene_cfg, physics_cfg = None, None
  arena_name = args.arena
  if args.preset is not None:
    if args.preset in arenas.ARENAS:
      if arena_name is not None and arena_name != args.preset:
        parser.error(
          f'argument --arena: {arena_name!r} contradicts the positional arena {args.preset!r}; give one of them'
        )
      arena_name = args.preset
    elif args.preset in _experiments().EXPERIMENTS:
      made = made if made is not None else _preset_config(args, parser)
      if isinstance(made, scene.SceneConfig):
        scene_cfg = made
      elif isinstance(getattr(made, 'scene', None), scene.SceneConfig):
        scene_cfg = made.scene
        physics_cfg = getattr(made, 'physics', None)
      else:
        raise TypeError(
          f'preset {args.preset!r} made {type(made).__name__}; expected a SceneConfig '
          'or an object with a .scene SceneConfig'
        )
    else:
      _preset_error(parser, args.preset)
  try:
    if scene_cfg is None:
      scene_cfg = scene.SceneConfig(arena=arenas.arena_config(arena_name or 'flat'))
    elif arena_name is not None and arena_name != scene_cfg.arena.name:
      scene_cfg = dataclasses.replace(scene_cfg, arena=arenas.arena_config(arena_name), placement=None)
    if args.robots is not None and args.robots != scene_cfg.robots:
      # a Placement does not depend on the number of robots: a preset's layout is kept
      scene_cfg = dataclasses.replace(scene_cfg, robots=args.robots)
    rc = scene_cfg.robot
    if args.joint_range is not None:
      rc = dataclasses.replace(rc, joint_range=args.joint_range)
    if args.shell is not None:
      rc = dataclasses.replace(rc, shell=args.shell)
    if rc != scene_cfg.robot:
      scene_cfg = dataclasses.replace(scene_cfg, robot=rc)
    physics_cfg = physics_cfg or physics.PhysicsConfig()
    if args.impl is not None:
      physics_cfg = dataclasses.replace(physics_cfg, impl=args.impl)
  except ValueError as e:
    parser.error(str(e))
  impl = physics_cfg.impl or physics.default_impl()
  if impl == 'warp' and not physics.warp_available():
    parser.error("argument --impl: 'warp' needs warp-lang (pip install 'mjxswarm[warp]'); allowed here: ['jax']")
  return scene_cfg, physics_cfg, impl


def _version(dist: str) -> str:
  from importlib import metadata

  try:
    return metadata.version(dist)
  except metadata.PackageNotFoundError:
    return 'not installed'


# --------------------------------------------------------------------------- commands
def _cmd_info(args, parser) -> int:
  from mjxswarm import runio
  from mjxswarm.sim import arenas, diagnostics

  if args.list:
    print('arenas: ' + ', '.join(sorted(arenas.ARENAS)))
    experiments = _experiments().EXPERIMENTS
    print('presets: ' + ', '.join(sorted(experiments)))
    for name, e in sorted(experiments.items()):
      combine = f"; {','.join(e.combinable)} as a comma list" if e.combinable else ''
      settings = f" [settings {', '.join(e.settings)}; default {e.default}{combine}]" if e.settings else ''
      print(f'  {name} ({e.kind}): {e.help}{settings}')
    return 0
  if args.layout is not None:
    from mjxswarm.sim import sensors

    if args.layout not in sensors.LAYOUTS:
      parser.error(f'argument --layout: {args.layout!r}; allowed: {sorted(sensors.LAYOUTS)}')
    facts = sensors.layout_info(args.layout)
    if args.json:
      print(json.dumps(runio.plain(facts)))
      return 0
    print(f"layout {facts['layout']}: obs_size {facts['obs_size']}")
    for k, v in facts['parts'].items():
      print(f"  {k:<12} [{v['start']:>2}, {v['stop']:>2})  {v['what']}")
    print('  camera: ' + ', '.join(f'{a}={b}' for a, b in facts['camera'].items()))
    return 0
  is_preset = args.preset is not None and args.preset in _experiments().EXPERIMENTS
  if args.set and not is_preset:
    if args.preset is not None and args.preset not in arenas.ARENAS:
      _preset_error(parser, args.preset)
    parser.error(f'argument --set: overrides a preset\'s config; {args.preset!r} is not a preset')
  made = _preset_config(args, parser) if is_preset else None  # built once, for the scene and the facts
  scene_cfg, physics_cfg, impl = _resolve(args, parser, made)
  facts = diagnostics.scene_facts(scene_cfg, physics_cfg, impl)
  if is_preset:
    extra = made.facts() if hasattr(made, 'facts') else {}
    facts = {'preset': args.preset, **runio.plain(extra), **facts}
  if args.json:
    print(json.dumps(facts, sort_keys=False))
    return 0
  width = max(len(k) for k in facts)
  for k, v in facts.items():
    if isinstance(v, dict):
      v = ', '.join(f'{a}={b}' for a, b in v.items())
    print(f'{k:<{width}}  {v}')
  return 0


def _cmd_check(args, parser) -> int:
  import jax
  from mjxswarm import runio
  from mjxswarm.sim import cpu_cholesky, diagnostics, physics

  facts = dict(
    devices=[f'{d.platform}:{d.id} {d.device_kind}' for d in jax.devices()],
    jax_backend=jax.default_backend(),
    warp_lang=_version('warp-lang') if physics.warp_available() else None,
  )
  impl = args.impl or physics.default_impl()
  if impl == 'warp' and not physics.warp_available():
    parser.error("argument --impl: 'warp' needs warp-lang (pip install 'mjxswarm[warp]'); allowed here: ['jax']")
  facts['physics_backend'] = impl
  facts['cpu_cholesky'] = 'per matrix' if cpu_cholesky.installed() else 'batched'
  facts['versions'] = {k: v for k, v in diagnostics.package_versions().items() if k != 'warp-lang'}
  if not args.json:
    for k, v in facts.items():
      v = ', '.join(f'{a} {b}' for a, b in v.items()) if isinstance(v, dict) else v
      print(f'{k:<16} {", ".join(v) if isinstance(v, list) else ("not installed" if v is None else v)}')
    print(
      f'{"smoke run":<16} one control step of {diagnostics.SMOKE_SCENES} scenes of one robot on the flat field ({impl}) …',
      flush=True,
    )
  try:
    smoke = diagnostics.smoke_run(impl)
  except Exception as e:  # pylint: disable=broad-except  (the set-up is what is being checked)
    smoke = dict(impl=impl, ok=False, error=f'{type(e).__name__}: {e}')
  facts['smoke_run'] = smoke
  hints = []
  if facts['jax_backend'] == 'cpu':
    hints.append("JAX sees no GPU: an NVIDIA GPU needs its driver and pip install 'mjxswarm[cuda,warp]'")
  elif facts['warp_lang'] is None:
    hints.append("no warp-lang: pip install 'mjxswarm[warp]' for the fast physics backend on the GPU")
  facts['hints'] = hints
  if args.json:
    print(json.dumps(runio.plain(facts)))
  else:
    if 'error' in smoke:
      print(f'{"":<16} failed: {smoke["error"]}')
    else:
      state = 'finite' if smoke['finite'] else 'NOT finite'
      flags = f', flags {", ".join(smoke["flags"])}' if smoke['flags'] else ', no flags'
      print(
        f'{"":<16} {smoke["first_s"]:.1f} s for the first call (compilation included), '
        f'{1e3 * smoke["step_s"]:.2f} ms for the next; state {state}{flags}'
      )
    for h in hints:
      print(f'{"hint":<16} {h}')
    print(f'{"result":<16} {"ok" if smoke["ok"] else "FAILED"}')
  return 0 if smoke['ok'] else 1


def _cmd_render(args, parser) -> int:
  if not args.out.lower().endswith('.png'):
    parser.error(f'argument --out: {args.out!r} must end in .png')
  if args.camera not in ('swarm', 'overview') and not args.camera.startswith('track:'):
    parser.error(f"argument --camera: {args.camera!r}; allowed: 'overview', 'swarm', 'track:<i>'")
  if args.fovy is not None and not 1.0 <= args.fovy <= 120.0:
    parser.error(f'argument --fovy: {args.fovy}; allowed: 1 .. 120 degrees')
  from mjxswarm import runio

  try:
    runio.check_writable(args.out, folder=False)
  except ValueError as e:
    parser.error(f'argument --out: {e}')
  scene_cfg, physics_cfg, impl = _resolve(args, parser)
  if args.camera.startswith('track:'):
    tail = args.camera.split(':', 1)[1]
    if not tail.isdigit() or int(tail) >= scene_cfg.robots:
      parser.error(f'argument --camera: {args.camera!r}; robot index must be in 0..{scene_cfg.robots - 1}')
  import pathlib
  import time
  import jax
  import jax.numpy as jp
  from mjxswarm.sim import physics, render, scene

  t0 = time.time()
  env = physics.Env(scene.build_scene(scene_cfg), dataclasses.replace(physics_cfg, impl=impl))
  leds = {'off': (0.0, 0.0), 'front': (1.0, 0.0), 'rear': (0.0, 1.0), 'both': (1.0, 1.0)}[args.leds]
  action = jp.concatenate([jp.zeros((env.robots, 12)), jp.tile(jp.asarray(leds), (env.robots, 1))], 1)
  steps = args.steps

  @jax.jit
  def settle(key):
    state = env.reset(key)
    state = jax.lax.fori_loop(0, steps, lambda _, s: env.step(s, action), state)
    return state.replace(leds=action[:, 12:] > 0.5)

  state = jax.block_until_ready(settle(jax.random.key(args.seed)))
  bad = physics.describe_flags(state.flags)
  if bad:
    print(f'mjxswarm render: warning: scene flags {bad} after {steps} steps', file=sys.stderr)
  pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)  # creatable: checked above
  render.render_state(
    env,
    state,
    args.out,
    width=args.width,
    height=args.height,
    camera=args.camera,
    lookat=args.lookat,
    distance=args.distance,
    azimuth=args.azimuth,
    elevation=args.elevation,
    fovy=args.fovy,
  )
  print(
    f'{args.out}: {scene_cfg.arena.name}, {env.robots} robots, {steps} steps, impl={env.impl}, {time.time() - t0:.1f} s'
  )
  return 0


def _run_dir(args, parser, default: str):
  """``--out`` (or ``default``), checked against ``--resume`` before anything compiles."""
  from mjxswarm import runio

  try:
    return runio.check_run_dir(args.out or default, args.resume)
  except ValueError as e:
    parser.error(str(e))


INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT, as a shell reports it)."""


def _interrupted(command: str, out) -> int:
  """After Ctrl-C: one line saying where the run in ``out`` stands and how to continue it."""
  from mjxswarm import runio

  try:
    meta = runio.checkpoint_meta(out)
  except (OSError, ValueError):
    print(f'mjxswarm {command}: interrupted before the first checkpoint; {out} holds no run to resume', file=sys.stderr)
  else:
    where = ', '.join(f'{k} {v}' for k, v in meta.items())
    print(
      f'mjxswarm {command}: interrupted; {out} keeps its last checkpoint ({where}): '
      'run the same command with --resume to continue exactly',
      file=sys.stderr,
    )
  return INTERRUPTED


def _evolve_default_out(args) -> str:
  return f'runs/{args.preset}-{args.setting or "default"}'


def _begun_seeded(args, presets) -> bool:
  """Whether the run that ``--resume`` continues has the preset's seeding stages: a run
  begun with ``--init-genome`` or ``--init-from`` has only the later ones (its config.json
  says which), and resumes as it was begun without repeating that flag."""
  import json
  import pathlib

  cfg = pathlib.Path(args.out or _evolve_default_out(args)) / 'config.json'
  try:
    names = [st['name'] for st in json.loads(cfg.read_text())['stages']]
  except (OSError, ValueError, KeyError, TypeError):
    return True  # _run_dir and check_resume report what is wrong with the directory
  later = [st.name for st in presets.preset(args.preset, args.setting, seeded=False).stages]
  return names != later


def _init_from(spec: str):
  """``DIR`` or ``DIR:T,T,...`` -> ``(DIR, picks or None)``."""
  head, sep, tail = spec.rpartition(':')
  if sep and head and tail and all(t.strip().isdigit() for t in tail.split(',')):
    return head, [int(t) for t in tail.split(',')]
  return spec, None


def _cmd_evolve(args, parser) -> int:
  from mjxswarm.evo import evolve  # pylint: disable=import-outside-toplevel
  from mjxswarm.evo import seeding
  from mjxswarm.experiments import presets, recipes

  try:
    presets.get(args.preset, 'evolve')
  except ValueError as e:
    parser.error(f'argument preset: {e}')
  try:
    seeded = args.init_from is None and args.init_genome is None
    if args.resume and seeded:
      seeded = _begun_seeded(args, presets)
    items = list(args.set)
    if args.generations is not None:
      items.insert(0, f'generations={args.generations}')
    if args.impl is not None:
      items.append(f'physics.impl={args.impl}')
    recipe = recipes.Recipe('evolve', args.preset, args.setting, tuple(items), tuple(args.sweep), args.trials, seeded)
    if args.resume:
      recipe = recipe.resumed(args.out or _evolve_default_out(args), budget=args.generations)
    config = recipe.config()
  except ValueError as e:
    parser.error(str(e).replace('EvolveConfig.sweep', 'argument --sweep'))
  init_state = None
  if args.init_from is not None and args.init_genome is not None:
    parser.error('argument --init-genome: not allowed with --init-from')
  if args.init_genome is not None:
    from mjxswarm import runio  # pylint: disable=import-outside-toplevel

    try:
      genomes, _ = runio.load_genomes(args.init_genome)
      init_state = seeding.population_from_genomes(config, genomes)
    except (OSError, ValueError) as e:
      parser.error(f'argument --init-genome: {e}')
  out = _run_dir(args, parser, _evolve_default_out(args))
  if args.init_from is not None:
    try:
      from_dir, picks = _init_from(args.init_from)
      init_state = seeding.load_population(from_dir, config, picks)
    except (OSError, ValueError) as e:
      parser.error(f'argument --init-from: {e}')
  _compile_cache(args, parser)
  _save_recipe(recipe, out, args.resume, parser)
  try:
    result = evolve.evolve(
      config,
      out,
      resume=args.resume,
      progress=not args.no_progress,
      init_state=init_state,
      time_limit_s=None if args.max_minutes is None else 60.0 * args.max_minutes,
      # a cached program holds no host callback: with --compile-cache the bar moves per chunk
      live_progress=not args.no_progress and not args.compile_cache,
    )
  except KeyboardInterrupt:
    return _interrupted('evolve', out)
  m = result.metrics[-1]
  best = float(np.nanmax(m['strategy']['best_so_far'][-1])) if m is not None else float('nan')
  done = sum(len(x['strategy']['best']) for x in result.metrics if x is not None)
  if done == 0:
    print(f'{config.name}: {out} has all {config.generations} generations already; nothing ran')
    return 0
  spent = ''.join(
    f', {what} {sec:.1f} s'
    for what, sec in (('compiling', sum(result.compile_s)), ('warm-up', result.warmup_s))
    if sec > 0
  )
  print(
    f'{config.name}: {done} of {config.generations} generations x {config.trials} trials in '
    f'{result.wall_s:.1f} s ({result.generation_s:.3f} s/generation{spent}); best fitness {best:.4g}; '
    f'run directory {out}'
  )
  return 0


def _cmd_train(args, parser) -> int:
  from mjxswarm.rl import train  # pylint: disable=import-outside-toplevel

  presets = _experiments()
  try:
    presets.get(args.preset, 'train')
  except ValueError as e:
    parser.error(f'argument preset: {e}')
  try:
    impl = [] if args.impl is None else [f'physics.impl={args.impl}']
    recipe = _recipes().Recipe('train', args.preset, args.setting, tuple(args.set) + tuple(impl), trials=args.seeds)
    default_out = f'runs/{args.preset}-{args.setting or presets.get(args.preset).default}'
    if args.resume:
      recipe = recipe.resumed(args.out or default_out)
    config = recipe.config()
  except ValueError as e:
    parser.error(str(e))
  out = _run_dir(args, parser, default_out)
  _compile_cache(args, parser)
  _save_recipe(recipe, out, args.resume, parser)
  try:
    state, metrics = train.train(
      config,
      out,
      resume=args.resume,
      progress=not args.no_progress,
      time_limit_s=None if args.max_minutes is None else 60.0 * args.max_minutes,
    )
  except KeyboardInterrupt:
    return _interrupted('train', out)
  done = int(np.asarray(state.update).reshape(-1)[0])
  del state
  per, over = f'{config.seeds} seeds', 'seeds'
  if config.settings:
    per, over = f'{len(config.settings)} settings x {per}', 'trainings'
  print(
    f'{config.name} {config.setting_label}: {done} of {config.ppo.updates} updates x {per}; '
    f'reward/step {train.last_reward(metrics):.4g} (last update, mean over {over}); run directory {out}'
  )
  return 0


def _run_demo(argv: List[str]) -> int:
  from mjxswarm.experiments import demo  # pylint: disable=import-outside-toplevel

  return int(demo.main(list(argv)) or 0)


def _compile_cache(args, parser) -> None:
  if args.compile_cache:
    from mjxswarm import runio  # pylint: disable=import-outside-toplevel

    try:
      runio.enable_compile_cache(args.compile_cache)
    except ValueError as e:
      parser.error(f'argument --compile-cache: {e}')


def _save_recipe(recipe, out, resume: bool, parser) -> None:
  try:
    recipe.save(out, resume)
  except ValueError as e:
    parser.error(str(e))


def _run_analyze(argv: List[str]) -> int:
  from mjxswarm import analyze  # pylint: disable=import-outside-toplevel

  return int(analyze.main(list(argv)) or 0)


DELEGATED = {'demo': _run_demo, 'analyze': _run_analyze}
"""Commands with their own argument parser: everything after the name, --help included."""


# --------------------------------------------------------------------------- entry
def main(argv: Optional[List[str]] = None) -> int:
  from mjxswarm.sim import render

  render.choose_gl_backend()  # before anything imports mujoco
  argv = list(sys.argv[1:] if argv is None else argv)
  prog = ' '.join(['mjxswarm', *argv[:1]])
  try:
    if argv and argv[0] in DELEGATED:
      return DELEGATED[argv[0]](argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.handler(args, args.parser)
  except BrokenPipeError:  # `mjxswarm info | head`
    sys.stderr.close()
    return 0
  except ValueError as e:  # a config or input refused after parsing (memory, devices...): one line
    if os.environ.get('MJXSWARM_TRACEBACK'):
      raise
    print(f'{prog}: error: {e}', file=sys.stderr)
    return 2
  except KeyboardInterrupt:  # evolve and train say where their run stands; the rest stops here
    hint = ' (a run directory keeps its last checkpoint: --resume continues it)' if argv[:1] == ['demo'] else ''
    print(f'{prog}: interrupted{hint}', file=sys.stderr)
    return INTERRUPTED


if __name__ == '__main__':
  sys.exit(main())
