#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-1 setting 1-A for $1
# minutes, every trial around one genome: by default the hand-set Elman tripod
# (docs/data/elman_tripod_genome.npy), which walks steadily from any start heading. Exp-0 run
# 5's runner (INIT=docs/data/ch4_exp0_0C_h100_T1000_chi5000_tripod_seed_best_genomes.npy:4)
# is tuned to Exp-0's +x start: from the corridor's random headings it flips over (CPU replay,
# docs/evolution.md). T = 1000 (33 s) with χ rescaled to 5000 steps, the thesis's I = 40 m.
# A second call resumes $R. Outputs into $OUT: exp1s.tgz (config, metrics, best genomes,
# fitness plot; no checkpoint).
#   bash scripts/device/exp1_seeded.sh 8
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/exp1s}
SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set chunk=5"}
RES="--init-genome ${INIT:-docs/data/elman_tripod_genome.npy}"
[ -f $R/checkpoint.msgpack ] && RES="--resume"
set -o pipefail
python -m mjxswarm.cli evolve ch4-exp1 --setting 1-A --trials ${TRIALS:-5} $SETS \
  --max-minutes $1 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20
RC=$?
mkdir -p $OUT/exp1s && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/exp1s/ || RC=1
tar czf $OUT/exp1s.tgz -C $OUT exp1s && rm -r $OUT/exp1s; ls -la $OUT
exit $RC
