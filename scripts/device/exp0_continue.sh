#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-0 setting 0-C for $1
# minutes, T = 1000 with the chi sums rescaled to 5000 steps, 8 trials each started around its
# own best genome of run 3 (INIT, default docs/data's run-3 best genomes, one row per trial;
# FILE.npy:ROW gives one row to every trial), or resumed when $R holds a checkpoint.
# Then two replays of the best genome (recorded here, rendered on the dev machine with
# scripts/evolve_media.py render/trace) and the outputs into $OUT: exp0c.tgz and the
# checkpoint split into 15 MB parts (cat ckpt.part.* > checkpoint.msgpack to continue).
#   bash scripts/device/exp0_continue.sh 8
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/exp0c}
SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000"}
RES="--init-genome ${INIT:-docs/data/ch4_exp0_0C_h200_T1000_chi5000_run3_best_genomes.npy}"; [ -f $R/checkpoint.msgpack ] && RES="--resume"
set -o pipefail  # a failed run makes this script fail (after returning what it left)
python -m mjxswarm.cli evolve ch4-exp0 --setting 0-C --trials ${TRIALS:-8} $SETS --generations 1000 --max-minutes $1 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -40
RC=$?
mkdir -p $OUT/exp0c && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/exp0c/ || RC=1
for k in 0 1; do
  python scripts/evolve_media.py record ch4-exp0 --setting 0-C $SETS --genomes $R/best_genomes.npy --trial -1 --seed $k --out $OUT/exp0c/best_s$k.npz 2>&1 | grep -v "^Module " | tail -4 || RC=1
done
split -b 15M $R/checkpoint.msgpack $OUT/ckpt.part.; tar czf $OUT/exp0c.tgz -C $OUT exp0c && rm -r $OUT/exp0c; ls -la $OUT
exit $RC
