#!/usr/bin/env bash
# PPO setting D ($1 minutes) and the Exp-0 continuation ($2 minutes) side by side on one GPU,
# each with 45 % of its memory: more work per device minute when neither fills the GPU, but
# then neither's speed is a benchmark figure (run bench_ppo.py / bench_evolve.py alone).
#   bash scripts/device/ppo_D_and_exp0.sh 7 6
export XLA_PYTHON_CLIENT_MEM_FRACTION=0.45
bash scripts/device/exp0_continue.sh $2 > /tmp/exp0.log 2>&1 &
P=$!
bash scripts/device/ppo_D.sh $1; RC=$?
wait $P || RC=1
cat /tmp/exp0.log
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv
exit $RC
