"""Re-evaluation benchmark (``pipeline: "analyze"``): C controllers × conditions × K placements
of a preset's last stage through :class:`mjxswarm.analysis.evaluate.Reevaluator`, the engine
of ``mjxswarm analyze evaluate``.  The controllers are the preset's hand-set tripod genome
(``seeding.tripod_genome``) and C - 1 perturbations of it; the conditions are the product of
``--vary`` items.  One JSON line (stdout and ``--out``) with the compile time, the seconds per
condition, and control steps per second = C · K · N · T / seconds.

  python scripts/bench_analyze.py ch4-exp1 --setting 1-A --controllers 50 --evaluations 100 \\
      --vary fitness.k2=0,0.5,1 --set steps=1000 --out docs/benchmarks.jsonl
"""

import argparse
import time

import numpy as np

from mjxswarm.analysis import evaluate
from mjxswarm.benchmarks import emit, peak_bytes, quiet_warp, stage_row
from mjxswarm.evo import configs, seeding
from mjxswarm.experiments import presets
from mjxswarm.sim import physics


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('preset', choices=sorted(n for n, e in presets.EXPERIMENTS.items() if e.kind == 'evolve'))
  p.add_argument('--setting', default=None)
  p.add_argument('--controllers', type=int, default=50)
  p.add_argument('--evaluations', type=int, default=100)
  p.add_argument('--batch', type=int, default=None, help='controllers per compiled call (default: all)')
  p.add_argument('--vary', action='append', default=[], metavar='KEY=V1,V2,...')
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--out', default='docs/benchmarks.jsonl')
  args = p.parse_args(argv)
  quiet_warp()
  config = configs.apply_overrides(presets.preset(args.preset, args.setting, seeded=False), args.set)
  g = np.asarray(seeding.tripod_genome(config), np.float32).reshape(-1)
  rng = np.random.default_rng(0)
  genomes = np.stack(
    [g] + [g + 0.02 * rng.standard_normal(g.shape).astype(np.float32) for _ in range(args.controllers - 1)]
  )
  labels = [f'c{i}' for i in range(args.controllers)]
  conds = evaluate.conditions(args.vary)
  ev = evaluate.Reevaluator(args.evaluations, seed=0, batch=args.batch)
  t0 = time.perf_counter()
  tables = [ev(config, labels, genomes, c) for c in conds]
  wall = time.perf_counter() - t0
  stage = config.stages[-1]
  n, t = stage.scene.robots, stage.steps
  if len(conds) == 1:  # time a second, compiled pass of the one condition
    ev(config, labels, genomes, conds[0])
  per_condition = float(np.median([x.run_s for x in ev.timings if not x.compiled]))
  steps = args.controllers * args.evaluations * n * t
  flagged = float(np.mean([np.mean(x['physics_ok'] < 1) for x in tables]))
  row = stage_row(
    'analyze',
    stage.physics.impl or physics.default_impl(),
    args.preset,
    args.setting,
    stage,
    controllers=args.controllers,
    conditions=len(conds),
    evaluations=args.evaluations,
    B=(args.batch or args.controllers) * args.evaluations,
    compiled_programs=sum(x.compiled for x in ev.timings),
    compile_s=round(ev.timings[0].compile_s, 2),
    condition_s=round(per_condition, 3),
    wall_s=round(wall, 2),
    flagged_fraction=flagged,
    peak_gpu_bytes=peak_bytes(),
    control_steps_per_s=steps / per_condition,
  )
  emit(row, args.out)


if __name__ == '__main__':
  main()
