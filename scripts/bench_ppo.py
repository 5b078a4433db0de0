"""PPO benchmark: whole PPO updates of a ch7-line setting — the swarm env (Warp or
JAX physics, the ch7 sensors, the Ch7 reward), the policy and value MLPs, GAE and the epochs
of minibatch steps — timed after compilation, for each number of vmapped seeds.  One JSON
line per configuration (``pipeline: "ppo"``) goes to stdout and to ``--out``.

  python scripts/bench_ppo.py --setting D --seeds 1 10 --updates 4 --out docs/benchmarks.jsonl

env-steps are scene steps of one actor (``horizon × actors`` per update and seed, as Table B.2
counts its 1.6e7); robot-control-steps multiply them by the robots per scene.
``--setting A,B,C,D`` benches several reward settings side by side in one program
(``TrainConfig.settings``: ``--seeds`` trainings each, ``trainings`` in the line), against
``--setting D`` in the same call for the rate of one setting's program.
``--warmup K`` runs a K-update program first, so that every run of the timed program counts: one
run of 200 updates then measures 200 updates, with no untimed 200-update run before it.
``wall_s_for_1.6e7_steps`` is extrapolated from the measured per-seed rate (each seed of a
vmapped program runs its own 1.6e7 steps, so it is also the wall time of that whole program).
"""

import argparse
import dataclasses
import time

import jax

from mjxswarm.benchmarks import emit, quiet_warp, scene_row

from mjxswarm.rl import train  # pylint: disable=wrong-import-position
from mjxswarm.experiments import ch7  # pylint: disable=wrong-import-position


def ppo_program(config) -> tuple:
  """(swarm env, trainer, initial state of every training) of a train config, as
  ``train.train`` builds them (with several settings, each training's reward params in its
  state)."""
  env, trainer, cache = train.Programs(config).task(config.task)
  return env, trainer, cache['init'](jax.random.split(jax.random.key(0), config.trainings))


def lower_updates(trainer, state, updates: int):
  """The lowered program of ``updates`` PPO updates of every seed (what ``train.train``
  compiles per chunk); call its compiled form with ``(state)``."""
  return jax.jit(jax.vmap(lambda s: trainer.run(s, updates))).lower(state)


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--setting', default='D', help='a ch7-line setting, or a comma list of A-D (one program)')
  p.add_argument('--seeds', type=int, nargs='+', default=[1, 10])
  p.add_argument('--updates', type=int, default=4, help='updates per timed run')
  p.add_argument('--repeats', type=int, default=2)
  p.add_argument(
    '--warmup',
    type=int,
    default=0,
    help='first run a program of this many updates (loads Warp kernels and device state), then time '
    'every run of the --updates program, its first included; 0: the --updates program runs once untimed',
  )
  p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
  p.add_argument('--out', default='docs/benchmarks.jsonl')
  args = p.parse_args(argv)
  quiet_warp()
  base = train.apply_overrides(ch7.ch7_line(args.setting), args.set)
  for seeds in args.seeds:
    config = dataclasses.replace(base, seeds=seeds)
    env, trainer, state = ppo_program(config)
    warmup_s = None
    if args.warmup:
      t0 = time.perf_counter()
      state, _ = lower_updates(trainer, state, args.warmup).compile()(state)
      jax.block_until_ready(state)
      warmup_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    compiled = lower_updates(trainer, state, args.updates).compile()
    xla_s = time.perf_counter() - t0
    if not args.warmup:
      state, metrics = compiled(state)
      jax.block_until_ready(state)
    first_s = time.perf_counter() - t0
    times = []
    for _ in range(args.repeats):
      t0 = time.perf_counter()
      state, metrics = compiled(state)
      jax.block_until_ready(state)
      times.append(time.perf_counter() - t0)
    sec = min(times)
    pc = config.ppo
    per_seed = pc.horizon * pc.actors * args.updates / sec
    n = config.trainings  # seeds x settings
    flagged = float(jax.numpy.mean(metrics['info']['flagged'])) if 'flagged' in metrics['info'] else None
    task = config.task
    row = scene_row(
      'ppo',
      env.env.impl,
      'ch7-line',
      config.setting_label,
      task.scene,
      task.physics,
      seeds=seeds,
      **({'trainings': n} if config.settings else {}),
      actors=pc.actors,
      B=n * pc.actors,
      horizon=pc.horizon,
      epochs=pc.epochs,
      minibatch_size=pc.minibatch_size,
      agent_sampling=pc.agent_sampling,
      reset_pool=pc.reset_pool,
      updates=args.updates,
      repeats=args.repeats,
      warmup_updates=args.warmup,
      warmup_s=None if warmup_s is None else round(warmup_s, 2),
      xla_compile_s=round(xla_s, 2),
      compile_s=round(xla_s if args.warmup else first_s - sec, 2),
      update_s=sec / args.updates,
      env_steps_per_s_per_seed=per_seed,
      env_steps_per_s=per_seed * n,
      robot_control_steps_per_s=per_seed * n * task.scene.robots,
      **{'wall_s_for_1.6e7_steps': 1.6e7 / per_seed, 'wall_s_for_1.6e7_steps_kind': 'extrapolated'},
      flagged_fraction=flagged,
    )
    emit(row, args.out)


if __name__ == '__main__':
  main()
