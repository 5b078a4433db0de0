"""The physics checks a cheaper solver setting must pass before it may become the default.

  python scripts/solver_checks.py --settings newton:5:5 cg:8:8 cg:12:8 --out runs/solver_checks.jsonl

For each ``solver:iterations:ls_iterations[:substeps]`` (C MuJoCo with the Env's model and options, the
same algorithms MuJoCo Warp implements), one JSON line with:

* ``stand``: ten robots dropped onto the flat floor and held for 5 s at joints 0 — the lowest
  and highest torso height of the last 4 s, the smallest up-axis z, the horizontal drift;
* ``stack``: a robot dropped onto another's shell (aligned) and one turned 45°: the smallest
  torso gap over the last second (shell on shell is 0.11 m), and whether it slid off;
* ``terrain``: the Ch5 Env-2 scene (20 robots on the (Δh, ω) = (0.2, 1.0) terrain, the
  placements of ``Env.reset`` for seeds 0, 1, ...) with every robot walking the Ch3 tripod
  oscillator (``climbing.OscillatorGait``) for 10 s (clear of the walls, 10 m from the centre): each robot's net distance (m), the robots
  that turned over (up axis z < 0 at some step), and the torso heights;
* ``onto``, ``stones``, ``platform``, ``alone``: successes of the scripted climbs of
  :mod:`mjxswarm.analysis.climbing` over ``--seeds`` placements (onto another robot's back;
  up the 0.36 m step from two carapace stones; from a shell-top-high platform; alone, which
  must stay 0), with the gaits the tests use.

The gait-transfer check (an evolved and the hand-set gait within 10 % of their distances
under the default) is ``scripts/gait_transfer.py``, on the MJX JAX backend.
"""

import argparse
import json
import math
import sys

import jax
import mujoco
import numpy as np

from mjxswarm.analysis import climbing
from mjxswarm.benchmarks import versions
from mjxswarm.experiments import recipes
from mjxswarm.sim import arenas, physics, robot, scene
from mjxswarm.sim.robot import yaw_quat

ONTO = climbing.ClimbGait('tripod', swing=0.7, lift_up=0.9, lift_stance=-0.5, freq=0.75)
STONES = climbing.ClimbGait('tripod', swing=0.7, lift_up=0.9, lift_stance=-0.2, freq=1.25)
PLATFORM = climbing.ClimbGait('bound', swing=0.7, lift_up=1.2, lift_stance=-0.2, freq=1.25, k_pitch=1.5)


def parse_setting(text: str) -> physics.PhysicsConfig:
  """``solver:iterations:ls_iterations[:substeps]`` -> PhysicsConfig (impl 'jax' options)."""
  parts = text.split(':')
  if len(parts) not in (3, 4) or not all(x.isdigit() for x in parts[1:]):
    raise ValueError(f'--settings item {text!r}: expected SOLVER:ITERATIONS:LS_ITERATIONS[:SUBSTEPS], e.g. cg:8:8')
  sub = int(parts[3]) if len(parts) == 4 else physics.PhysicsConfig().substeps
  return physics.PhysicsConfig(
    impl='jax', solver=parts[0], iterations=int(parts[1]), ls_iterations=int(parts[2]), substeps=sub
  )


def _model(cfg: scene.SceneConfig, phys: physics.PhysicsConfig):
  sc = scene.build_scene(cfg)
  return sc, physics.Env(sc, phys).mj_model


def _put(sc, d, i, x, y, z, heading):
  a = sc.index.root_qpos[i]
  d.qpos[a : a + 7] = [x, y, z] + np.asarray(yaw_quat(heading)).tolist()


def _hold(sc, m, d, seconds):
  """Steps with every servo held at joint 0; returns the (T, N, 7) root poses per control step."""
  substeps = int(round((1.0 / 30.0) / m.opt.timestep))
  roots = []
  for _ in range(int(seconds * 30)):
    d.ctrl[:] = 0.0
    for _ in range(substeps):
      mujoco.mj_step(m, d)
    roots.append(np.stack([d.qpos[a : a + 7] for a in sc.index.root_qpos]))
    if climbing.diverged(d):
      raise FloatingPointError('C MuJoCo diverged (and reset the state)')
  return np.asarray(roots)


def _up_z(quat):
  w, x, y, z = np.moveaxis(quat, -1, 0)
  return 1.0 - 2.0 * (x * x + y * y)


