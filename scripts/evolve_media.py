"""Pictures of an evolved controller: record one evaluation, then render an image strip (and
an animated GIF).

  # on the machine that has the physics backend you evolved with (e.g. the GPU):
  python scripts/evolve_media.py record ch4-exp0 --setting 0-C --set steps=500 \
      --genomes runs/exp0/best_genomes.npy --trial 0 --out runs/exp0/best.npz
  # here (EGL/OSMesa rendering with C MuJoCo, from the recorded qpos):
  python scripts/evolve_media.py render ch4-exp0 --setting 0-C --npz runs/exp0/best.npz \
      --camera track:0 --every 30 --out docs/img/ch4_exp0_gait.png --gif docs/img/ch4_exp0_gait.gif

``record`` replays the genome with ``mjxswarm.evolve.replay`` (same scene, sensors,
controller and fitness as the run) and stores qpos, LEDs and the fitness terms.
"""
import argparse
import json
import types

import numpy as np


def _config(args):
  from mjxswarm import evolve, presets
  config = presets.preset(args.preset, args.setting, seeded=False)
  return evolve.apply_overrides(config, ['trials=1'] + list(args.set))


def record(args):
  import jax
  from mjxswarm import evolve
  config = _config(args)
  genomes = np.load(args.genomes)
  trial = args.trial
  if trial < 0 and genomes.ndim == 2:  # the trial with the best fitness so far
    import os
    trial = int(np.nanargmax(np.load(os.path.join(os.path.dirname(args.genomes), 'best_fitness.npy'))))
  genome = genomes[trial] if genomes.ndim == 2 else genomes
  qpos, leds, terms, flags = evolve.replay(config, genome, jax.random.key(args.seed), steps=args.steps)
  np.savez_compressed(args.out, qpos=qpos, leds=leds, terms=json.dumps(terms), flags=flags)
  print(json.dumps(dict(out=args.out, trial=trial, flags=flags, **{k: terms[k] for k in sorted(terms)})))


def render(args):
  from mjxswarm import physics, render as rnd, scene
  config = _config(args)
  stage = config.stages[-1]
  sc = scene.build_scene(stage.scene)
  env = physics.Env(sc, physics.PhysicsConfig(impl='jax'))
  z = np.load(args.npz)
  qpos, leds = z['qpos'], z['leds']
  m = env.mj_model
  frames = []
  ix = sc.index
  with rnd.SwarmRenderer(env, width=args.width, height=args.height) as r:
    for k in range(0, len(qpos), args.every):
      state = types.SimpleNamespace(
          data=types.SimpleNamespace(qpos=qpos[k], qvel=np.zeros(m.nv), act=np.zeros(m.na), ctrl=np.zeros(m.nu)),
          leds=leds[k])
      kw = {}
      if args.camera.startswith('track'):
        kw = dict(azimuth=args.azimuth, elevation=-15.0, distance=args.distance)
      frames.append(r.frame(state, camera=args.camera, **kw))
  per_row = args.per_row
  strip = frames[:len(frames) - len(frames) % per_row] if len(frames) >= per_row else frames
  rows = [np.concatenate(strip[i:i + per_row], axis=1) for i in range(0, len(strip), per_row)]
  rnd.render_strip(rows, args.out, axis=0)
  if args.gif:
    from PIL import Image
    imgs = [Image.fromarray(f) for f in frames]
    imgs[0].save(args.gif, save_all=True, append_images=imgs[1:], duration=int(1000 * args.every / 30 / args.speed),
                 loop=0)
  x = qpos[:, ix.root_qpos]
  zt = qpos[:, ix.root_qpos + 2]
  print(f'{args.out}: {len(frames)} frames; torso x {x[0].mean():.2f} -> {x[-1].mean():.2f} m (mean over robots); '
        f'torso z {zt.min():.3f}..{zt.max():.3f} m; terms {z["terms"]}')


def main():
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  sub = p.add_subparsers(dest='cmd', required=True)
  for name in ('record', 'render'):
    q = sub.add_parser(name)
    q.add_argument('preset')
    q.add_argument('--setting', default=None)
    q.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    q.add_argument('--out', required=True)
  rec, ren = sub.choices['record'], sub.choices['render']
  rec.add_argument('--genomes', required=True)
  rec.add_argument('--trial', type=int, default=-1, help='which trial (-1: the best)')
  rec.add_argument('--steps', type=int, default=None)
  rec.add_argument('--seed', type=int, default=0)
  ren.add_argument('--npz', required=True)
  ren.add_argument('--camera', default='swarm')
  ren.add_argument('--every', type=int, default=30)
  ren.add_argument('--per-row', type=int, default=4)
  ren.add_argument('--width', type=int, default=400)
  ren.add_argument('--height', type=int, default=300)
  ren.add_argument('--azimuth', type=float, default=90.0)
  ren.add_argument('--distance', type=float, default=1.8)
  ren.add_argument('--gif', default=None)
  ren.add_argument('--speed', type=float, default=2.0, help='GIF playback speed-up')
  args = p.parse_args()
  if args.cmd == 'record':
    record(args)
  else:
    from mjxswarm import render as rnd
    rnd.choose_gl_backend()
    render(args)


if __name__ == '__main__':
  main()
