#!/usr/bin/env bash
# Ch6 collective step climbing (preset ch6-step: Ch4 Exp-0 0-C -> Exp-1 1-A -> the acute step,
# ten thick-shell robots, Elman 56-64-14, (mu, lambda) = (64, 192), ten trials), reduced to fit
# HOURS on one GPU, then the analysis of §6.3:
#  1. OUT_DIR/run: the evolution.  Population, robots, trials, M and every fitness constant stay
#     as the preset has them; T and the generations G (the same in every stage) shrink to fit
#     the budget: T = 5000 and G = 1000 (the thesis) if they fit, else T is cut first, down to
#     1500 steps (50 s: the robots start 10-15 m before the face), then G.  With T < 5000 the
#     chi/phi sums are rescaled to 5000 steps (fitness.delta.chi_reference_steps) and 1-A's
#     I = 40 m is scaled by T / 5000 (as the Ch4 recipes do); the step stage's I (12.5 m) is a
#     place, not a time, and stays.  The plan is printed and kept in OUT_DIR/plan.txt.
#  2. OUT_DIR/eval: the best 10 of each trial's final population (ranked on 10 placements of
#     their own) re-evaluated 100 times (Fig 6.8's 100 controllers x 100 trials), every factor
#     a column of evaluation.csv.
#  3. OUT_DIR/eval/stats: Spearman correlation of each factor with fitness_3 per controller
#     (analyze compare; OUT_DIR/eval/stats/fitness_3_correlations.csv stacks them into one
#     table), and OUT_DIR/fig/ the box plots of r per factor (Fig 6.8).
#  4. OUT_DIR/fig/<column>/curves.png: climbs (fitness_3, best and population mean, Fig 6.4)
#     and each factor's population mean per generation (Fig 6.7), mean +- sd over trials.
# The budget assumes RATE robot control-steps per second for the whole pipeline (default 5e5:
# docs/benchmarks.md measures 0.5-0.7M at N = 10 on one H100/H200); set RATE=... to re-plan.
# FROM (optional) starts the step stage alone from a 1-A run with lambda = 192 (a directory:
# --init-from) or around saved genomes (a .npy, e.g. a Table 4.1-sized run's best_genomes.npy:
# --init-genome); then the budget goes to the step stage only.  A second call resumes.
#   bash scripts/experiments/ch6_step.sh OUT_DIR [HOURS] [FROM] [extra mjxswarm evolve args]
# docs/results/ch6.md:
#   bash scripts/experiments/ch6_step.sh runs/ch6 8
set -euo pipefail
out=${1:?OUT_DIR}; hours=${2:-8}; from=${3:-}; shift $(( $# < 3 ? $# : 3 ))
rate=${RATE:-5e5}
run="$out/run"; mkdir -p "$out"

# T, G and the evolution's share of the budget (the re-evaluation's cost is set aside first)
read -r steps gens evo_minutes < <(python - "$hours" "$rate" "$from" <<'EOF'
import sys
from mjxswarm.experiments import ch6
hours, rate, seeded = float(sys.argv[1]), float(sys.argv[2]), not sys.argv[3]
lam, n, trials = ch6.POPULATION, ch6.ROBOTS, ch6.TRIALS
robots_per_gen = (1 + n + n) * trials * lam if seeded else n * trials * lam  # 0-C has one robot
reeval = n * (trials * lam * 10 + trials * ch6.BEST_PER_TRIAL * ch6.REEVALUATIONS)
budget = 0.85 * hours * 3600 * rate  # robot-steps; 15 % for compiling, checkpoints, figures
steps = 5000
while steps > 1500 and steps * (robots_per_gen * 1000 + reeval) > budget:
  steps -= 500
gens = max(1, min(1000, int((budget / steps - reeval) // robots_per_gen)))
evo_s = steps * robots_per_gen * gens / rate
print(steps, gens, max(1, int(1.3 * evo_s / 60) + 10))
EOF
)
follow=$(python -c "print(40.0 * $steps / 5000)")
short=()
if [ "$steps" -lt 5000 ]; then
  short=(--set steps="$steps" --set fitness.delta.chi_reference_steps=5000)
  [ -z "$from" ] && short+=(--set stage1.fitness.follow_x="$follow")
fi
printf 'T %s, G %s per stage, evolution stop after %s min, RATE %s, FROM %s\n' \
  "$steps" "$gens" "$evo_minutes" "$rate" "${from:-none (0-C, 1-A, step)}" | tee "$out/plan.txt"

start=()
case "$from" in
  '') ;;
  *.npy) start=(--init-genome "$from") ;;
  *) start=(--init-from "$from") ;;
esac
[ -f "$run/checkpoint.json" ] && start=(--resume)
python -m mjxswarm evolve ch6-step --out "$run" "${start[@]}" --generations "$gens" "${short[@]}" \
  --set chunk=10 --max-minutes "$evo_minutes" --no-progress "$@"

factors=(sigma_box m_kp m_pn2 m_pn3 m_to)
python -m mjxswarm analyze evaluate "$run" --top 10 --screen-evaluations 10 --evaluations 100 \
  --out "$out/eval"
correlate=(); for f in "${factors[@]}"; do correlate+=(--correlate "$f"); done
python -m mjxswarm analyze compare "$out/eval/evaluation.csv" --value fitness_3 --by controller \
  "${correlate[@]}" --out "$out/eval/stats"
for col in fitness_3_best fitness_3_mean "${factors[@]/%/_mean}"; do
  python -m mjxswarm analyze figures "$run" --column "$col" --out "$out/fig/$col"
done
# last: with a constant fitness_3 (no robot climbed) every r is undefined and this refuses, naming it
python -m mjxswarm analyze figures "$out/eval/stats/fitness_3_correlations.csv" --value r --group x --out "$out/fig"
