#!/usr/bin/env bash
# Ch4 Exp-0 setting 0-C around saved genomes instead of a random initial population: every
# trial's first population is sigma_init-spread around its genome (INIT is FILE.npy, one row per
# trial or a single genome, or FILE.npy:ROW[,ROW...]).  T = 1000 steps per evaluation with the
# chi sums rescaled to 5000 steps, 8 trials, as many generations as fit in MINUTES
# (checkpointed every chunk; a second call resumes).  Writes the run to OUT_DIR.
#   bash scripts/experiments/ch4_exp0_seeded.sh OUT_DIR MINUTES INIT [extra mjxswarm evolve args]
# docs/results/ch4.md, "Exp-0 continued from the best genome":
#   bash scripts/experiments/ch4_exp0_seeded.sh runs/exp0-continued 6 runs/exp0/best_genomes.npy:2 --generations 180
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; init=${3:?INIT}; shift 3
start=(--init-genome "$init")
[ -f "$out/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch4-exp0 --setting 0-C --trials 8 --out "$out" "${start[@]}" \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set chunk=10 \
  --max-minutes "$minutes" --no-progress "$@"
