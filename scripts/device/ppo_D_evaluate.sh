#!/usr/bin/env bash
# After ppo_D.sh on the same warm machine: re-evaluates the seed with the highest mean r1 over
# the last 20 % of updates (50 episodes, Ch7 §7.3.4) and puts eval/ into $OUT/eval.tgz.
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/ppoD}
S=$(python - "$R/metrics.csv" <<'PY'
import collections, csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
last = max(int(r['update']) for r in rows)
m = collections.defaultdict(list)
for r in rows:
  if int(r['update']) >= 0.8 * last:
    m[int(r['seed'])].append(float(r['info_r1']))
print(max(m, key=lambda s: sum(m[s]) / len(m[s])))
PY
)
echo "best seed $S"
set -o pipefail
python scripts/ch7_evaluate.py $R --setting D --seeds 10 --seed-index $S --episodes ${EPISODES:-50} $EXTRA 2>&1 | grep -v "^Module " | tail -6 || exit 1
mkdir -p $OUT/eval_s$S && cp $R/eval/* $OUT/eval_s$S/ && tar czf $OUT/eval.tgz -C $OUT eval_s$S && rm -r $OUT/eval_s$S
ls -la $OUT
