#!/usr/bin/env bash
# Re-evaluates a ch7-line setting-D run (Ch7 §7.3.4): picks the seed with the highest mean r1
# over the last 20 % of its updates (metrics.csv) and runs its deterministic policy for EPISODES
# fresh episodes (the thesis: 50 x 5000 steps), writing RUN_DIR/eval/ (trajectories.png,
# factors.png, factors.json).  The remaining arguments go to scripts/ch7_evaluate.py: give the
# training run's --set values (e.g. --set physics.impl=jax) and optionally --steps N.
#   bash scripts/experiments/ch7_evaluate_best.sh RUN_DIR EPISODES [extra ch7_evaluate.py args]
# docs/results/ch7.md:
#   bash scripts/experiments/ch7_evaluate_best.sh runs/ch7-D 10 --set physics.impl=jax --steps 4000
set -euo pipefail
run=${1:?RUN_DIR}; episodes=${2:?EPISODES}; shift 2
seed=$(python - "$run/metrics.csv" <<'PY'
import collections, csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
last = max(int(r['update']) for r in rows)
r1 = collections.defaultdict(list)
for r in rows:
  if int(r['update']) >= 0.8 * last:
    r1[int(r['seed'])].append(float(r['info_r1']))
print(max(r1, key=lambda s: sum(r1[s]) / len(r1[s])))
PY
)
echo "seed with the highest mean r1 over the last 20 % of updates: $seed"
python scripts/ch7_evaluate.py "$run" --setting D --seeds 10 --seed-index "$seed" \
  --episodes "$episodes" "$@"
