"""A hand-set Elman genome that walks the alternating tripod (``seeding.elman_tripod_genome``),
for a preset's own network, scene and sensors: a steady seed for evolution.

  python scripts/elman_tripod.py ch4-exp0 --setting 0-C --out runs/tripod_genome.npy \
      --replay runs/tripod.npz --set steps=1000 --set fitness.delta.chi_reference_steps=5000
  mjxswarm evolve ch4-exp0 --setting 0-C --init-genome runs/tripod_genome.npy ...
  # Exp-1's seed: steers towards +x from any start heading, LEDs lit
  python scripts/elman_tripod.py ch4-exp1 --setting 1-A --steer 0.5 --leds --out runs/steer.npy

It writes the genome (genome_size,) as .npy and, with ``--replay``, evaluates it once with
``program.replay`` (same scene, sensors, controller and fitness as the run), stores the
recording (qpos, leds, terms, flags: ``mjxswarm analyze record``'s arrays, without its recipe)
and prints the fitness terms with the torso's roll and pitch spread.  Draw it with
``mjxswarm analyze figures --recording FILE.npz --preset ch4-exp0 --setting 0-C --set ...``
(the same preset and ``--set`` items), or record the saved genome with ``mjxswarm analyze
record FILE.npy --preset ...`` instead.
"""

import argparse
import json

import numpy as np


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('preset')
  p.add_argument('--setting', default=None)
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--freq', type=float, default=2.0, help='gait frequency (Hz)')
  p.add_argument('--swing', type=float, default=0.55, help='swing amplitude (rad)')
  p.add_argument('--lift', type=float, default=0.3, help='lift amplitude (rad)')
  p.add_argument(
    '--steer',
    type=float,
    default=0.0,
    help='swing amplitude change per unit of the compass sine: turns towards +x (Exp-1: 0.5)',
  )
  p.add_argument('--leds', action='store_true', help='light both LEDs (Exp-1 fitness_2)')
  p.add_argument('--out', required=True, metavar='FILE.npy')
  p.add_argument('--replay', default=None, metavar='FILE.npz')
  p.add_argument('--seed', type=int, default=0, help='reset key of the replay')
  args = p.parse_args(argv)

  import jax
  from mjxswarm.evo import configs, program, seeding
  from mjxswarm.analysis import torso
  from mjxswarm.experiments import presets

  config = configs.apply_overrides(
    presets.preset(args.preset, args.setting, seeded=False), ['trials=1'] + list(args.set)
  )
  genome = seeding.tripod_genome(
    config, freq=args.freq, swing=args.swing, lift=args.lift, steer=args.steer, leds=args.leds
  )
  np.save(args.out, genome)
  out = dict(out=args.out, genome_size=int(genome.size))
  if args.replay:
    qpos, leds, terms, flags = program.replay(config, genome, jax.random.key(args.seed))
    np.savez_compressed(args.replay, qpos=qpos, leds=leds, terms=json.dumps(terms), flags=flags)
    out.update(replay=args.replay, flags=flags, **torso.torso_stats(qpos), **{k: terms[k] for k in sorted(terms)})
  print(json.dumps(out))


if __name__ == '__main__':
  main()
