#!/usr/bin/env bash
# Ch4 Exp-1 setting 1-A from an Exp-0 run's final population (the thesis's order: 1-A continues
# 0-C's population; the ES keeps theta and sigma), 5 trials, T = 500 steps per evaluation with
# the chi sums rescaled to 5000 steps and I = 1 m (in 16.7 s no robot reaches the thesis's
# 40 m), as many generations as fit in MINUTES (a second call resumes).  EXP0_DIR is a
# finished or stopped `mjxswarm evolve ch4-exp0 --setting 0-C` run with as many trials.
#   bash scripts/experiments/ch4_exp1_from_exp0.sh EXP0_DIR OUT_DIR MINUTES [extra mjxswarm evolve args]
# docs/results/ch4.md, "Exp-0 from random genomes", its Exp-1:
#   bash scripts/experiments/ch4_exp1_from_exp0.sh runs/exp0 runs/exp1 5 --generations 80
set -euo pipefail
exp0=${1:?EXP0_DIR}; out=${2:?OUT_DIR}; minutes=${3:?MINUTES}; shift 3
start=(--init-from "$exp0")
[ -f "$out/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp1 --setting 1-A --trials 5 --out "$out" "${start[@]}" \
  --set steps=500 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=1.0 \
  --set chunk=10 --max-minutes "$minutes" --no-progress "$@"
