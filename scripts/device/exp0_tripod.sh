#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: Ch4 Exp-0 setting 0-C for $1
# minutes from the hand-set Elman tripod genome (scripts/elman_tripod.py: a steady walker in
# the thesis's own 56-64-14 network), as exp0_sweep.sh's two-point sweep of δ3's c5, 6 trials
# per point, every trial σ_init-spread around that one genome. A second call resumes $R.
#   bash scripts/device/exp0_tripod.sh 7
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
export R=${R:-/tmp/runs/exp0t}
export SETS=${SETS:-"--set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set chunk=10"}
G=/tmp/runs/tripod_genome.npy
mkdir -p /tmp/runs
[ -f $G ] || python scripts/elman_tripod.py ch4-exp0 --setting 0-C --out $G $SETS || exit 1
cp $G $OUT/
INIT=$G bash scripts/device/exp0_sweep.sh $1