def stand_check(phys: physics.PhysicsConfig) -> dict:
  cfg = scene.SceneConfig(arena=arenas.Flat(), robots=10)
  sc, m = _model(cfg, phys)
  d = mujoco.MjData(m)
  for i in range(10):
    _put(sc, d, i, (i % 5) * 1.0, (i // 5) * 1.0, robot.STAND_HEIGHT + 0.005, 0.3 * i)
  start = np.stack([d.qpos[a : a + 2] for a in sc.index.root_qpos])
  try:
    r = _hold(sc, m, d, 5.0)
  except FloatingPointError:
    return dict(finite=False)
  late = r[30:]
  return dict(
    z_min=float(late[..., 2].min()),
    z_max=float(late[..., 2].max()),
    up_min=float(_up_z(late[..., 3:]).min()),
    drift=float(np.linalg.norm(r[-1, :, :2] - start, axis=1).max()),
    finite=bool(np.isfinite(r).all()),
  )


def stack_check(phys: physics.PhysicsConfig) -> dict:
  cfg = scene.SceneConfig(arena=arenas.Flat(), robots=4)
  sc, m = _model(cfg, phys)
  d = mujoco.MjData(m)
  z0, top = robot.STAND_HEIGHT + 0.005, robot.STAND_HEIGHT + 0.23
  for i, (x, z, h) in enumerate([(0.0, z0, 0.0), (0.0, top, 0.0), (3.0, z0, 0.5), (3.0, top, 0.5 + math.pi / 4)]):
    _put(sc, d, i, x, 0.0, z, h)
  try:
    r = _hold(sc, m, d, 2.0)
  except FloatingPointError:
    return dict(finite=False)
  gaps = [r[30:, u, 2] - r[30:, lo, 2] for lo, u in ((0, 1), (2, 3))]
  slid = [float(np.linalg.norm(r[-1, u, :2] - r[-1, lo, :2])) for lo, u in ((0, 1), (2, 3))]
  return dict(gap_min=float(min(g.min() for g in gaps)), offset_max=max(slid), finite=bool(np.isfinite(r).all()))


def terrain_check(phys: physics.PhysicsConfig, seeds: int, seconds: float = 10.0) -> dict:
  cfg = recipes.Recipe('evolve', 'ch5-path', '2', seeded=False).config().stages[-1].scene
  sc = scene.build_scene(cfg)
  env = physics.Env(sc, phys)
  m, reset = env.mj_model, jax.jit(env.reset)
  gait = climbing.OscillatorGait()
  substeps = int(round((1.0 / 30.0) / m.opt.timestep))
  torsos = np.asarray(sc.index.torso_body)
  acts = sc.index.actuator.reshape(-1)  # every robot's servos, robot by robot
  dist, flipped, z_min, finite = [], 0, math.inf, True
  for seed in range(seeds):
    d = mujoco.MjData(m)
    d.qpos[:] = np.asarray(reset(jax.random.key(seed)).data.qpos)
    mujoco.mj_forward(m, d)
    start = d.xpos[torsos, :2].copy()
    up_min = np.ones(len(torsos))
    for k in range(int(seconds * 30)):
      sp = np.tile(gait.setpoints(k / 30.0, 0.0), len(torsos))  # the oscillator: every robot in one phase
      d.ctrl[acts] = climbing.servo_ctrl(m, acts, d, sp, gait.max_speed)
      for _ in range(substeps):
        mujoco.mj_step(m, d)
      if climbing.diverged(d) or not np.isfinite(d.qpos).all():
        finite = False
        break
      up_min = np.minimum(up_min, d.xmat[torsos][:, 8])
      if k >= 30:
        z_min = min(z_min, float(d.xpos[torsos, 2].min()))
    dist.extend(np.linalg.norm(d.xpos[torsos, :2] - start, axis=1).tolist())
    flipped += int((up_min < 0).sum())
  dist = np.asarray(dist)
  return dict(
    robots=len(dist),
    distance_mean=float(dist.mean()),
    distance_sd=float(dist.std(ddof=1)),
    distance_min=float(dist.min()),
    distances=[round(x, 4) for x in dist.tolist()],
    flipped=flipped,
    z_min=z_min,
    finite=finite,
  )


def climb_checks(phys: physics.PhysicsConfig, seeds: int) -> dict:
  out = {}
  cases = (
    ('onto', 'onto', robot.RobotConfig(), ONTO, 450),
    ('stones', 'on-stones-2', robot.RobotConfig(carapace=robot.CARAPACE_CLIMB), STONES, 300),
    ('platform', 'platform', robot.RobotConfig(), PLATFORM, 450),
    ('alone', 'alone', robot.RobotConfig(), STONES, 300),
  )
  for key, name, rc, gait, steps in cases:
    probe = climbing.build_probe(name, rc, physics=phys)
    rs = [climbing.attempt(probe, gait, s, steps=steps) for s in range(seeds)]
    out[key] = sum(r['ok'] for r in rs)
    out[f'{key}_nonfinite'] = sum(r['nonfinite'] for r in rs)
  out['seeds'] = seeds
  return out


CHECKS = ('stand', 'stack', 'terrain', 'climbs')


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--settings', nargs='+', default=['newton:5:5', 'cg:8:8'], metavar='SOLVER:IT:LS[:SUB]')
  p.add_argument('--seeds', type=int, default=8, help='placements per scripted climb')
  p.add_argument('--terrain-seeds', type=int, default=2, help='placements of the 20-robot terrain walk (0: skip it)')
  p.add_argument('--terrain-seconds', type=float, default=10.0, help='length of the terrain walk (s)')
  p.add_argument('--only', nargs='+', choices=CHECKS, default=list(CHECKS), help='the checks to run')
  p.add_argument('--out', default=None, help='also append the JSON lines here')
  args = p.parse_args(argv)
  try:
    settings = [parse_setting(s) for s in args.settings]
  except ValueError as e:
    p.error(str(e))
  for phys in settings:
    row = dict(
      solver=phys.solver,
      iterations=phys.iterations,
      ls_iterations=phys.ls_iterations,
      substeps=phys.substeps,
      backend='mujoco-c',
      versions=versions(),
      command='python ' + ' '.join(sys.argv),
    )
    if 'stand' in args.only:
      row['stand'] = stand_check(phys)
    if 'stack' in args.only:
      row['stack'] = stack_check(phys)
    if 'terrain' in args.only and args.terrain_seeds > 0:
      row['terrain'] = terrain_check(phys, args.terrain_seeds, args.terrain_seconds)
    if 'climbs' in args.only:
      row.update(climb_checks(phys, args.seeds))
    line = json.dumps(row)
    print(line, flush=True)
    if args.out:
      with open(args.out, 'a') as f:
        f.write(line + '\n')


if __name__ == '__main__':
  main()
