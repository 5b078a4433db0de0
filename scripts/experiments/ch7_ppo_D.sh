#!/usr/bin/env bash
# Ch7 PPO, reward setting D (r1 + g(r1) r2), the ch7-line preset at the thesis's sizes (10 robots,
# 16 actors, horizon 128, 5000-step episodes, 1.6e7 steps = 7812 updates per seed), 10 seeds in
# one vmapped program, for MINUTES (checkpointed every 25 updates; a second call resumes).
# Once all updates are done, ch7_reevaluate.sh follows (once; OUT_DIR/eval).
#   bash scripts/experiments/ch7_ppo_D.sh OUT_DIR MINUTES [extra mjxswarm train args]
# docs/results/ch7.md (Warp physics, the CG 16/8 solver):
#   bash scripts/experiments/ch7_ppo_D.sh runs/ch7-D 60 \
#     --set physics.solver=cg --set physics.iterations=16 --set physics.ls_iterations=8
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
resume=()
[ -f "$out/checkpoint.json" ] && resume=(--resume)
python -m mjxswarm train ch7-line --setting D --seeds 10 --out "$out" "${resume[@]}" \
  --set chunk=25 --max-minutes "$minutes" --no-progress "$@"
done=$(python -c "import json; print(int(json.load(open('$out/checkpoint.json'))['update'] >= json.load(open('$out/config.json'))['updates']))")
if [ "$done" = 1 ] && [ ! -f "$out/eval/evaluation.json" ]; then
  bash "$(dirname "$0")/ch7_reevaluate.sh" "$out"
fi
