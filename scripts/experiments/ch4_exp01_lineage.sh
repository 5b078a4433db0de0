#!/usr/bin/env bash
# The Exp-0 -> Exp-1 lineage from the steering, lit Elman tripod
# (docs/data/elman_tripod_steer_genome.npy), T = 1000 with the chi sums rescaled to 5000 steps:
#  1. OUT_DIR/exp0: Exp-0 0-C, 4 trials around the seed, start headings spread over +-3.14 rad
#     (Exp-1's corridor starts robots at random headings), for EXP0_MINUTES;
#  2. OUT_DIR/exp1: Exp-1 1-A, I = 8 m, a two-point sweep of K2 (4e-4, 0.1) with 2 trials per
#     point, Exp-1 trial i around Exp-0 trial i's best genome, one placement per individual and
#     generation, for EXP1_MINUTES.  A fourth argument `population` starts Exp-1 from Exp-0's
#     final population instead (--init-from, as the thesis does); the reported run used `best`.
# Each stage resumes its checkpoint when called again.
#   bash scripts/experiments/ch4_exp01_lineage.sh OUT_DIR EXP0_MINUTES EXP1_MINUTES [best|population]
# docs/results/ch4.md, "Exp-0 -> Exp-1 from the steering seed":
#   bash scripts/experiments/ch4_exp01_lineage.sh runs/lineage 2.5 3.2
# then the re-tests (scripts/experiments/ch4_exp1_retest.sh).
set -euo pipefail
out=${1:?OUT_DIR}; min0=${2:?EXP0_MINUTES}; min1=${3:?EXP1_MINUTES}; from=${4:-best}
case "$from" in best|population) ;; *) echo "4th argument: best or population, got $from" >&2; exit 2 ;; esac
short=(--set steps=1000 --set fitness.delta.chi_reference_steps=5000)

start=(--init-genome docs/data/elman_tripod_steer_genome.npy)
[ -f "$out/exp0/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp0 --setting 0-C --trials 4 --out "$out/exp0" "${start[@]}" \
  "${short[@]}" --set scene.placement.heading_spread=3.14 --set chunk=10 \
  --max-minutes "$min0" --no-progress

start=(--init-genome "$out/exp0/best_genomes.npy")
[ "$from" = population ] && start=(--init-from "$out/exp0")
[ -f "$out/exp1/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp1 --setting 1-A --trials 2 --sweep fitness.k2=4e-4,0.1 \
  --out "$out/exp1" "${start[@]}" "${short[@]}" --set fitness.follow_x=8 \
  --set evaluations=1 --set chunk=3 --max-minutes "$min1" --no-progress
