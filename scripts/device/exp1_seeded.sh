#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-1 setting 1-A for $1
# minutes, every trial around one genome: by default the hand-set Elman tripod that steers
# towards +x with the compass and lights its LEDs (docs/data/elman_tripod_steer_genome.npy,
# `evolve.tripod_genome(config, steer=0.5, leds=True)`): Exp-1's corridor starts robots at
# random headings, and fitness_2 counts robots that see an LED ahead. T = 1000 (33 s) with
# χ rescaled to 5000 steps and I rescaled likewise, 40 m × 1000/5000 = 8 m. A two-point sweep
# of K2, 3 trials each (run 6): Table B.1's 4e-4 and 0.1 (= K1 x_max / (N T): both parts of Eq 4.7
# equal at their maxima). A second call resumes $R. Outputs into $OUT: exp1s.tgz (config,
# metrics, best genomes, fitness plot; the checkpoint only with CKPT=1).
#   bash scripts/device/exp1_seeded.sh 7   # run 6: 7 minutes, then 1.4 resumed
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/exp1s}
SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8 --set chunk=5"}
SWEEP=${SWEEP:-"--sweep fitness.k2=4e-4,0.1"}
RES="--init-genome ${INIT:-docs/data/elman_tripod_steer_genome.npy}"
[ -f $R/checkpoint.msgpack ] && RES="--resume"
set -o pipefail
python -m mjxswarm.cli evolve ch4-exp1 --setting 1-A --trials ${TRIALS:-3} $SETS $SWEEP \
  --max-minutes $1 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20
RC=$?
mkdir -p $OUT/exp1s && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/exp1s/ || RC=1
tar czf $OUT/exp1s.tgz -C $OUT exp1s && rm -r $OUT/exp1s
# CKPT=1: the checkpoint too, in 15 MB parts (files come back only up to 16 MiB each), to
# continue in a later session (docs/evolution.md, "Continuing a GPU run across device sessions")
[ "${CKPT:-0}" = 1 ] && split -b 15M $R/checkpoint.msgpack $OUT/ckpt.part.   # checkpoint.json is in the tgz
ls -la $OUT
exit $RC
