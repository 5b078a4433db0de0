#!/usr/bin/env bash
# Ch7 §7.3.4 re-evaluation of a PPO run (docs/results/ch7.md), into RUN_DIR/eval: every seed's
# policy and its untrained policy (the weights its training started from) in CH7_EPISODES (50)
# fresh episodes of the whole episode length, with the measurement factors over time;
# Mann-Whitney U of trained against untrained, pooled over seeds (stats/) and per seed
# (stats_per_seed/), for the largest cluster, the cluster's mean x, the ellipse's diameters (at
# the last step), r2 per step and the return (over the episode); their box plots, trained
# against untrained with the pooled tests' marks (box/, cf. Fig 7.5); the paths (Fig 7.7) and
# factors over time (Fig 7.8) of the seed with the highest r1 over the last 20 % of updates,
# trained and untrained (fig/).
#   bash scripts/experiments/ch7_reevaluate.sh RUN_DIR
set -euo pipefail
run=${1:?RUN_DIR}; episodes=${CH7_EPISODES:-50}; ev=$run/eval
python -m mjxswarm analyze evaluate "$run" --untrained --evaluations "$episodes" --seed 123 --series --out "$ev"
values=(); for v in n_largest_cluster mean_x d_major d_minor r2 return; do values+=(--value "$v"); done
python -m mjxswarm analyze compare "$ev/evaluation.csv" "${values[@]}" --group update --out "$ev/stats" > /dev/null
python -m mjxswarm analyze compare "$ev/evaluation.csv" "${values[@]}" --group update --by trial \
  --out "$ev/stats_per_seed" > /dev/null
python -m mjxswarm analyze figures "$ev/evaluation.csv" "${values[@]}" --group update --out "$ev/box" > /dev/null
best=$(python -c "import json, pathlib; from mjxswarm import analyze
seeds = json.load(open('$run/config.json'))['seeds']
print(analyze.best_by(pathlib.Path('$run'), 'info_r1', list(range(seeds))))")
name=$(basename "$run")_$best
python -m mjxswarm analyze figures --series "$ev/series/$name.npz" --series "$ev/series/${name}_untrained.npz" \
  --marks 1000,2500,4000 --out "$ev/fig"
echo "$ev"
