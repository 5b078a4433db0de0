#!/usr/bin/env bash
# Ch7 §7.3.3-7.3.4 (Fig 7.5): reward settings A, B, C and D side by side, 10 seeds each, in one
# vmapped program of 40 trainings (training i: setting i // 10, seed i % 10, with the PRNG key of
# seed i % 10 of a single-setting run), the ch7-line preset at the thesis's sizes (10 robots, 16
# actors, horizon 128, 5000-step episodes, 7812 updates), for MINUTES (checkpointed every 25
# updates; a second call resumes). Once all updates are done, the re-evaluation follows (once;
# OUT_DIR/eval): every training's policy and its untrained policy in CH7_EPISODES (50) fresh
# episodes of the whole episode length, each rewarded by its own setting; Mann-Whitney U of the
# settings against each other (stats_settings/: --group setting --by update, the trained rows
# are those of the last update) and of trained against untrained per setting (stats_trained/:
# --group update --by setting), for the largest cluster, the cluster's mean x, the ellipse's
# diameters (at the last step), r2 per step and the return; box plots of them by setting
# (box/); the r1 and r2 curves per setting (curves/); the paths and factors over time of each
# setting's seed with the highest r1 over the last 20 % of updates, trained and untrained (fig/).
#   bash scripts/experiments/ch7_ppo_settings.sh OUT_DIR MINUTES [extra mjxswarm train args]
# e.g. with Warp's CG 16/8 solver:
#   bash scripts/experiments/ch7_ppo_settings.sh runs/ch7-ABCD 60 \
#     --set physics.solver=cg --set physics.iterations=16 --set physics.ls_iterations=8
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
resume=()
[ -f "$out/checkpoint.json" ] && resume=(--resume)
python -m mjxswarm train ch7-line --setting A,B,C,D --seeds 10 --out "$out" "${resume[@]}" \
  --set chunk=25 --max-minutes "$minutes" --no-progress "$@"
done=$(python -c "import json; print(int(json.load(open('$out/checkpoint.json'))['update'] >= json.load(open('$out/config.json'))['updates']))")
if [ "$done" != 1 ] || [ -f "$out/eval/evaluation.json" ]; then  # not done yet, or evaluated already
  exit 0
fi
episodes=${CH7_EPISODES:-50}; ev=$out/eval
python -m mjxswarm analyze evaluate "$out" --untrained --evaluations "$episodes" --seed 123 --series --out "$ev"
values=(); for v in n_largest_cluster mean_x d_major d_minor r2 return; do values+=(--value "$v"); done
python -m mjxswarm analyze compare "$ev/evaluation.csv" "${values[@]}" --group setting --by update \
  --out "$ev/stats_settings" > /dev/null
python -m mjxswarm analyze compare "$ev/evaluation.csv" "${values[@]}" --group update --by setting \
  --out "$ev/stats_trained" > /dev/null
for v in n_largest_cluster mean_x d_major d_minor return; do
  python -m mjxswarm analyze figures "$ev/evaluation.csv" --value "$v" --group setting --by update \
    --out "$ev/box" > /dev/null
done
for r in r1 r2; do
  python -m mjxswarm analyze figures "$out" --x env_steps --column "info_$r" --out "$ev/curves/$r" > /dev/null
done
# each setting's best seed (a training index) by r1 over the last 20 % of updates
python -c "import json, pathlib; from mjxswarm import analyze
c = json.load(open('$out/config.json'))
for s in c['settings']:
  print(s, analyze.best_by(pathlib.Path('$out'), 'info_r1', [i for i, x in enumerate(c['training_settings']) if x == s]))" |
while read -r setting best; do
  name=$(basename "$out")_$best
  python -m mjxswarm analyze figures --series "$ev/series/$name.npz" --series "$ev/series/${name}_untrained.npz" \
    --marks 1000,2500,4000 --out "$ev/fig/$setting" > /dev/null
done
echo "$ev"
