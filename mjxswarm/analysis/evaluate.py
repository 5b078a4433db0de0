"""Re-evaluation of saved genomes on fresh placements: every (genome, placement) pair is one
scene of a single jitted, vmapped program (the stage's own rollout,
``program.make_stage(...).rollout``), the same M placements for every genome, so genomes are
compared under common random numbers.  Placements come from a seed of their own, not from the
run's generation keys, so a genome selected on its own lucky evaluation is re-tested."""

from __future__ import annotations

import dataclasses
from typing import Dict, Optional, Sequence

import jax
import jax.numpy as jp
import numpy as np

from mjxswarm.config import check_int
from mjxswarm.evo import configs, program


def evaluate_genomes(
  config: configs.EvolveConfig,
  genomes: Sequence[np.ndarray],
  evaluations: int = 4,
  seed: int = 0,
  batch: Optional[int] = None,
  stage: int = -1,
) -> Dict[str, np.ndarray]:
  """Every fitness term of each genome in each of ``evaluations`` placements of a stage
  (default: the last): ``{term: (genomes, evaluations)}``.  ``batch`` genomes go through one
  compiled call (default: all); the last call is padded to keep the compiled shape."""
  check_int('evaluate_genomes', 'evaluations', evaluations)
  if not len(genomes):
    raise ValueError('evaluate_genomes: no genomes given')
  batch = len(genomes) if batch is None else min(batch, len(genomes))
  check_int('evaluate_genomes', 'batch', batch)
  dim = config.make_controller().genome_size
  stack = np.stack([np.asarray(g, np.float32) for g in genomes])
  if stack.shape[1:] != (dim,):
    raise ValueError(f'evaluate_genomes: genomes of shape {stack.shape[1:]}; this config\'s genome is ({dim},)')
  # the population sizes the scene batch (the genomes of one call; the ES needs >= 2)
  config = dataclasses.replace(
    configs.apply_overrides(config, [f'population={max(2, batch)}', 'parents=1', f'evaluations={evaluations}']),
    trials=1,
    sweep=(),
  )
  s = stage % len(config.stages)
  fparams = config.stages[s].fitness_params
  keys = jax.random.split(jax.random.key(seed), evaluations)
  prog = program.make_stage(config, s)
  run = jax.jit(jax.vmap(lambda g: jax.vmap(lambda k: prog.rollout(g, k, fparams))(keys)))
  parts = []
  for i in range(0, len(stack), batch):
    chunk = stack[i : i + batch]
    pad = batch - len(chunk)
    out = run(jp.asarray(np.concatenate([chunk, np.repeat(chunk[-1:], pad, 0)])))
    parts.append({k: np.asarray(v)[: len(chunk)] for k, v in out.items()})
  return {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
