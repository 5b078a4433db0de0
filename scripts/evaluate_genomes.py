"""Evaluate saved genomes on fresh placements of a preset's last stage: each genome's fitness
terms, mean and sd over M evaluations (the same M placements for every genome), as JSON lines.

  python scripts/evaluate_genomes.py ch4-exp1 --setting 1-A --set steps=1000 \
      --genomes docs/data/elman_tripod_steer_genome.npy runs/exp1/best_genomes.npy:0,3 \
      --evaluations 6 --out runs/exp1/evaluation.jsonl
  python scripts/evaluate_genomes.py ch4-exp1 --setting 1-A --set steps=1000 \
      --population runs/exp1:0,1 --evaluations 8 --batch 64 --out runs/exp1/population.jsonl

``--population RUN_DIR[:TRIAL,...]`` adds every individual of a run's final population (the
genomes its checkpoint's next ``ask`` would hand out: the ES's θ^(i), the GA's population), of
every trial or the listed ones, labelled ``RUN_DIR:TRIAL:I``.

The evaluation is ``mjxswarm.analysis.evaluate.evaluate_genomes``: every (genome, placement)
pair is one scene of a single jitted, vmapped program (the stage's own rollout); placements
come from ``--seed``, not from the run's generation keys, so a genome selected on its own lucky
evaluation is re-tested.
"""

import argparse
import json

import numpy as np


def load_rows(spec: str):
  """'FILE.npy' (one genome or every row) or 'FILE.npy:ROW[,ROW...]' -> [(label, genome)]."""
  from mjxswarm import runio

  try:
    genomes, labels = runio.load_genomes(spec)
  except (OSError, ValueError) as e:
    raise SystemExit(f'--genomes {spec}: {e}') from e
  return list(zip(labels, genomes.reshape(len(labels), -1)))


def population_rows(spec: str, config):
  """'RUN_DIR' or 'RUN_DIR:TRIAL[,TRIAL...]' -> [(label, genome)]: the final population of
  those trials (all without :TRIAL) from the run's checkpoint, ``config`` being the preset
  with the user's overrides (the run's own trials and population are read from its
  config.json)."""
  from mjxswarm.evo import seeding

  run, _, trials = spec.partition(':')
  try:
    pop = seeding.final_population(run, config)
  except (OSError, ValueError) as e:
    raise SystemExit(f'--population {spec}: {e}') from e
  picks = [int(t) for t in trials.split(',')] if trials else range(pop.shape[0])
  for t in picks:
    if not 0 <= t < pop.shape[0]:
      raise SystemExit(f'--population {spec}: trial {t}; allowed 0..{pop.shape[0] - 1}')
  return [(f'{run}:{t}:{i}', pop[t, i]) for t in picks for i in range(pop.shape[1])]


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('preset')
  p.add_argument('--setting', default=None)
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--genomes', nargs='+', default=[], metavar='FILE.npy[:ROWS]')
  p.add_argument(
    '--population',
    nargs='+',
    default=[],
    metavar='RUN_DIR[:TRIALS]',
    help="every individual of a run's final population (its checkpoint)",
  )
  p.add_argument('--batch', type=int, default=None, help='genomes per jitted call (default: all in one)')
  p.add_argument('--evaluations', type=int, default=4, help='placements per genome (M)')
  p.add_argument('--seed', type=int, default=0, help='key of the placements')
  p.add_argument('--out', default=None, metavar='FILE.jsonl')
  args = p.parse_args(argv)
  if args.evaluations < 1:
    p.error(f'argument --evaluations: {args.evaluations}; must be >= 1')
  if args.batch is not None and args.batch < 1:
    p.error(f'argument --batch: {args.batch}; must be >= 1')
  if not args.genomes and not args.population:
    p.error('one of the arguments --genomes --population is required')
  genomes = [row for spec in args.genomes for row in load_rows(spec)]

  from mjxswarm.analysis import evaluate
  from mjxswarm.evo import configs
  from mjxswarm.experiments import presets

  config = presets.preset(args.preset, args.setting, seeded=False)
  if args.population:
    run_config = configs.apply_overrides(config, list(args.set))
    genomes += [row for spec in args.population for row in population_rows(spec, run_config)]
  config = configs.apply_overrides(config, ['trials=1'] + list(args.set))
  dim = config.make_controller().genome_size
  for label, g in genomes:
    if g.shape != (dim,):
      raise SystemExit(f'--genomes {label}: shape {g.shape}; this preset\'s genome is ({dim},)')
  per = evaluate.evaluate_genomes(config, [g for _, g in genomes], args.evaluations, args.seed, args.batch)
  lines = []
  for i, (label, _) in enumerate(genomes):
    line = dict(genome=label, evaluations=args.evaluations, seed=args.seed)
    for k in sorted(per):
      line[k] = float(np.mean(per[k][i]))
      line[k + '_sd'] = float(np.std(per[k][i]))
    line['total_each'] = [float(v) for v in per['total'][i]]
    line['fitness_2_each'] = [float(v) for v in per['fitness_2'][i]] if 'fitness_2' in per else None
    lines.append(line)
    print(json.dumps(line))
  if args.out:
    with open(args.out, 'w') as f:
      f.writelines(json.dumps(l) + '\n' for l in lines)


if __name__ == '__main__':
  main()
