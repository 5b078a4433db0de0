#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-1 setting 1-A for $1
# minutes, every trial around one genome: by default the hand-set Elman tripod that steers
# towards +x with the compass and lights its LEDs (docs/data/elman_tripod_steer_genome.npy,
# `evolve.tripod_genome(config, steer=0.5, leds=True)`): Exp-1's corridor starts robots at
# random headings, and fitness_2 counts robots that see an LED ahead. T = 1000 (33 s) with
# χ rescaled to 5000 steps and I rescaled likewise, 40 m × 1000/5000 = 8 m. A two-point sweep
# of K2, 4 trials each: Table B.1's 4e-4 and 0.1 (= K1 x_max / (N T): both parts of Eq 4.7
# equal at their maxima). A second call resumes $R. Outputs into $OUT: exp1s.tgz (config,
# metrics, best genomes, fitness plot; no checkpoint).
#   bash scripts/device/exp1_seeded.sh 7
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/exp1s}
SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8 --set chunk=5"}
SWEEP=${SWEEP:-"--sweep fitness.k2=4e-4,0.1"}
RES="--init-genome ${INIT:-docs/data/elman_tripod_steer_genome.npy}"
[ -f $R/checkpoint.msgpack ] && RES="--resume"
set -o pipefail
python -m mjxswarm.cli evolve ch4-exp1 --setting 1-A --trials ${TRIALS:-4} $SETS $SWEEP \
  --max-minutes $1 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20
RC=$?
mkdir -p $OUT/exp1s && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/exp1s/ || RC=1
tar czf $OUT/exp1s.tgz -C $OUT exp1s && rm -r $OUT/exp1s; ls -la $OUT
exit $RC
