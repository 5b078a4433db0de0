"""Pictures of an evolved controller: record one evaluation, then render an image strip (and
an animated GIF).

  # on the machine that has the physics backend you evolved with (e.g. the GPU):
  python scripts/evolve_media.py record ch4-exp0 --setting 0-C --set steps=500 \
      --genomes runs/exp0/best_genomes.npy --trial 0 --out runs/exp0/best.npz
  # here (EGL/OSMesa rendering with C MuJoCo, from the recorded qpos):
  python scripts/evolve_media.py render ch4-exp0 --setting 0-C --npz runs/exp0/best.npz \
      --camera track:0 --every 30 --out docs/img/ch4_exp0_gait.png --gif docs/img/ch4_exp0_gait.gif
  # top-down path and torso roll/pitch of one or more recordings:
  python scripts/evolve_media.py trace runs/exp0/best_s0.npz runs/exp0/best_s2.npz --out trace.png
  # every robot's path in swarm recordings (Exp-1), one panel each:
  python scripts/evolve_media.py swarm ch4-exp1 --setting 1-A --set steps=1000 runs/exp1/best.npz --out swarm.png

``record`` replays the genome with ``mjxswarm.evo.program.replay`` (same scene, sensors,
controller and fitness as the run) and stores qpos, LEDs and the fitness terms.
"""

import argparse
import json

import numpy as np

from mjxswarm.analysis import torso
from mjxswarm.evo import program


def _config(args):
  from mjxswarm.evo import configs
  from mjxswarm.experiments import presets

  config = presets.preset(args.preset, args.setting, seeded=False)
  return configs.apply_overrides(config, ['trials=1'] + list(args.set))


def record(args):
  import jax

  config = _config(args)
  genomes = np.load(args.genomes)
  trial = args.trial
  if args.among and trial >= 0:
    raise SystemExit('--among picks the best trial of a range; it needs --trial -1')
  if trial < 0 and genomes.ndim == 2:  # the trial with the best fitness so far (within --among)
    import os

    best = np.load(os.path.join(os.path.dirname(args.genomes), 'best_fitness.npy'))
    lo, hi = (int(v) for v in args.among.split(':')) if args.among else (0, len(best))
    trial = lo + int(np.nanargmax(best[lo:hi]))
  genome = genomes[trial] if genomes.ndim == 2 else genomes
  qpos, leds, terms, flags = program.replay(config, genome, jax.random.key(args.seed), steps=args.steps)
  np.savez_compressed(args.out, qpos=qpos, leds=leds, terms=json.dumps(terms), flags=flags)
  print(json.dumps(dict(out=args.out, trial=trial, flags=flags, **{k: terms[k] for k in sorted(terms)})))


def trace(args):
  """Top-down path and torso roll/pitch over time of recorded replays (robot 0; roll about
  its front axis, pitch nose up, as the sensors define them)."""
  import matplotlib

  matplotlib.use('Agg')
  import matplotlib.pyplot as plt

  fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
  for path in args.npz:
    q = np.load(path)['qpos']
    roll, pitch = torso.torso_roll_pitch(q).T
    t = np.arange(len(q)) * args.control_dt
    name = path.rsplit('/', 1)[-1].removesuffix('.npz')
    (line,) = a.plot(q[:, 0], q[:, 1], label=name)
    b.plot(t, roll, lw=0.8, color=line.get_color(), label=f'{name} roll')
    b.plot(t, pitch, lw=0.8, ls='--', color=line.get_color(), label=f'{name} pitch')
    print(json.dumps(dict(npz=path, **torso.torso_stats(q))))
  a.set(xlabel='x (m)', ylabel='y (m)', title='torso path (top view)', aspect='equal')
  a.legend(fontsize=7)
  b.set(xlabel='time (s)', ylabel='degrees', title='torso roll (solid) and pitch (dashed)')
  if args.t_max is not None:
    b.set_xlim(0, args.t_max)
  fig.tight_layout()
  fig.savefig(args.out, dpi=110)


def swarm(args):
  """Top view of every robot's torso path in recorded swarm replays, one panel each, with
  markers at --marks steps (as the thesis's Fig 4.9) and the corridor's walls."""
  from mjxswarm.sim import arenas, scene
  import matplotlib

  matplotlib.use('Agg')
  import matplotlib.pyplot as plt

  config = _config(args)
  stage = config.stages[-1]
  root = scene.build_scene(stage.scene).index.root_qpos
  marks = [int(v) for v in args.marks.split(',')] if args.marks else []
  fig, axes = plt.subplots(len(args.npz), 1, figsize=(11, 2.2 * len(args.npz) + 0.4), squeeze=False)
  for ax, path in zip(axes[:, 0], args.npz):
    z = np.load(path)
    q = z['qpos']
    terms = json.loads(str(z['terms']))
    flipped = 0
    for k in root:
      tilt = np.abs(torso.torso_roll_pitch(q, int(k))).max()
      flipped += int(tilt > 90.0)
      (line,) = ax.plot(q[:, k], q[:, k + 1], lw=0.9)
      ax.plot(q[0, k], q[0, k + 1], 'x', color=line.get_color(), ms=4)
      for m, mk in zip(marks, 'o^sv'):
        if m < len(q):
          ax.plot(q[m, k], q[m, k + 1], mk, color=line.get_color(), ms=5, mfc='none' if mk != 'o' else None)
    arena = stage.scene.arena
    if isinstance(arena, arenas.Corridor):
      for y in (-arena.width / 2, arena.width / 2):
        ax.axhline(y, color='0.3', lw=2)
    name = path.rsplit('/', 1)[-1].removesuffix('.npz')
    ax.set(
      ylabel='y (m)',
      aspect='equal',
      title=f'{name}: fitness_1 {terms["fitness_1"]:.3f}, fitness_2 {terms["fitness_2"]:.0f}, '
      f'x mean {np.mean(q[-1, root]):.1f} m, {flipped} flipped',
    )
    print(
      json.dumps(
        dict(
          npz=path,
          x_end=np.round(q[-1, root], 2).tolist(),
          flipped=flipped,
          **{k: terms[k] for k in ('fitness_1', 'fitness_2', 'total')},
        )
      )
    )
  axes[-1, 0].set_xlabel('x (m)' + (f'; markers at steps {marks} (x: start)' if marks else ''))
  fig.tight_layout()
  fig.savefig(args.out, dpi=110)


