#!/usr/bin/env bash
# Ch4 Exp-0 setting 0-C as the thesis runs it (random initial population, Table 4.1/B.1 values,
# 5 trials), shortened to T = 1000 steps per evaluation and to as many generations as fit in
# MINUTES (checkpointed every chunk; --resume continues).  Writes the run to OUT_DIR.
#   bash scripts/experiments/ch4_exp0_short.sh OUT_DIR MINUTES [extra mjxswarm evolve args]
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
resume=()
[ -f "$out/checkpoint.json" ] && resume=(--resume)
python -m mjxswarm evolve ch4-exp0 --setting 0-C --trials 5 --out "$out" "${resume[@]}" \
  --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set chunk=10 \
  --max-minutes "$minutes" --no-progress "$@"
