"""mjxswarm.sim.cpu_cholesky: on jaxlib < 0.11.2 with few CPUs a batched Cholesky is lowered
one matrix at a time (no thread-pool deadlock), with results bit for bit those of jaxlib's
batched kernel, including its NaNs for a matrix that is not positive definite."""

from __future__ import annotations

import os
import subprocess
import sys

import jax
import jax.numpy as jp
import numpy as np
import pytest

from mjxswarm.sim import cpu_cholesky, physics  # noqa: F401  (physics installs the lowering)

BATCH_OF_FACTORS = """
import sys, numpy as np, jax
from mjxswarm.sim import cpu_cholesky, physics
assert not cpu_cholesky.installed()
a = np.load(sys.argv[1])
np.save(sys.argv[2], np.asarray(jax.jit(jax.lax.linalg.cholesky)(a)))
"""


def _matrices() -> np.ndarray:
  rng = np.random.default_rng(0)
  a = rng.normal(size=(7, 6, 6)).astype(np.float32)
  a = a @ a.transpose(0, 2, 1) + 0.5 * np.eye(6, dtype=np.float32)
  a[3] = -np.eye(6, dtype=np.float32)  # not positive definite: jaxlib's kernel gives NaNs
  return a


def test_installed_where_needed():
  assert cpu_cholesky.installed() == cpu_cholesky.needed()


def test_environment_choice_is_checked(monkeypatch):
  monkeypatch.setenv(cpu_cholesky.ENV, 'loop')
  assert cpu_cholesky.needed()
  monkeypatch.setenv(cpu_cholesky.ENV, 'batched')
  assert not cpu_cholesky.needed()
  monkeypatch.setenv(cpu_cholesky.ENV, 'fast')
  with pytest.raises(ValueError, match="MJXSWARM_CPU_CHOLESKY='fast'; allowed: 'loop', 'batched'"):
    cpu_cholesky.needed()


@pytest.mark.skipif(not cpu_cholesky.installed(), reason='the per-matrix lowering is not installed here')
def test_batched_cholesky_is_factored_one_matrix_at_a_time():
  a = _matrices()
  text = jax.jit(jax.lax.linalg.cholesky).lower(a).as_text()
  calls = [line for line in text.splitlines() if 'lapack_spotrf_ffi' in line]
  assert calls and all('tensor<6x6xf32>' in c and 'tensor<7x6x6xf32>' not in c for c in calls), calls
  assert 'stablehlo.while' in text
  # a batch inside vmap (as physics.Env.step is vmapped over scenes) takes the same path
  vm = jax.jit(jax.vmap(lambda m: jax.scipy.linalg.cho_factor(m, lower=True)[0])).lower(a).as_text()
  assert 'tensor<7x6x6xf32>' not in ''.join(l for l in vm.splitlines() if 'lapack_spotrf_ffi' in l)


@pytest.mark.skipif(not cpu_cholesky.installed(), reason='the per-matrix lowering is not installed here')
def test_per_matrix_factors_equal_the_batched_kernel_bit_for_bit(tmp_path):
  a = _matrices()
  np.save(tmp_path / 'a.npy', a)
  env = dict(os.environ, **{cpu_cholesky.ENV: 'batched', 'JAX_PLATFORMS': 'cpu'})
  subprocess.run(
    [sys.executable, '-c', BATCH_OF_FACTORS, str(tmp_path / 'a.npy'), str(tmp_path / 'l.npy')],
    check=True, env=env, timeout=300,
  )
  batched = np.load(tmp_path / 'l.npy')
  ours = np.asarray(jax.jit(jax.lax.linalg.cholesky)(jp.asarray(a)))
  low = np.tril(np.ones((6, 6), bool))
  assert np.isnan(batched[3][low]).all() and np.isnan(ours[3][low]).all()
  np.testing.assert_array_equal(ours, batched)  # NaNs compare equal here
  ok = np.arange(len(a)) != 3
  np.testing.assert_allclose(ours[ok] @ ours[ok].transpose(0, 2, 1), a[ok], rtol=1e-4, atol=1e-4)
