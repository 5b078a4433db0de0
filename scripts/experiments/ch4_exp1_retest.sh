#!/usr/bin/env bash
# Re-tests saved genomes on fresh placements of the shortened Exp-1 corridor (setting 1-A,
# T = 1000, chi sums rescaled to 5000 steps, I = 8 m): every genome on the same M placements
# (drawn from --seed, not from the run's keys), mean and sd of every fitness term, one JSON
# line per genome in OUT.jsonl.  The remaining arguments go to scripts/evaluate_genomes.py
# (--genomes, --population, --evaluations, --seed, --batch, --set physics.impl=jax ...).
#   bash scripts/experiments/ch4_exp1_retest.sh OUT.jsonl --genomes G.npy ... --evaluations M [--seed S]
# docs/results/ch4.md, "Exp-1 from the steering seed", re-test:
#   bash scripts/experiments/ch4_exp1_retest.sh runs/exp1-steer-seed/retest.jsonl \
#     --genomes docs/data/elman_tripod_steer_genome.npy runs/exp1-steer-seed/best_genomes.npy \
#     --evaluations 6 --set physics.impl=jax
# "Exp-0 -> Exp-1 from the steering seed", re-test and confirmation:
#   bash scripts/experiments/ch4_exp1_retest.sh runs/lineage/retest.jsonl \
#     --genomes docs/data/elman_tripod_steer_genome.npy runs/lineage/exp0/best_genomes.npy \
#     runs/lineage/exp1/best_genomes.npy --evaluations 6 --set physics.impl=jax
#   bash scripts/experiments/ch4_exp1_retest.sh runs/lineage/confirm.jsonl \
#     --genomes docs/data/elman_tripod_steer_genome.npy runs/lineage/exp0/best_genomes.npy:2,3 \
#     runs/lineage/exp1/best_genomes.npy:2,3 --evaluations 12 --seed 1 --set physics.impl=jax
set -euo pipefail
out=${1:?OUT.jsonl}; shift
mkdir -p "$(dirname "$out")"
python scripts/evaluate_genomes.py ch4-exp1 --setting 1-A \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8 \
  --out "$out" "$@"
