"""Compile-time benchmark: how long a preset's run program takes to build before its first
generation (evolve presets) or update (train presets), cold and warm.  Each measurement runs in
a fresh Python process, so nothing is reused in memory: ``cold`` with an empty JAX persistent
compilation cache, ``warm`` with the cache the cold process left (what a second
``mjxswarm evolve`` / ``train`` started with ``--compile-cache DIR`` or
``JAX_COMPILATION_CACHE_DIR`` sees).  One JSON line per preset and kind (``pipeline:
"compile"``) goes to stdout and to ``--out``:

  python scripts/bench_compile.py ch4-exp1:1-A ch3-step:C ch7-line:D --cache /tmp/xla \\
      --out docs/benchmarks.jsonl

``trace_s``: tracing and lowering to StableHLO (Python, never cached); ``xla_compile_s``: XLA's
compilation (or the cache read); ``compile_s`` their sum; ``cache_entries``: files in the cache
after the process.  The program is the one a run compiles: the last stage's chunk of
``chunk`` generations (evolve) or ``chunk`` updates of all seeds (train), at the preset's sizes
unless ``--set`` changes them.
"""

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time


def _child(spec: str, sets: list) -> dict:
  """Times the run program of ``spec`` in this process (the cache is configured already)."""
  from bench_evolve import lower_generations, stage_program
  from bench_ppo import lower_updates, ppo_program
  from mjxswarm.benchmarks import quiet_warp, scene_row, stage_row
  from mjxswarm.experiments import presets
  from mjxswarm.rl import train

  quiet_warp()
  name, _, setting = spec.partition(':')
  setting = setting or None
  if presets.get(name).kind == 'evolve':
    config, stage, prog, state, key, params = stage_program(name, setting, sets)
    t0 = time.perf_counter()
    lowered = lower_generations(prog, state, key, params, config.chunk)
    t1 = time.perf_counter()
    lowered.compile()
    t2 = time.perf_counter()
    b = config.trials * config.population * stage.evaluations
    row = stage_row(
      'compile',
      prog.env.impl,
      name,
      setting,
      stage,
      B=b,
      trials=config.trials,
      population=config.population,
      chunk=config.chunk,
    )
  else:
    config = train.apply_overrides(presets.preset(name, setting), sets)
    env, trainer, state = ppo_program(config)
    t0 = time.perf_counter()
    lowered = lower_updates(trainer, state, config.chunk)
    t1 = time.perf_counter()
    lowered.compile()
    t2 = time.perf_counter()
    task = config.task
    row = scene_row(
      'compile',
      env.env.impl,
      name,
      setting,
      task.scene,
      task.physics,
      B=config.seeds * config.ppo.actors,
      seeds=config.seeds,
      actors=config.ppo.actors,
      chunk=config.chunk,
    )
  row.update(trace_s=round(t1 - t0, 2), xla_compile_s=round(t2 - t1, 2), compile_s=round(t2 - t0, 2))
  return row


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('presets', nargs='+', metavar='PRESET[:SETTING]')
  p.add_argument('--cache', required=True, help='folder for the compilation caches (one per preset, emptied first)')
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--timeout', type=float, default=900, help='seconds per process')
  p.add_argument('--out', default='docs/benchmarks.jsonl')
  p.add_argument('--child', help=argparse.SUPPRESS)
  args = p.parse_args(argv)
  if args.child:
    from mjxswarm import runio

    runio.enable_compile_cache(args.cache)
    print(json.dumps(_child(args.child, args.set)), flush=True)
    return
  from mjxswarm.benchmarks import emit  # after argument errors, which need no JAX

  from mjxswarm.experiments import presets

  for spec in args.presets:  # unknown names and settings fail here, before any process starts
    name, _, setting = spec.partition(':')
    presets.get(name).make(setting or None)
  command = 'python ' + ' '.join(sys.argv)
  for spec in args.presets:
    cache = pathlib.Path(args.cache) / spec.replace(':', '_')
    shutil.rmtree(cache, ignore_errors=True)
    cache.mkdir(parents=True)
    for kind in ('cold', 'warm'):
      cmd = [sys.executable, os.path.abspath(__file__), spec, '--cache', str(cache), '--child', spec]
      for s in args.set:
        cmd += ['--set', s]
      t0 = time.perf_counter()
      run = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
      wall = time.perf_counter() - t0
      if run.returncode != 0:
        raise SystemExit(f'{spec} ({kind}): the process failed\n{run.stderr[-4000:]}')
      row = json.loads(run.stdout.strip().splitlines()[-1])
      row.update(
        kind=kind,
        process_s=round(wall, 1),
        cache_entries=sum(1 for _ in cache.rglob('*') if _.is_file()),
        command=command,
      )
      emit(row, args.out)


if __name__ == '__main__':
  main()
