#!/usr/bin/env bash
# Re-tests saved genomes on fresh placements of the shortened Exp-1 corridor (setting 1-A,
# T = 1000, chi sums rescaled to 5000 steps, I = 8 m): every genome on the same M placements
# (drawn from --seed, not from the run's keys), every fitness term per placement in
# OUT_DIR/evaluation.csv.  The remaining arguments go to `mjxswarm analyze evaluate`
# (genome files FILE.npy[:ROWS], --evaluations, --seed, --batch, --set physics.impl=jax ...).
#   bash scripts/experiments/ch4_exp1_retest.sh OUT_DIR G.npy ... --evaluations M [--seed S]
# docs/results/ch4.md, "Exp-1 from the steering seed", re-test:
#   bash scripts/experiments/ch4_exp1_retest.sh runs/exp1-steer-seed/retest \
#     docs/data/elman_tripod_steer_genome.npy runs/exp1-steer-seed/best_genomes.npy \
#     --evaluations 6 --set physics.impl=jax
# then: mjxswarm analyze compare runs/exp1-steer-seed/retest/evaluation.csv --group controller
set -euo pipefail
out=${1:?OUT_DIR}; shift
python -m mjxswarm analyze evaluate --preset ch4-exp1 --setting 1-A \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8 \
  --out "$out" "$@"
