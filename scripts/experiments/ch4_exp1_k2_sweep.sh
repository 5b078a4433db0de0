#!/usr/bin/env bash
# Ch4 Exp-1 setting 1-A around saved genomes (default: the hand-set Elman tripod that steers
# towards +x and lights its LEDs, docs/data/elman_tripod_steer_genome.npy) as a two-point sweep
# of K2 in one vmapped program, 3 trials per point: Table B.1's 4e-4 and 0.1 = K1 x_max / (N T)
# (both parts of Eq 4.7 equal at their maxima).  T = 1000 steps per evaluation, chi sums
# rescaled to 5000 steps, I = 8 m (40 m x 1000/5000), as many generations as fit in MINUTES
# (a second call resumes).
#   bash scripts/experiments/ch4_exp1_k2_sweep.sh OUT_DIR MINUTES [INIT [extra mjxswarm evolve args]]
# docs/results/ch4.md, "Exp-1 from the steering seed":
#   bash scripts/experiments/ch4_exp1_k2_sweep.sh runs/exp1-steer-seed 10 --generations 80
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
init=docs/data/elman_tripod_steer_genome.npy
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then init=$1; shift; fi   # INIT unless it is a flag
start=(--init-genome "$init")
[ -f "$out/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp1 --setting 1-A --trials 3 --sweep fitness.k2=4e-4,0.1 \
  --out "$out" "${start[@]}" \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8 \
  --set chunk=5 --max-minutes "$minutes" --no-progress "$@"
