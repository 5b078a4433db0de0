#!/usr/bin/env bash
# Ch7 PPO, reward setting D (r1 + g(r1) r2), the ch7-line preset at the thesis's sizes (10 robots,
# 16 actors, horizon 128, 5000-step episodes, 1.6e7 steps = 7812 updates per seed), 10 seeds in
# one vmapped program, for MINUTES (checkpointed every 25 updates; a second call resumes).
#   bash scripts/experiments/ch7_ppo_D.sh OUT_DIR MINUTES [extra mjxswarm train args]
# docs/results/ch7.md (MJX's JAX physics backend):
#   bash scripts/experiments/ch7_ppo_D.sh runs/ch7-D 5.5 --impl jax
# then the re-evaluation: mjxswarm analyze evaluate OUT_DIR --best-by info_r1 --series (docs/results/ch7.md).
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
resume=()
[ -f "$out/checkpoint.json" ] && resume=(--resume)
python -m mjxswarm train ch7-line --setting D --seeds 10 --out "$out" "${resume[@]}" \
  --set chunk=25 --max-minutes "$minutes" --no-progress "$@"
