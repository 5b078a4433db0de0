#!/usr/bin/env bash
# Ch4 Exp-0 setting 0-C as a two-point sweep of delta3's c5 in one vmapped program, 6 trials
# per point: Table B.1's 1.5e-4 (trials 0-5) and 2.86e-5 = 9 / 561^2 (trials 6-11, delta3 at
# its maximum for a torso as steady as the hand-set tripod's, chi3 <= 561).  Every trial starts
# around INIT (default: the hand-set Elman tripod, docs/data/elman_tripod_genome.npy; a
# FILE.npy:ROW,... with 12 rows gives each trial its own genome).  T = 1000 with the chi sums
# rescaled to 5000 steps, as many generations as fit in MINUTES (a second call resumes).
#   bash scripts/experiments/ch4_exp0_c5_sweep.sh OUT_DIR MINUTES [INIT [extra mjxswarm evolve args]]
# docs/results/ch4.md, "Exp-0 from the hand-set Elman tripod":
#   bash scripts/experiments/ch4_exp0_c5_sweep.sh runs/exp0-tripod 20 docs/data/elman_tripod_genome.npy --generations 690
# and "Exp-0, a sweep of delta3's c5" (both points around the same six genomes):
#   bash scripts/experiments/ch4_exp0_c5_sweep.sh runs/exp0-c5-sweep 6 \
#     runs/exp0-continued/best_genomes.npy:4,3,7,5,2,1,4,3,7,5,2,1 --generations 190
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
init=docs/data/elman_tripod_genome.npy
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then init=$1; shift; fi   # INIT unless it is a flag
start=(--init-genome "$init")
[ -f "$out/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp0 --setting 0-C --trials 6 \
  --sweep fitness.delta.posture.c5=1.5e-4,2.86e-5 --out "$out" "${start[@]}" \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set chunk=10 \
  --max-minutes "$minutes" --no-progress "$@"
