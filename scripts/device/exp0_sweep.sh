#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-0 setting 0-C for $1
# minutes (T = 1000, chi sums rescaled to 5000 steps) as a two-point sweep of δ3's c5 in one
# vmapped program, 6 trials per point: Table B.1's 1.5e-4 (trials 0-5) and 2.86e-5
# (trials 6-11, δ3 at its maximum for a torso as steady as the hand tripod's, χ3 <= 561).
# Each trial starts around its own best genome of run 4 (docs/data's sweep_c5 file, 12 rows),
# or resumes $R's checkpoint. Run 4 itself started both points around the same 6 genomes:
#   INIT=docs/data/ch4_exp0_0C_h200_T1000_chi5000_run3_best_genomes.npy:4,3,7,5,2,1,4,3,7,5,2,1
# Outputs into $OUT: exp0s.tgz (config, metrics, best genomes, fitness plot; no checkpoint,
# 58 MB, which stays in $R for the next call).
#   bash scripts/device/exp0_sweep.sh 8
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/exp0s}
SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000"}
RES="--init-genome ${INIT:-docs/data/ch4_exp0_0C_h100_T1000_chi5000_sweep_c5_best_genomes.npy}"
[ -f $R/checkpoint.msgpack ] && RES="--resume"
set -o pipefail  # a failed run makes this script fail (after returning what it left)
python -m mjxswarm.cli evolve ch4-exp0 --setting 0-C --trials ${TRIALS:-6} $SETS \
  --sweep fitness.delta.posture.c5=1.5e-4,2.86e-5 --generations 1000 --max-minutes $1 \
  --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20
RC=$?
mkdir -p $OUT/exp0s && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/exp0s/ || RC=1
tar czf $OUT/exp0s.tgz -C $OUT exp0s && rm -r $OUT/exp0s; ls -la $OUT
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv
exit $RC
