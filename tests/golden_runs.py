"""Fixed-seed tiny runs of the thesis presets, recorded as golden files (tests/test_golden.py).

Each run is a registered preset with CLI-style ``--set`` overrides that shrink it to a few
seconds on the CPU; the golden file keeps its metrics and its final genomes / parameters.
A change of the library that alters any number of these runs fails the test; re-record only
for an intended change of behaviour, and say so in the commit:

    python tests/golden_runs.py            # writes tests/golden/*.npz
"""
from __future__ import annotations

import pathlib

import jax
import numpy as np

HERE = pathlib.Path(__file__).parent / 'golden'

EVOLVE_RUNS = {
    'ch4-exp0': ('0-C', ['steps=12', 'generations=2', 'population=6', 'parents=2', 'trials=1',
                         'chunk=2']),
    'ch4-exp1': ('1-A', ['steps=10', 'generations=1', 'stage1.robots=2', 'population=4',
                         'parents=2', 'trials=1', 'chunk=1']),
}
TRAIN_RUNS = {
    'ch7-line': ('D', ['seeds=1', 'chunk=1', 'episode_steps=6', 'robots=2', 'ppo.horizon=4',
                       'ppo.actors=2', 'ppo.total_steps=16', 'ppo.epochs=1', 'ppo.minibatch_size=8']),
}


def _flat(prefix: str, tree) -> dict:
  leaves = jax.tree_util.tree_flatten_with_path(tree)[0]
  out = {}
  for path, leaf in leaves:
    arr = np.asarray(leaf)
    if arr.dtype.kind in 'biuf':  # PRNG keys and other opaque leaves are not compared
      out[prefix + jax.tree_util.keystr(path)] = arr
  return out


def evolve_run(name: str) -> dict:
  from mjxswarm.evo import evolve
  from mjxswarm.evo import configs
  from mjxswarm.experiments import presets
  setting, items = EVOLVE_RUNS[name]
  config = configs.apply_overrides(presets.preset(name, setting), items)
  result = evolve.evolve(config, None, progress=False)
  out = {}
  for k, (state, metrics) in enumerate(zip(result.states, result.metrics)):
    out.update(_flat(f'stage{k}/state', state))
    out.update(_flat(f'stage{k}/metrics', metrics))
  return out


def train_run(name: str) -> dict:
  from mjxswarm.rl import train
  from mjxswarm.experiments import ch7
  setting, items = TRAIN_RUNS[name]
  config = train.apply_overrides(ch7.ch7_line(setting), items)
  state, metrics = train.train(config, None, progress=False)
  return {**_flat('net', state.net), **_flat('obs_stats', state.obs_stats), **_flat('metrics', metrics)}


def run(name: str) -> dict:
  return evolve_run(name) if name in EVOLVE_RUNS else train_run(name)


def main(names=()):
  # jax_disable_most_optimizations as in tests/conftest.py, with XLA:CPU's default emitters
  # (conftest keeps the classic-emitter flag off when golden tests are selected)
  jax.config.update('jax_disable_most_optimizations', True)
  for name in names or [*EVOLVE_RUNS, *TRAIN_RUNS]:
    arrays = run(name)
    np.savez_compressed(HERE / f'{name}.npz', **arrays)
    print(name, len(arrays), 'arrays')


if __name__ == '__main__':
  import sys
  main(sys.argv[1:])
