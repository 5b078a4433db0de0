#!/usr/bin/env bash
# Ch7 setting D with Table B.2's 16 actors per seed and with 256 (the fast variant, Table B.2's
# values otherwise), 10 seeds each in one vmapped program, MINUTES of training each (checkpointed;
# a second call resumes both), then their r1 and r2 curves against env steps per seed, so that
# the two compare per env step rather than per update:
#   OUT_DIR/a16, OUT_DIR/a256     the runs (metrics.csv with env_steps per seed)
#   OUT_DIR/r1, OUT_DIR/r2        curves.png: info_r1 / info_r2, mean ± sd over the seeds
#   bash scripts/experiments/ch7_ppo_actors.sh OUT_DIR MINUTES [extra mjxswarm train args]
set -euo pipefail
out=${1:?OUT_DIR}; minutes=${2:?MINUTES}; shift 2
here=$(dirname "$0")
bash "$here/ch7_ppo_D.sh" "$out/a16" "$minutes" "$@"
bash "$here/ch7_ppo_D.sh" "$out/a256" "$minutes" --set ppo.actors=256 "$@"
for r in r1 r2; do
  python -m mjxswarm analyze figures "$out/a16" "$out/a256" --x env_steps --column "info_$r" --out "$out/$r"
done
