#!/usr/bin/env bash
# The performance levers of docs/benchmarks.md measured as before/after pairs within one call on
# one GPU (Warp), every result a JSON line or a small text file under OUT_DIR as it goes, so a
# call cut short keeps what it finished.  In order of value (PARTS picks some, e.g. "1 2"):
#   1  physics at N = 10, B = 320 and 1024 against C MuJoCo on all host cores, same model and
#      options: Newton 5/5 (default) and 3/5, CG 24/8, 16/8 and 12/8      -> phys_*.jsonl
#   2  the full evolution pipeline (ch4-exp1 1-A, B = 320 = 5 trials x 64, T = 1000): the default
#      against CG 16/8 and 24/8                                          -> evolve_*.jsonl
#   3  the gait check on Warp (docs/data/demo_genome_newton55.npy)       -> gait_warp.txt
#   4  kernel profiles of the physics step, default and CG 16/8, then of the full evolution
#      pipeline (ch4-exp1 1-A, T = 100) and of one PPO update (ch7-line D)   -> prof_*.json, prof_*.log
#   5  PPO on Warp, Ch7 setting D, 10 seeds x 16 actors, 200 updates, Newton 5/5 and CG 16/8;
#      then 256 actors with CG 16/8                      -> ppo16.jsonl, ppo16_cg.jsonl, ppo256.jsonl
#   6  a sweep-sized evolution batch (B = 1280 = 20 trials x 64) with CG 16/8  -> evolve_cg_b1280.jsonl
#   7  re-evaluation throughput, 50 controllers x 2 conditions x 100 evaluations  -> bench_analyze.jsonl
#   8  compile times, cold and warm (JAX persistent cache), ch4-exp1 1-A and ch7-line D -> compile.jsonl
#   9  Warp's CUDA-graph modes (warp, warp_staged, warp_staged_ex) of the physics at N = 10,
#      B = 320 and 1024, CG 16/8 and Newton 5/5                           -> phys_graph.jsonl
#   bash scripts/experiments/perf_levers.sh OUT_DIR [PARTS]
# Each step has a wall-clock limit (timeout: parts 1-3 take at most 740 s, parts 4-9 at most 1910 s); its exit
# status goes to OUT_DIR/rc.txt.
set -uo pipefail
out=${1:?OUT_DIR}; parts=${2:-1 2 3 4 5 6 7 8}
mkdir -p "$out"
want() { [[ " $parts " == *" $1 "* ]]; }
step() {  # NAME SECONDS COMMAND...: run with a limit, log to NAME.log, status to rc.txt
  local name=$1 limit=$2; shift 2
  timeout "$limit" "$@" > "$out/$name.log" 2>&1
  echo "$name rc $?" >> "$out/rc.txt"
}
phys="python scripts/bench_physics.py --backends warp --robots 10 --batch 320 1024 --cpu-rollout"
evo="python scripts/bench_evolve.py ch4-exp1 --setting 1-A --generations 1 --repeats 1 --set steps=1000 --set fitness.delta.chi_reference_steps=5000"
cg16="--set physics.solver=cg --set physics.iterations=16 --set physics.ls_iterations=8"
cg24="--set physics.solver=cg --set physics.iterations=24 --set physics.ls_iterations=8"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$out/gpu.txt" 2>&1 || true
if want 1; then
  # the first call compiles Warp's kernels (about a minute cold): the time budget allows for it
  step phys_newton 170 $phys --solver newton --iterations 5 3 --ls-iterations 5 --time-budget 150 --out "$out/phys_newton.jsonl"
  step phys_cg 120 $phys --solver cg --iterations 24 16 12 --ls-iterations 8 --time-budget 100 --out "$out/phys_cg.jsonl"
fi
if want 2; then
  step evolve_cg 100 $evo $cg16 --out "$out/evolve_cg.jsonl"
  step evolve_newton 100 $evo --out "$out/evolve_newton.jsonl"
  step evolve_cg24 100 $evo $cg24 --out "$out/evolve_cg24.jsonl"
fi
if want 3; then
  step gait_warp 100 python scripts/gait_transfer.py --genome docs/data/demo_genome_newton55.npy --impl warp \
    --settings newton:5:5 cg:12:8 cg:16:8
fi
if want 4; then
  step prof_newton 50 python scripts/profile_physics.py --robots 10 --batch 320 --steps 30 --out "$out/prof_newton"
  step prof_cg 50 python scripts/profile_physics.py --robots 10 --batch 320 --steps 30 --solver cg --iterations 16 \
    --ls-iterations 8 --out "$out/prof_cg"
  step prof_full 120 python scripts/profile_physics.py --preset ch4-exp1:1-A --set steps=100 \
    --set fitness.delta.chi_reference_steps=5000 --out "$out/prof_full"
  step prof_ppo 120 python scripts/profile_physics.py --preset ch7-line:D --updates 1 --out "$out/prof_ppo"
  step prof_ppo_cg 120 python scripts/profile_physics.py --preset ch7-line:D --updates 1 $cg16 --out "$out/prof_ppo_cg"
  for p in newton cg full ppo ppo_cg; do cp "$out/prof_$p/profile.json" "$out/prof_$p.json" 2>/dev/null; rm -rf "$out/prof_$p"; done
fi
if want 5; then
  step ppo16 300 python scripts/bench_ppo.py --setting D --seeds 10 --updates 200 --repeats 1 --warmup 1 --out "$out/ppo16.jsonl"
  step ppo16_cg 300 python scripts/bench_ppo.py --setting D --seeds 10 --updates 200 --repeats 1 --warmup 1 $cg16 \
    --out "$out/ppo16_cg.jsonl"
  step ppo256 150 python scripts/bench_ppo.py --setting D --seeds 10 --updates 20 --repeats 1 --warmup 1 $cg16 \
    --set ppo.actors=256 --out "$out/ppo256.jsonl"
fi
if want 6; then
  step evolve_cg_b1280 80 $evo --trials 20 $cg16 --out "$out/evolve_cg_b1280.jsonl"
fi
if want 7; then
  step bench_analyze 80 python scripts/bench_analyze.py ch4-exp1 --setting 1-A --controllers 50 --evaluations 100 \
    --vary fitness.k2=0,1 --set steps=1000 --set fitness.delta.chi_reference_steps=5000 --out "$out/bench_analyze.jsonl"
fi
if want 8; then
  step compile 400 python scripts/bench_compile.py ch4-exp1:1-A ch7-line:D --cache "$out/xla" --out "$out/compile.jsonl"
  rm -rf "$out/xla"
fi
if want 9; then
  graph="python scripts/bench_physics.py --backends warp --robots 10 --batch 320 1024 --graph-mode warp warp_staged warp_staged_ex"
  step phys_graph_cg 70 $graph --solver cg --iterations 16 --ls-iterations 8 --time-budget 55 --out "$out/phys_graph.jsonl"
  step phys_graph_newton 70 $graph --time-budget 55 --out "$out/phys_graph.jsonl"
fi
echo done >> "$out/rc.txt"
