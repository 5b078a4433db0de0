"""``mjxswarm demo``: the ``demo`` preset evolved end to end in minutes on a CPU, with pictures.

Nothing here is a second engine.  The preset (:func:`mjxswarm.experiments.presets.demo`) is
an :class:`~mjxswarm.evo.configs.EvolveConfig` like every thesis experiment: one robot on the
flat field, the open-loop sine-gait controller (``controllers.make_sine``: a frequency and
per-joint amplitude, phase and offset, 37 raw numbers), the distance fitness
(``fitness.distance_fitness``: metres walked along +x in 5 s), the self-adaptive (μ,λ)-ES of
``strategies`` (λ = 16, μ = 4, 50 generations), run by ``evolve.evolve`` (progress bar,
metrics.csv, checkpoints, ``--resume``, best genomes, fitness.png, summary.json).  This
module maps the demo's flags onto the preset, then replays the best genome for a gait strip
(``gait.png``) and prints one summary line.

    mjxswarm demo                       # runs/demo: about 3 minutes on a laptop CPU
    mjxswarm demo --generations 10 --population 8 --parents 2 --steps 60 --out /tmp/demo
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Any, Optional, Sequence

import jax
import numpy as np
from jax.typing import ArrayLike

from mjxswarm import cliargs, runio
from mjxswarm.evo import configs, controllers, evolve, program
from mjxswarm.experiments import presets, recipes
from mjxswarm.sim import physics

FLAGS = ('generations', 'population', 'parents', 'steps', 'seed')
"""Demo flags that map onto ``--set`` keys of the preset."""


def make_recipe(
  generations: Optional[int] = None,
  population: Optional[int] = None,
  parents: Optional[int] = None,
  steps: Optional[int] = None,
  seed: Optional[int] = None,
  impl: Optional[str] = None,
  overrides: Sequence[str] = (),
) -> recipes.Recipe:
  """The recipe of the demo preset with these values (None keeps the preset's) and ``--set``
  overrides (:func:`make_config` builds and validates it)."""
  given = dict(generations=generations, population=population, parents=parents, steps=steps, seed=seed)
  items = [f'{k}={v}' for k, v in given.items() if v is not None]
  if impl is not None:
    items.append(f'physics.impl={impl}')
  for k, v in given.items():
    if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
      raise ValueError(f'demo {k}={v!r}; must be an int')
  if seed is not None and seed < 0:
    raise ValueError(f'EvolveConfig.seed={seed!r}; must be an int >= 0')
  return recipes.Recipe('evolve', 'demo', overrides=tuple(items) + tuple(overrides))


def make_config(**kwargs: Any) -> configs.EvolveConfig:
  """The config of :func:`make_recipe` (same keywords): the demo preset with these values and
  ``--set`` overrides, validated (``ValueError`` naming the field) before anything compiles."""
  return make_recipe(**kwargs).config()


def tripod_genome(
  config: Optional[configs.EvolveConfig] = None,
  gait: controllers.OscillatorConfig = controllers.OscillatorConfig(swing=0.55, ramp_steps=0),
) -> np.ndarray:
  """The hand-set alternating tripod of ``gait`` as a genome of the demo's sine controller
  (a reference, not evolved; ``lift_lead=-0.25`` walks it backwards)."""
  ctrl = (config or presets.demo()).make_controller()
  return controllers.sine_genome(ctrl.config, controllers.tripod_sine(ctrl.config, gait))


def walk(replay: program.Replay, genome: ArrayLike, seed: int = 0) -> dict:
  """Replays ``genome`` once: the fitness terms (``forward``, ``lateral`` m) plus ``qpos``
  (T+1, nq), ``leds``, ``flags`` and ``torso_z`` (min, max) of robot 0."""
  qpos, leds, terms, flags = replay(genome, jax.random.key(seed))
  z = qpos[:, replay.env.scene.index.root_qpos[0] + 2]
  return dict(terms=terms, qpos=qpos, leds=leds, flags=flags, torso_z=(float(z.min()), float(z.max())))


def gait_strip(config: configs.EvolveConfig, genome: ArrayLike, path: pathlib.Path, every: int = 15) -> dict:
  """Renders a replay of ``genome`` as a strip (a side view tracking robot 0, a frame every
  ``every`` control steps) to ``path``; returns :func:`walk`'s numbers."""
  from mjxswarm.sim import render  # pylint: disable=import-outside-toplevel

  replay = program.Replay(config)
  out = walk(replay, genome)
  render.trajectory_strip(
    replay.env,
    out['qpos'],
    out['leds'],
    path,
    every=every,
    camera='track:0',
    azimuth=90.0,
    elevation=-10.0,
    distance=1.6,
  )
  return out


def summary_line(config: configs.EvolveConfig, result: evolve.EvolveResult) -> str:
  best = result.metrics[-1]['strategy']['best_so_far'][:, 0]
  seconds = config.stages[0].steps * physics.CONTROL_DT
  return (
    f'best distance in {seconds:.1f} s: {best[0]:.2f} m (generation 1) -> {best[-1]:.2f} m '
    f'(generation {len(best)}); {result.wall_s:.0f} s in all, {result.generation_s:.2f} s/generation'
  )


# ---------------------------------------------------------------------------- CLI
def parser() -> argparse.ArgumentParser:
  base = presets.demo()
  stage = base.stages[0]
  p = cliargs.argument_parser(
    prog='mjxswarm demo',
    description='Evolve an open-loop sine gait so that one hexapod walks along +x on the flat '
    'field: the `demo` preset through the evolution engine (same as `mjxswarm evolve '
    'demo`), then a gait strip of the best genome.',
  )
  p.add_argument('--generations', type=int, default=None, help=f'generations (default {stage.generations})')
  p.add_argument('--population', type=int, default=None, help=f'offspring per generation λ (default {base.population})')
  p.add_argument('--parents', type=int, default=None, help=f'parents μ < λ (default {base.parents})')
  p.add_argument(
    '--steps', type=int, default=None, help=f'30 Hz control steps per evaluation (default {stage.steps} = 5 s)'
  )
  p.add_argument('--seed', type=int, default=None, help=f'PRNG seed (default {base.seed})')
  p.add_argument(
    '--set',
    action='append',
    default=[],
    metavar='KEY=VALUE',
    help='any other override, as for `mjxswarm evolve` (e.g. es.sigma_init=0.5)',
  )
  p.add_argument('--out', default='runs/demo', help='run directory (default %(default)s)')
  p.add_argument('--resume', action='store_true', help='continue the run in --out')
  p.add_argument(
    '--impl',
    choices=('auto', 'jax', 'warp'),
    default='auto',
    help='physics backend; auto: warp on a GPU if warp-lang is installed, else jax',
  )
  p.add_argument('--no-strip', action='store_true', help='no gait strip (needs no OpenGL)')
  p.add_argument('--quiet', action='store_true', help='no progress bar')
  return p


def main(argv: Optional[Sequence[str]] = None) -> int:
  """``mjxswarm demo [flags]``: evolve, save, draw the gait, print a summary; returns 0."""
  p = parser()
  args = p.parse_args(argv)
  impl = None if args.impl == 'auto' else args.impl
  if impl == 'warp' and not physics.warp_available():
    p.error("argument --impl: 'warp' needs warp-lang: pip install 'mjxswarm[warp]'")
  try:
    recipe = make_recipe(*(getattr(args, k) for k in FLAGS), impl=impl, overrides=args.set)
    config = recipe.config()
  except ValueError as e:
    p.error(str(e))
  try:
    out = runio.check_run_dir(args.out, args.resume)
  except ValueError as e:
    p.error(str(e))
  try:
    recipe.save(out, args.resume)
  except ValueError as e:
    p.error(str(e))
  result = evolve.evolve(config, out, resume=args.resume, progress=not args.quiet)
  print(summary_line(config, result))
  genome = np.load(out / 'best_genomes.npy')[0]
  np.save(out / 'best_genome.npy', genome)
  paths = [out / 'metrics.csv', out / 'fitness.png', out / 'best_genome.npy']
  if not args.no_strip:
    try:
      walked = gait_strip(config, genome, out / 'gait.png')
    except Exception as e:  # pylint: disable=broad-except  (rendering needs OpenGL)
      print(
        f'gait strip not drawn: {type(e).__name__}: {e}; the run in {out} is complete (--no-strip skips the strip)',
        file=sys.stderr,
      )
      return 1
    paths.append(out / 'gait.png')
    print(
      f"replay of the best genome: {walked['terms']['forward']:.2f} m along +x, torso height "
      f"{walked['torso_z'][0]:.3f}..{walked['torso_z'][1]:.3f} m, physics flags {walked['flags']}"
    )
    summary = json.loads((out / 'summary.json').read_text())
    summary['replay'] = dict(
      forward_m=walked['terms']['forward'],
      lateral_m=walked['terms']['lateral'],
      torso_z=list(walked['torso_z']),
      flags=walked['flags'],
    )
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
  print('outputs: ' + ', '.join(str(x) for x in paths))
  return 0


if __name__ == '__main__':
  sys.exit(main())
