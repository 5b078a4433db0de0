#!/usr/bin/env bash
# Ch3 end to end (docs/results/ch3.md): one Env-1 run with the oscillator (ch3-step
# --setting env1-osc), whose final population starts Env-2 of settings A and C (one program,
# --setting A,C: OUT_DIR/AC, trials 0-4 A, 5-9 C) and D, as Ch3 §3.2.4 has it, and one Env-1
# run without it (env1-no-osc) whose final population starts setting B (OUT_DIR/B), at the
# thesis's sizes (Table 3.1: population 50,
# tournament 2, elite 1, sigma 0.02; Table 3.2: N_r 10, T 1000 / 800, M 1 / 3; 5 trials), with
# the generations cut to fit HOURS; then the analyses of §3.3-3.4:
#   OUT_DIR/fig3_8       the best controller of each setting (A, C, D, B), 100 evaluations
#                        (Fig 3.8: climbs)
#   OUT_DIR/steps        C's best on the seven steps of Fig 3.10, 100 evaluations each (Fig 3.11)
#   OUT_DIR/ablation     C's top 10 per trial (50) under settings I-IX, 100 evaluations each,
#                        Table 3.3's counts (Mann-Whitney U against I, one-sided, p < 0.05) and
#                        Fig 3.14's box plots (I vs IX)
#   OUT_DIR/alpha_beta   the same 50 under I, alpha, beta (Fig 3.13)
#   OUT_DIR/curves*      best fitness (Env-1, Fig 3.5) and best fitness_3 (Env-2, Fig 3.7) over generations
#   OUT_DIR/best.*       a replay of C's best controller: recording, paths, frame strip, mp4
# Order: Env-1 with the oscillator, A,C, D, the analyses of C (steps, ablation, alpha/beta,
# replay), then Env-1 without the oscillator, B, and Fig 3.8 over all four settings.
# Every evolution checkpoints every 10 generations and resumes when called again; a phase
# that stops unfinished (--max-minutes, which extra args may lower) ends the call there.
#   bash scripts/experiments/ch3_step.sh OUT_DIR [HOURS] [extra mjxswarm evolve args]
# Reductions (HOURS, default 8): every phase (Env-1, and Env-2 of each setting) runs
#   G = min(1000, (HOURS - 0.5 h for the analyses) * 3600
#                 / (2 SEC_ENV1 + SEC_ENV2_AC + SEC_ENV2_D + SEC_ENV2_B))
# generations.  SEC_* are seconds per generation measured on one H200 (docs/benchmarks.md,
# "Ch3 alone on the GPU"): Env-1 6.6 s under Newton 5/5 (3.3 s with CH3_ENV1_SET's CG 16/8:
# set SEC_ENV1=3.3 with it), A and C's Env-2 together 9.9 s, D's one-robot Env-2 1.1 s; B's
# Env-2 5.0 s is not measured but taken as half of A,C's (half its batch);
# --max-minutes stops each run at 1.2 times its share in any case.  T, N_r, population, M and
# the 5 trials are the thesis's.
# Knobs (environment): CH3_GENERATIONS (every phase), CH3_ENV1_GENERATIONS (Env-1 alone,
# default CH3_GENERATIONS: e.g. to take Env-2 further from an Env-1 run that has ended),
# CH3_EVALUATIONS (100), CH3_ABLATION_EVALUATIONS (the ablation and alpha/beta sets'
# evaluations per controller and condition, default CH3_EVALUATIONS), CH3_TOP (10),
# CH3_SCREEN (placements ranking --top, 10), CH3_STEPS (replay steps, 800),
# CH3_SET (space-separated --set items for every evolution), CH3_ENV1_SET (the same for the
# Env-1 run only: e.g. "physics.solver=cg physics.iterations=16 physics.ls_iterations=8", the
# walking-only solver of docs/benchmarks.md, 1.8x faster; Env-2's climbs keep the default),
# CH3_IMPL (physics backend of every command, e.g. jax).
set -euo pipefail
out=${1:?OUT_DIR}; hours=${2:-8}; shift $(( $# >= 2 ? 2 : 1 ))
evals=${CH3_EVALUATIONS:-100}; aevals=${CH3_ABLATION_EVALUATIONS:-$evals}; top=${CH3_TOP:-10}; screen=${CH3_SCREEN:-10}; replay=${CH3_STEPS:-800}
sec1=${SEC_ENV1:-6.6}; sec2=${SEC_ENV2_AC:-9.9}; sec2d=${SEC_ENV2_D:-1.1}; sec2b=${SEC_ENV2_B:-5.0}
sets=(); for s in ${CH3_SET:-}; do sets+=(--set "$s"); done
env1_sets=(); for s in ${CH3_ENV1_SET:-}; do env1_sets+=(--set "$s"); done
impl=(); [ -n "${CH3_IMPL:-}" ] && impl=(--set "physics.impl=$CH3_IMPL")
mjx() { python -m mjxswarm "$@"; }

# generations of every phase, and the minutes of a phase whose generation takes SEC seconds
per_gen=$(python -c "print(2 * $sec1 + $sec2 + $sec2d + $sec2b)")
gens=${CH3_GENERATIONS:-$(python -c "print(min(1000, max(1, int(max($hours - 0.5, $hours * 0.5) * 3600 / $per_gen))))")}
gens1=${CH3_ENV1_GENERATIONS:-$gens}
minutes() { python -c "print(max(1.0, 1.2 * $2 * $1 / 60))"; }  # SEC GENERATIONS
evolve() {  # SETTING DIR_NAME SEC GENERATIONS [extra evolve args]
  local setting=$1 dir="$out/$2" g=$4 m; m=$(minutes "$3" "$4"); shift 4
  local resume=(); [ -f "$dir/checkpoint.json" ] && resume=(--resume)
  echo "ch3-step $setting: $g generations, at most $m minutes" >&2
  mjx evolve ch3-step --setting "$setting" --generations "$g" --out "$dir" "${resume[@]}" \
    --set chunk=10 "${sets[@]}" "${impl[@]}" --max-minutes "$m" --no-progress "$@"
  # a phase stopped by its time limit ends the recipe here: the next phases start from its
  # final population, so they wait for a call that resumes and completes it
  if ! python -c "import json, sys; s = json.load(open('$dir/summary.json'))
sys.exit(s['generations_done'] < s['generations'])"; then
    echo "ch3-step $setting stopped before generation $g: call the recipe again to resume" >&2
    exit 0
  fi
}
from_env1() {  # RUN ENV1: continue ENV1's population (a resumed run keeps its own)
  [ -f "$out/$1/checkpoint.json" ] || echo --init-from "$out/$2"
}
evolve env1-osc env1-osc "$sec1" "$gens1" "${env1_sets[@]}" "$@"
# A and C: one program (a sweep of the controller's use_bridge switch), each trial t from
# Env-1's trial t mod 5
# shellcheck disable=SC2046
evolve A,C AC "$sec2" "$gens" $(from_env1 AC env1-osc) "$@"
# shellcheck disable=SC2046
evolve D D "$sec2d" "$gens" $(from_env1 D env1-osc) "$@"
half=$(python -c "import json; print(json.load(open('$out/AC/config.json'))['trials'] // 2)")
A_RUN="$out/AC:$(seq -s, 0 $((half - 1)))"; C_RUN="$out/AC:$(seq -s, "$half" $((2 * half - 1)))"
names=(--point-label controller.use_bridge=True=A --point-label controller.use_bridge=False=C)
# an analysis output newer than every evolution's checkpoint is kept, so that a call stopped
# in the analyses goes on where it stopped (a checkpoint is rewritten only when generations run;
# delete an output to redo it, e.g. with other CH3_EVALUATIONS)
current() {  # FILE RUN...: FILE is newer than each RUN's checkpoint
  local file=$1 run; shift
  [ -f "$file" ] || return 1
  for run in "$@"; do [ "$file" -nt "$out/$run/checkpoint.msgpack" ] || return 1; done
  echo "$file is newer than the checkpoints of $*: kept" >&2
}

# Fig 3.5 / 3.7: best fitness and best fitness_3 of each generation, mean over the trials
mjx analyze figures "$out/env1-osc" --column best --out "$out/curves_env1"
mjx analyze figures "$out/AC" "$out/D" "${names[@]}" --column best --column fitness_3_best --out "$out/curves"

# Fig 3.10 / 3.11: C's best controller on the seven steps
current "$out/steps/evaluation.csv" AC ||
  mjx analyze evaluate "$C_RUN" --best-by best_so_far --conditions ch3-steps --evaluations "$evals" "${impl[@]}" \
    --out "$out/steps"
mjx analyze compare "$out/steps/evaluation.csv" --value fitness_3 --group condition --reference step1 \
  --out "$out/steps"
mjx analyze figures "$out/steps/evaluation.csv" --value fitness_3 --group condition --out "$out/steps"

# Table 3.3 and Fig 3.14: C's top 10 of each trial under I-IX; the count of controllers whose
# climbs (fitness_3) fell significantly below I, per trial and in total
for set in ablation alpha-beta; do
  dir="$out/${set/-/_}"
  current "$dir/evaluation.csv" AC ||
    mjx analyze evaluate "$C_RUN" --top "$top" --screen-evaluations "$screen" --conditions "ch3-$set" \
      --evaluations "$aevals" "${impl[@]}" --out "$dir"
  for value in fitness_3 total; do
    mjx analyze compare "$dir/evaluation.csv" --value "$value" --group condition --by controller --reference I \
      --count-by trial --correction none --alternative less --out "$dir/per_controller"
  done
  mjx analyze compare "$dir/evaluation.csv" --value fitness_3 --group condition --reference I --out "$dir"
  mjx analyze figures "$dir/evaluation.csv" --value fitness_3 --group condition --out "$dir"
done

# C's best controller replayed once: paths and heat map, a frame strip and an mp4 (drawing
# needs OpenGL: where there is none, draw best.npz elsewhere with the same two commands)
current "$out/best.npz" AC ||
  mjx analyze record "$out/AC" --among "$half:$((2 * half))" --steps "$replay" "${impl[@]}" --out "$out/best.npz"
mjx analyze figures --recording "$out/best.npz" --marks "$((replay / 2)),$replay" --out "$out/best"
if ! { mjx analyze video --recording "$out/best.npz" --every 40 --out "$out/best_strip.png" &&
  mjx analyze video --recording "$out/best.npz" --every 2 --camera overview --out "$out/best.mp4"; }; then
  echo "video: not drawn here; elsewhere: mjxswarm analyze video --recording $out/best.npz --out best.mp4" >&2
fi

# B: its own Env-1 population, evolved without the oscillator (§3.3)
evolve env1-no-osc env1-no-osc "$sec1" "$gens1" "${env1_sets[@]}" "$@"
# shellcheck disable=SC2046
evolve B B "$sec2b" "$gens" $(from_env1 B env1-no-osc) "$@"
mjx analyze figures "$out/env1-osc" "$out/env1-no-osc" --column best --out "$out/curves_env1"
mjx analyze figures "$out/AC" "$out/D" "$out/B" "${names[@]}" --column best --column fitness_3_best \
  --out "$out/curves"

# Fig 3.8: each setting's best controller (its best trial), 100 fresh placements
current "$out/fig3_8/evaluation.csv" AC D B ||
  mjx analyze evaluate "$A_RUN" "$C_RUN" "$out/D" "$out/B" --best-by best_so_far --evaluations "$evals" \
    "${impl[@]}" --out "$out/fig3_8"
mjx analyze compare "$out/fig3_8/evaluation.csv" --value fitness_3 --group controller --out "$out/fig3_8"
mjx analyze figures "$out/fig3_8/evaluation.csv" --value fitness_3 --group controller --out "$out/fig3_8"
