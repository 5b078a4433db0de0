"""Full-pipeline benchmark (physics + sensors + controller + fitness): generations of a
preset's evolution, timed after compilation.  One JSON line per configuration
(``pipeline: "full"``) goes to stdout and to ``--out``.

  python scripts/bench_evolve.py ch4-exp1 --setting 1-B --trials 5 --set steps=500 \
      --generations 2 --out docs/benchmarks.jsonl

B = trials × λ × M scenes of N robots; control-steps/s = B · N · T · generations / seconds.
"""

import argparse
import time

import jax
import jax.numpy as jp

from mjxswarm.benchmarks import emit, quiet_warp, stage_row

from mjxswarm.evo import configs, program
from mjxswarm.experiments import presets, recipes


def bench_config(preset: str, setting, sets, trials=None) -> configs.EvolveConfig:
  """The config a run of ``preset`` builds, ``trials`` and ``sets`` overriding it as
  ``mjxswarm evolve --trials --set`` do (trials per setting of a settings list)."""
  return recipes.Recipe('evolve', preset, setting, overrides=tuple(sets), trials=trials, seeded=False).config()


def stage_program(preset: str, setting, sets, trials=None) -> tuple:
  """(config, stage, prog, state, key, params) of a preset's last stage as a run builds it
  (:func:`bench_config`), its initial state computed."""
  config = bench_config(preset, setting, sets, trials)
  prog = program.make_stage(config, len(config.stages) - 1)
  params = configs.default_params(config)
  key = jax.random.key(0)
  return config, config.stages[-1], prog, jax.jit(prog.init)(key, params), key, params


def lower_generations(prog, state, key, params, generations: int):
  """The lowered chunk program of ``generations`` generations from generation 0 (what
  ``Evolver`` compiles); call its compiled form with ``(state, jp.int32(0), key, params)``."""
  return jax.jit(prog.run, static_argnums=2).lower(state, jp.int32(0), generations, key, params)


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('preset', choices=sorted(n for n, e in presets.EXPERIMENTS.items() if e.kind == 'evolve'))
  p.add_argument('--setting', default=None)
  p.add_argument('--trials', type=int, default=5)
  p.add_argument('--generations', type=int, default=2, help='generations per timed run')
  p.add_argument('--repeats', type=int, default=2)
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--out', default='docs/benchmarks.jsonl')
  args = p.parse_args(argv)
  quiet_warp()
  config, stage, prog, state, key, params = stage_program(args.preset, args.setting, args.set, args.trials)
  t0 = time.perf_counter()
  compiled = lower_generations(prog, state, key, params, args.generations).compile()
  xla_s = time.perf_counter() - t0
  out = compiled(state, jp.int32(0), key, params)
  jax.block_until_ready(out)
  first_s = time.perf_counter() - t0
  times = []
  for _ in range(args.repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(compiled(state, jp.int32(0), key, params))
    times.append(time.perf_counter() - t0)
  sec = min(times)
  n, b = stage.scene.robots, config.trials * config.population * stage.evaluations
  steps = b * n * stage.steps * args.generations
  row = stage_row(
    'full',
    prog.env.impl,
    args.preset,
    args.setting,
    stage,
    B=b,
    trials=config.trials,
    population=config.population,
    generations=args.generations,
    layout=stage.sensors.layout,
    controller=config.controller,
    genome_size=prog.controller.genome_size,
    xla_compile_s=round(xla_s, 2),
    compile_s=round(first_s - sec, 2),
    generation_s=sec / args.generations,
    control_steps_per_s=steps / sec,
    robot_steps_per_s=steps * stage.physics.substeps / sec,
  )
  emit(row, args.out)


if __name__ == '__main__':
  main()