def render(args):
  from mjxswarm.sim import physics, render as rnd, scene

  config = _config(args)
  stage = config.stages[-1]
  sc = scene.build_scene(stage.scene)
  env = physics.Env(sc, physics.PhysicsConfig(impl='jax'))
  z = np.load(args.npz)
  qpos, leds = z['qpos'], z['leds']
  stop = len(qpos) if args.stop is None else min(args.stop, len(qpos))
  if not 0 <= args.start < stop:
    raise SystemExit(f'--start {args.start} / --stop {args.stop}: allowed 0 <= start < stop <= {len(qpos)}')
  frames = []
  ix = sc.index
  with rnd.SwarmRenderer(env, width=args.width, height=args.height) as r:
    for k in range(args.start, stop, args.every):
      kw = {}
      if args.camera.startswith('track'):
        kw = dict(azimuth=args.azimuth, elevation=args.elevation, distance=args.distance)
      frames.append(r.pose_frame(qpos[k], leds[k], camera=args.camera, **kw))
  per_row = args.per_row
  strip = frames[: len(frames) - len(frames) % per_row] if len(frames) >= per_row else frames
  rows = [np.concatenate(strip[i : i + per_row], axis=1) for i in range(0, len(strip), per_row)]
  rnd.render_strip(rows, args.out, axis=0)
  if args.gif:
    from PIL import Image

    gif_every = args.gif_every or args.every
    with rnd.SwarmRenderer(env, width=args.width, height=args.height) as r:
      imgs = [
        Image.fromarray(r.pose_frame(qpos[k], leds[k], camera=args.camera, **kw))
        for k in range(args.start, stop, gif_every)
      ]
    imgs[0].save(
      args.gif,
      save_all=True,
      append_images=imgs[1:],
      duration=int(1000 * gif_every * physics.CONTROL_DT / args.speed),
      loop=0,
    )
  x = qpos[:, ix.root_qpos]
  zt = qpos[:, ix.root_qpos + 2]
  print(
    f'{args.out}: {len(frames)} frames; torso x {x[0].mean():.2f} -> {x[-1].mean():.2f} m (mean over robots); '
    f'torso z {zt.min():.3f}..{zt.max():.3f} m; terms {z["terms"]}'
  )


def main():
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  sub = p.add_subparsers(dest='cmd', required=True)
  tr = sub.add_parser('trace')
  tr.add_argument('npz', nargs='+')
  tr.add_argument("--control-dt", type=float, default=1 / 30, help="seconds per recorded step (physics.CONTROL_DT)")
  tr.add_argument('--t-max', type=float, default=None, help='seconds shown in the angle panel (default: all)')
  tr.add_argument('--out', required=True)
  for name in ('record', 'render', 'swarm'):
    q = sub.add_parser(name)
    q.add_argument('preset')
    q.add_argument('--setting', default=None)
    q.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    q.add_argument('--out', required=True)
  rec, ren = sub.choices['record'], sub.choices['render']
  rec.add_argument('--genomes', required=True)
  rec.add_argument('--trial', type=int, default=-1, help='which trial (-1: the best)')
  rec.add_argument(
    '--among',
    default=None,
    metavar='LO:HI',
    help='with --trial -1: the best of trials LO..HI-1 (one point of a sweep run; pass that point\'s value with --set)',
  )
  rec.add_argument('--steps', type=int, default=None)
  rec.add_argument('--seed', type=int, default=0)
  sw = sub.choices['swarm']
  sw.add_argument('npz', nargs='+')
  sw.add_argument('--marks', default='400,800', help='steps to mark on every path (comma-separated)')
  ren.add_argument('--npz', required=True)
  ren.add_argument('--camera', default='swarm')
  ren.add_argument('--every', type=int, default=30)
  ren.add_argument('--start', type=int, default=0, help='first recorded step to render')
  ren.add_argument('--stop', type=int, default=None, help='recorded step to stop before (default: all)')
  ren.add_argument('--elevation', type=float, default=-15.0)
  ren.add_argument('--per-row', type=int, default=4)
  ren.add_argument('--width', type=int, default=400)
  ren.add_argument('--height', type=int, default=300)
  ren.add_argument('--azimuth', type=float, default=90.0)
  ren.add_argument('--distance', type=float, default=1.8)
  ren.add_argument('--gif', default=None)
  ren.add_argument('--gif-every', type=int, default=None, help='control steps between GIF frames (default --every)')
  ren.add_argument('--speed', type=float, default=2.0, help='GIF playback speed-up')
  args = p.parse_args()
  if args.cmd == 'record':
    record(args)
  elif args.cmd == 'trace':
    trace(args)
  elif args.cmd == 'swarm':
    swarm(args)
  else:
    from mjxswarm.sim import render as rnd

    rnd.choose_gl_backend()
    render(args)


if __name__ == '__main__':
  main()
