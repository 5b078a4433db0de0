#!/usr/bin/env bash
# Ch5 path formation (docs/results/ch5.md): the preliminary evolution (one robot walks in Env-1;
# setting 'preliminary' of the ch5-path preset), then settings 1, 2 and 3, each starting from
# its final population P_G, 5 trials in one vmapped program, then the analyses of §5.3-5.4:
# fitness curves (Fig 5.5), the flexibility test (Fig 5.9: the best genome of every trial of
# every setting, 30 evaluations on each of the 10 terrains, Kruskal-Wallis across settings and
# Bonferroni-corrected Mann-Whitney U per terrain, box plots), heat maps and trajectories of the
# best controllers in their own field (Fig 5.6-5.8) and on terrains A = (0.2, 1.0) and
# B = (0.3, 1.0), the trajectories over the last tenth of the episode (Fig 5.10, 5.11).
#   bash scripts/experiments/ch5_path.sh OUT_DIR [HOURS] [--set KEY=VALUE ...]
# Reductions to fit HOURS (default 10): everything of the preset is kept (20 robots, λ = 192,
# μ = 64, 5 trials, Table 5.1) except T and the generations.  With RATE robot control steps per
# second (CH5_RATE; default the 20-robot Env-2 generation measured on one H200, docs/benchmarks.md:
# 3.65e5 under the preset's Newton 5/5, 1.36e6 when the --set items choose physics.solver=cg)
# and 85 % of HOURS for the evolutions, T is the largest of 5000, 2500, 1000 at which all of
# the thesis's generations fit (else 1000), and every stage's generations are the thesis's
# times the fraction f that fits at that T (setting 3 keeps 250 : 250 : 500; at least 2 per
# stage; the preliminary evolution once): Newton 5/5, 10 h -> T 1000, f 0.19; 100 h -> T 1000, all
# generations; CG 16/8 (--set physics.solver=cg --set physics.iterations=16 --set
# physics.ls_iterations=8), 10 h -> T 1000, f 0.71; 24 h -> T 1000, all generations; 100 h -> T 5000,
# the thesis's run.  Below T = 5000 the δ2-δ5 sums are rescaled to 5000 steps
# (fitness.delta.chi_reference_steps); re-evaluations use the same T, and the trajectories the
# last T / 10 steps (500 of 5000 in the thesis).  CH5_STEPS and CH5_FRACTION force T and f,
# CH5_MAX_MINUTES the per-setting wall limit (default 1.25 x its share; a stopped run resumes
# when the script is called again).  The --set items go to every evolve, evaluate and record
# (e.g. --set physics.impl=jax).  A tiny CPU check of the whole recipe:
#   CH5_STEPS=20 CH5_FRACTION=0.002 CH5_MAX_MINUTES=60 bash scripts/experiments/ch5_path.sh \
#     /tmp/ch5 1 --set robots=2 --set population=4 --set parents=2 --set trials=2 --set physics.impl=jax
set -euo pipefail
out=${1:?OUT_DIR}; hours=${2:-10}; shift $(( $# >= 2 ? 2 : 1 ))
sets=("$@")
for ((i = 0; i < ${#sets[@]}; i += 2)); do
  [ "${sets[i]}" = --set ] && [ $((i + 1)) -lt ${#sets[@]} ] || { echo "extra arguments must be --set KEY=VALUE pairs" >&2; exit 2; }
done
mkdir -p "$out"

# ---------------------------------------------------------------- the reduction
# the measured 20-robot Env-2 rate (docs/benchmarks.md, one H200): Newton 5/5 365k, CG 16/8 1.36M
case " ${sets[*]} " in
  *" physics.solver=cg "*) default_rate=1.36e6 ;;
  *) default_rate=3.65e5 ;;
esac
read -r steps fraction minutes < <(CH5_DEFAULT_RATE=$default_rate python - "$hours" <<'EOF'
import os, sys
from mjxswarm.experiments import ch5
hours = float(sys.argv[1])
rate = float(os.environ.get('CH5_RATE', os.environ['CH5_DEFAULT_RATE']))
budget = 0.85 * hours * 3600.0 * rate  # robot control steps for the three settings
cfg = ch5.ch5_path('1')
per_gen = cfg.population * cfg.trials  # scenes per generation
full = (ch5.PRELIMINARY_GENERATIONS * 1 + len(ch5.SETTINGS) * ch5.GENERATIONS * ch5.ROBOTS) * per_gen  # P_G once
steps = next((t for t in (5000, 2500, 1000) if budget >= full * t), 1000)
fraction = min(1.0, budget / (full * steps))
steps = int(os.environ.get('CH5_STEPS', steps))
fraction = float(os.environ.get('CH5_FRACTION', fraction))
minutes = float(os.environ.get('CH5_MAX_MINUTES', 1.25 * 0.85 * hours * 60.0 / 3))
print(steps, fraction, minutes)
EOF
)
tenth=$(( steps / 10 > 0 ? steps / 10 : 1 ))
echo "ch5: T = $steps, generations x $fraction, at most $minutes min per setting" >&2
fit=()
[ "$steps" -lt 5000 ] && fit=(--set fitness.delta.chi_reference_steps=5000)

# ---------------------------------------------------------------- evolution
# The preliminary evolution runs once (setting 'preliminary'); its final population P_G seeds
# all three settings (--init-from), as §5.2.3 has it.  A run stopped by its time limit resumes
# when the script is called again.
gens_of() {  # SETTING -> the --set stageK.generations items of its stages, times the fraction
  python - "$1" "$fraction" <<'EOF'
import sys
from mjxswarm.experiments import ch5
setting, f = sys.argv[1], float(sys.argv[2])
stages = ch5.ch5_path(setting, seeded=False).stages
print(' '.join(f'--set stage{k}.generations={max(2, round(st.generations * f))}' for k, st in enumerate(stages)))
EOF
}
evolve() {  # SETTING RUN [ARGS...]: begin the run with ARGS, or resume it
  local setting=$1 run=$2; shift 2
  local start=("$@")
  [ -f "$run/checkpoint.json" ] && start=(--resume)
  # shellcheck disable=SC2046
  python -m mjxswarm evolve ch5-path --setting "$setting" --out "$run" "${start[@]}" --set steps="$steps" \
    $(gens_of "$setting") "${fit[@]}" --set chunk=10 --max-minutes "$minutes" --no-progress "${sets[@]}"
}
finished() { python -c 'import json, sys; s = json.load(open(sys.argv[1])); sys.exit(s["generations_done"] < s["generations"])' "$1/summary.json"; }
evolve preliminary "$out/preliminary"
if ! finished "$out/preliminary"; then
  echo "ch5: the preliminary evolution stopped at its time limit; call the script again to resume it" >&2
  exit 0
fi
for s in 1 2 3; do
  evolve "$s" "$out/setting$s" --init-from "$out/preliminary"
done

# ---------------------------------------------------------------- Fig 5.5: fitness over generations
python -m mjxswarm analyze figures "$out"/setting{1,2,3} --column best_so_far --column mean --out "$out/figures"

# ---------------------------------------------------------------- Fig 5.9: flexibility test
flex="$out/flex"
mkdir -p "$flex"
for s in 1 2 3; do cp "$out/setting$s/best_genomes.npy" "$flex/setting$s.npy"; done
eval_args=(--preset ch5-path --evaluations 30 --steps "$steps" --seed 1 "${fit[@]}" "${sets[@]}")
# Δh = 0 (Env-1; ω means nothing there), then the 3 x 3 rough terrains (setting 2's Env-2 stage)
python -m mjxswarm analyze evaluate "$flex"/setting{1,2,3}.npy --setting 1 "${eval_args[@]}" --out "$flex/flat"
python -m mjxswarm analyze evaluate "$flex"/setting{1,2,3}.npy --setting 2 "${eval_args[@]}" \
  --vary stage1.scene.arena.terrain.delta_h=0.1,0.2,0.3 --vary stage1.scene.arena.terrain.omega=0.5,1.0,1.5 \
  --out "$flex/rough"
python -c 'import sys; from mjxswarm.experiments import ch5; ch5.flexibility_table(sys.argv[2:], sys.argv[1])' \
  "$flex/flexibility.csv" "$flex/flat/evaluation.csv" "$flex/rough/evaluation.csv"
python -m mjxswarm analyze compare "$flex/flexibility.csv" --value total --value fitness_1 --value fitness_2 \
  --value v_bar --value robots_on_back --group setting --by terrain --correction bonferroni --out "$flex/stats"
python -m mjxswarm analyze figures "$flex/flexibility.csv" --value total --group setting --by terrain --out "$flex/figures"

# ---------------------------------------------------------------- Fig 5.6-5.8, 5.10, 5.11: behaviour
pics="$out/pictures"
mkdir -p "$pics"
marks="$((steps * 2 / 5)),$((steps * 3 / 5)),$((steps * 4 / 5))"  # 2000, 3000, 4000 of 5000 (Fig 5.7)
recs=(); last=()
for s in 1 2 3; do
  row=$(python -c 'import sys, numpy as np; print(int(np.nanargmax(np.load(sys.argv[1]).reshape(-1))))' \
    "$out/setting$s/best_fitness.npy")
  # in the setting's own field (its last stage)
  python -m mjxswarm analyze record "$flex/setting$s.npy:$row" --preset ch5-path --setting "$s" --steps "$steps" \
    "${fit[@]}" "${sets[@]}" --out "$pics/setting${s}_own.npz"
  recs+=(--recording "$pics/setting${s}_own.npz")
  for terrain in A:0.2 B:0.3; do
    python -m mjxswarm analyze record "$flex/setting$s.npy:$row" --preset ch5-path --setting 2 --steps "$steps" \
      --set stage1.scene.arena.terrain.delta_h="${terrain#*:}" --set stage1.scene.arena.terrain.omega=1.0 \
      "${fit[@]}" "${sets[@]}" --out "$pics/setting${s}_${terrain%%:*}.npz"
    last+=(--recording "$pics/setting${s}_${terrain%%:*}.npz")
  done
done
python -m mjxswarm analyze figures "${recs[@]}" --marks "$marks" --out "$pics/figures"
python -m mjxswarm analyze figures "${last[@]}" --last "$tenth" --out "$pics/figures_last"
echo "ch5: done; tables in $flex, figures in $out/figures, $flex/figures and $pics/figures" >&2
