#!/usr/bin/env bash
# Ch4 in the thesis's order (§4.2-4.3, Fig 4.4-4.9) from random genomes, shortened to T = 1000
# steps per evaluation with the chi sums rescaled to 5000 steps and I = 8 m (40 m x 1000/5000);
# Table 4.1 and Table B.1 otherwise, 5 trials per setting.  One job per call, each resuming its
# checkpoint when called again, so the jobs of a stage may run side by side:
#   exp0     Exp-0 0-A, 0-B and 0-C as one program (--setting 0-A,0-B,0-C; trials 0-4, 5-9,
#            10-14), from random populations                                     -> OUT/exp0
#   exp0-c   Exp-0 0-C from a random population                                 -> OUT/exp0-C
#   exp0-ab  Exp-0 0-A and 0-B (a sweep of fitness.use_deltas = 0, 1: one program) -> OUT/exp0-AB
#   exp1     Exp-1 1-A and 1-C (a sweep of fitness.k2 = 4e-4, 0: one program), every trial from
#            the final population of 0-C's trial of the same index (--init-from OUT/exp0-C, or
#            OUT/exp0's 0-C trials 10-14)                                        -> OUT/exp1-AC
#   exp1-b   Exp-1 1-B from a random population                                 -> OUT/exp1-B
#   analyze  the figures and the re-test (OUT/analysis): the best individual's final x per
#            generation of Exp-0 (fig4_4, Fig 4.4), fitness_1 and fitness_2 (fig4_6), x (fig4_7)
#            and delta_1-5 (fig4_8) of Exp-1, mean +- sd over trials per setting; then the best
#            genome of every Exp-1 trial on the same K fresh placements (K in MINUTES' place,
#            e.g. 20), each with its setting's params, with Mann-Whitney U of 1-A against 1-C
#            (retest/stats over the placements, retest/stats_per_controller over the 5 + 5 trials'
#            controllers, retest/box) for fitness_1, fitness_2, x and the swarm factors
# MINUTES bounds the job's wall time (a later call resumes); the remaining arguments go to
# `mjxswarm evolve` (e.g. --generations 300 --set physics.solver=cg).  The analyze job takes
# the re-test's placements (default 20) as MINUTES' place, and the overrides the same way.
#   bash scripts/experiments/ch4_thesis.sh OUT_DIR JOB MINUTES [mjxswarm evolve args]
# docs/results/ch4.md, "Exp-0 -> Exp-1 from random genomes":
#   bash scripts/experiments/ch4_thesis.sh runs/ch4 exp0-c 7 --generations 300 $CG16 &
#   bash scripts/experiments/ch4_thesis.sh runs/ch4 exp0-ab 7 --generations 300 $CG16; wait
#   bash scripts/experiments/ch4_thesis.sh runs/ch4 exp1 8 --generations 100 $CG16
#   bash scripts/experiments/ch4_thesis.sh runs/ch4 analyze 20 $CG16
# with CG16="--set physics.solver=cg --set physics.iterations=16 --set physics.ls_iterations=8".
set -euo pipefail
out=${1:?OUT_DIR}; job=${2:?JOB}; minutes=${3:?MINUTES}; shift 3
short=(--set steps=1000 --set fitness.delta.chi_reference_steps=5000 --set fitness.follow_x=8)
evolve() {  # DIR ARGS...: begin DIR, or resume it
  local dir=$1; shift
  if [ -f "$dir/checkpoint.json" ]; then
    python -m mjxswarm evolve "$@" --out "$dir" --resume --max-minutes "$minutes" --no-progress "${extra[@]}"
  else
    python -m mjxswarm evolve "$@" --out "$dir" --max-minutes "$minutes" --no-progress "${extra[@]}"
  fi
}
extra=("${short[@]}" "$@")
case "$job" in
  exp0) evolve "$out/exp0" ch4-exp0 --setting 0-A,0-B,0-C --trials 5 --set chunk=10 ;;
  exp0-c) evolve "$out/exp0-C" ch4-exp0 --setting 0-C --trials 5 --set chunk=10 ;;
  exp0-ab) evolve "$out/exp0-AB" ch4-exp0 --setting 0-A --trials 5 --sweep fitness.use_deltas=0,1 --set chunk=10 ;;
  exp1)
    if [ -f "$out/exp0-C/checkpoint.json" ]; then init=(--init-from "$out/exp0-C")
    elif [ -f "$out/exp0/checkpoint.json" ]; then init=(--init-from "$out/exp0:10,11,12,13,14")
    else echo "exp1 needs $out/exp0-C (job exp0-c) or $out/exp0 (job exp0)" >&2; exit 2; fi
    [ -f "$out/exp1-AC/checkpoint.json" ] && init=()
    evolve "$out/exp1-AC" ch4-exp1 --setting 1-A --trials 5 --sweep fitness.k2=4e-4,0 --set chunk=5 "${init[@]}" ;;
  exp1-b) evolve "$out/exp1-B" ch4-exp1 --setting 1-B --trials 5 --set chunk=5 ;;
  analyze)
    an=$out/analysis; mkdir -p "$an"
    exp0=(); for d in exp0-AB exp0-C; do [ -f "$out/$d/metrics.csv" ] && exp0+=("$out/$d"); done
    exp1=(); for d in exp1-AC exp1-B; do [ -f "$out/$d/metrics.csv" ] && exp1+=("$out/$d"); done
    names=(); [ -f "$out/exp0-AB/metrics.csv" ] && names=(--point-label fitness.use_deltas=0=0-A --point-label fitness.use_deltas=1=0-B)
    if [ -f "$out/exp0/metrics.csv" ]; then  # the one-program Exp-0 stands for the other two
      exp0=("$out/exp0"); names=()
      for p in 0.0:0.0:0-A 1.0:0.0:0-B 1.0:1.0:0-C; do
        IFS=: read -r d g n <<< "$p"
        names+=(--point-label "fitness.use_deltas=$d fitness.use_gate=$g=$n")
      done
    fi
    if [ ${#exp0[@]} -gt 0 ]; then
      python -m mjxswarm analyze figures "${exp0[@]}" "${names[@]}" --column x_final_best --out "$an/fig4_4" > /dev/null
    fi
    names=(); [ -f "$out/exp1-AC/metrics.csv" ] && names=(--point-label fitness.k2=4e-4=1-A --point-label fitness.k2=0=1-C)
    if [ ${#exp1[@]} -gt 0 ]; then
      python -m mjxswarm analyze figures "${exp1[@]}" "${names[@]}" --column fitness_1_best --column fitness_2_best \
        --panels --out "$an/fig4_6" > /dev/null
      python -m mjxswarm analyze figures "${exp1[@]}" "${names[@]}" --column x_final_best --out "$an/fig4_7" > /dev/null
      d=(); for k in 1 2 3 4 5; do d+=(--column "delta${k}_best"); done
      python -m mjxswarm analyze figures "${exp1[@]}" "${names[@]}" "${d[@]}" --panels --out "$an/fig4_8" > /dev/null
    fi
    python -m mjxswarm analyze evaluate "$out/exp1-AC" --evaluations "$minutes" --seed 123 "${short[@]}" "$@" \
      --out "$an/retest"
    values=(); for v in fitness_1 fitness_2 x_final n_largest_cluster d_major d_minor; do values+=(--value "$v"); done
    python -m mjxswarm analyze compare "$an/retest/evaluation.csv" "${values[@]}" --group sweep \
      --out "$an/retest/stats" > /dev/null
    python -m mjxswarm analyze compare "$an/retest/evaluation.csv" "${values[@]}" --group sweep --per controller \
      --out "$an/retest/stats_per_controller" > /dev/null
    python -m mjxswarm analyze figures "$an/retest/evaluation.csv" "${values[@]}" --group sweep \
      --out "$an/retest/box" > /dev/null
    ;;
  *) echo "JOB: exp0, exp0-c, exp0-ab, exp1, exp1-b or analyze, got $job" >&2; exit 2 ;;
esac
