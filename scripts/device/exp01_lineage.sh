#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: the thesis's Exp-0 -> Exp-1 lineage
# (setting 1-A continues 0-C's population) from the steering, lit Elman tripod
# (docs/data/elman_tripod_steer_genome.npy), in device calls on one warm machine (run 7):
#   bash scripts/device/exp01_lineage.sh exp0 6   # Exp-0 0-C, start headings spread ±3.14 rad
#   bash scripts/device/exp01_lineage.sh exp1 8   # Exp-1 1-A --init-from that run's population
#   bash scripts/device/exp01_lineage.sh retest   # re-test on fresh placements (below)
# Exp-0: $TRIALS (4) trials around the seed, one robot on the flat field, each starting at a
# random heading (Exp-1's corridor does too, so the walker must keep turning to +x).
# Exp-1: the same trials, each from its own Exp-0 trial's final population (the ES's θ^(i) and
# step sizes), as a two-point sweep of K2 (Table B.1's 4e-4 and 0.1, run 6), $EVALS (2) placements
# per individual and generation (Eq 4.7's M). Both T = 1000 with χ rescaled to 5000 steps;
# Exp-1 I = 8 m. A repeated call resumes its run's checkpoint. Outputs into $OUT:
# exp0h.tgz / exp1h.tgz (config, metrics, best genomes, fitness plot), and the checkpoint in
# 15 MB parts (files come back only up to 16 MiB each): always for exp0, with CKPT=1 for exp1.
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R0=${R0:-/tmp/runs/exp0h}
R1=${R1:-/tmp/runs/exp1h}
TRIALS=${TRIALS:-4}
T=${T:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000"}
set -o pipefail  # a failed run makes this script fail (after returning what it left)
case "$1" in
  exp0)
    R=$R0; N=exp0h
    RES="--init-genome ${INIT:-docs/data/elman_tripod_steer_genome.npy}"
    [ -f $R/checkpoint.msgpack ] && RES="--resume"
    python -m mjxswarm.cli evolve ch4-exp0 --setting 0-C --trials $TRIALS $T \
      --set scene.placement.heading_spread=3.14 --set chunk=10 --generations 1000 \
      --max-minutes $2 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20 ;;
  exp1)
    R=$R1; N=exp1h
    P=$((TRIALS / 2))  # trials per K2 point: Exp-1 trial i continues Exp-0 trial i
    RES="--init-from $R0"
    # INIT1=FILE.npy: around Exp-0's best genomes instead (one row per trial), for a machine
    # that no longer holds Exp-0's checkpoint (run 7's was taken back between the calls)
    [ -n "$INIT1" ] && RES="--init-genome $INIT1"
    [ -f $R/checkpoint.msgpack ] && RES="--resume"
    python -m mjxswarm.cli evolve ch4-exp1 --setting 1-A --trials $P --sweep fitness.k2=4e-4,0.1 $T \
      --set fitness.follow_x=8 --set evaluations=${EVALS:-2} --set chunk=${CHUNK:-5} --generations 1000 \
      --max-minutes $2 --out $R --no-progress $RES 2>&1 | grep -v "^Module " | tail -20 ;;
  retest)
    # every individual of Exp-1's final population, the seed and both runs' best-so-far
    # genomes on the same $PICK_M (8) placements (key 0); then the 2 that follow most (fitness_2) of
    # each trial's final population again on $FINAL_M (16) other placements (key 1), next to the seed
    # and the best-so-far genomes, so that the picked ones are not scored on the placements
    # they were picked on
    E="python scripts/evaluate_genomes.py ch4-exp1 --setting 1-A $T --set fitness.follow_x=8 --batch 64"
    G="docs/data/elman_tripod_steer_genome.npy $R0/best_genomes.npy $R1/best_genomes.npy"
    mkdir -p $OUT/retest
    $E --genomes $G --population $R1 --evaluations ${PICK_M:-8} --seed 0 --out $OUT/retest/pick.jsonl > /dev/null || exit 1
    python - $OUT/retest/pick.jsonl $OUT/retest/picked.npy $R1 <<'PY' || exit 1
import json, sys
import numpy as np
from mjxswarm.evo import evolve
from mjxswarm.experiments import presets
lines = [json.loads(l) for l in open(sys.argv[1])]
pop = [l for l in lines if l['genome'].startswith(sys.argv[3] + ':')]
picks = []
for t in sorted({int(l['genome'].split(':')[-2]) for l in pop}):
  mine = sorted((l for l in pop if int(l['genome'].split(':')[-2]) == t), key=lambda l: -l['fitness_2'])
  picks += mine[:2]
  print('trial', t, 'population fitness_2 on key 0: mean', np.mean([l['fitness_2'] for l in mine]),
        'picked', [(l['genome'], round(l['fitness_2'])) for l in mine[:2]])
config = evolve.apply_overrides(presets.preset('ch4-exp1', '1-A', seeded=False), [])
pop_arr = evolve.final_population(sys.argv[3], config)
np.save(sys.argv[2], np.stack([pop_arr[int(l['genome'].split(':')[-2]), int(l['genome'].split(':')[-1])] for l in picks]))
json.dump([l['genome'] for l in picks], open(sys.argv[2] + '.json', 'w'))
PY
    $E --genomes $G $OUT/retest/picked.npy --evaluations ${FINAL_M:-16} --seed 1 --out $OUT/retest/final.jsonl > /dev/null || exit 1
    python -c "
import json, sys
for l in map(json.loads, open('$OUT/retest/final.jsonl')):
  print(l['genome'], 'fitness_2 %.0f +- %.0f  fitness_1 %.3f  x %.1f' % (l['fitness_2'], l['fitness_2_sd'], l['fitness_1'], l['x_final']))"
    ls -la $OUT/retest; exit 0 ;;
  *) echo "usage: $0 exp0|exp1 MINUTES | retest"; exit 2 ;;
esac
RC=$?
mkdir -p $OUT/$N && cp $R/*.json $R/metrics.csv $R/best_genomes.npy $R/best_fitness.npy $R/fitness.png $OUT/$N/ || RC=1
tar czf $OUT/$N.tgz -C $OUT $N && rm -r $OUT/$N
# Exp-0's checkpoint always comes back (4 trials: about 19 MB), so that a machine taken back
# before Exp-1 does not take Exp-0's population with it (run 7's was). To continue on a fresh
# machine: here, tar xzf exp0h.tgz -C runs && cat ckpt.part.* > runs/exp0h/checkpoint.msgpack;
# there, after the two stage calls, a third call with carry ["runs/exp0h"] and R0=runs/exp0h.
[ "$1" = exp0 ] && CKPT=${CKPT:-1}
[ "${CKPT:-0}" = 1 ] && { split -b 15M $R/checkpoint.msgpack $OUT/ckpt.part.; }
ls -la $OUT
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv
exit $RC
