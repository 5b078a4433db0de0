#!/usr/bin/env bash
# On the GPU machine, after ../shared/device's stage scripts: PPO setting D, 10 seeds, for $1
# minutes (resumes $R when it holds a checkpoint), then the small outputs (not the
# checkpoint) into $OUT/ppoD.tgz.
# EXTRA: more train arguments (e.g. --set overrides for a CPU smoke test; pass the same to
# ppo_D_evaluate.sh).
#   bash scripts/device/ppo_D.sh 7            # Warp (the default on a GPU with warp-lang)
#   IMPL=jax bash scripts/device/ppo_D.sh 4   # MJX's JAX backend: one call, no warp-lang
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1
R=${R:-/tmp/runs/ppoD}
RES=""; [ -f $R/checkpoint.msgpack ] && RES="--resume"
IMPL_ARG=""; [ -n "$IMPL" ] && IMPL_ARG="--impl $IMPL"
set -o pipefail  # a failed run makes this script fail (after returning what it left)
python -m mjxswarm.cli train ch7-line --setting D --seeds 10 $IMPL_ARG --set chunk=${CHUNK:-25} \
  --max-minutes $1 --out $R --no-progress $RES $EXTRA 2>&1 | grep -v "^Module " | tail -40
RC=$?
# no checkpoint: 10 seeds' is 229 MB on the JAX backend, beyond what comes back from the device
mkdir -p $OUT/ppoD && cp $R/*.json $R/metrics.csv $R/training.png $OUT/ppoD/
tar czf $OUT/ppoD.tgz -C $OUT ppoD && rm -r $OUT/ppoD; ls -la $OUT
exit $RC
