"""Evolution strategies of the thesis behind one interface: the GA and the (μ,λ)-ES.

* **GA** (Ch3 §3.2.2, Eq 3.1, Table 3.1): mutation only, θ^n ← θ^{n-1} + σ ε, parents by
  tournament selection, elitism.  Population 50, tournament size 2, elite 1, σ = 0.02.
* **(μ,λ)-ES** (Ch4 §4.2.2, Algorithm 2, Table 4.1; Ch5 Table 5.1; Ch6 §6.1): every
  individual carries its own step-size vector σ ∈ R^n, self-adapted by the log-normal rule
  σ' = e^{τ' N(0,1)} σ ⊙ e^{τ N_n(0,I)} with τ = c/√(2√n), τ' = c'/√(2n), σ clipped to
  [σ_min, σ_max].  The parents die every generation (comma selection).

Both are a :class:`Strategy` of three pure functions::

    state = strategy.init(key, params, mean)                     # mean: (dim,)
    genomes, state = strategy.ask(key, state, params)            # (pop, dim)
    state, metrics = strategy.tell(key, genomes, fitness, state, params)   # fitness: (pop,)

Higher fitness is better.  A non-finite fitness (NaN, +inf or -inf: a diverged rollout) ranks
below every finite one, is never a parent or an elite and never becomes the best-so-far
genome.  The state always holds the population that the next ``ask`` hands out:
``init`` samples the first one (Algorithm 2 lines 8-11) and ``tell`` breeds the next one
from the evaluated one, so ``ask`` draws nothing (its key only keeps the shared signature).
Static shapes live in :class:`GAConfig` / :class:`ESConfig`; the numbers a sweep varies live
in the :class:`GAParams` / :class:`ESParams` pytrees, so ``jax.vmap`` over a stacked params
pytree sweeps them (e.g. σ_max) in one program.  Everything is jittable, vmappable and runs
inside ``lax.scan``.

A later stage of an incremental run continues from the previous stage's state;
:func:`forget_best` clears the best-so-far record when the fitness function changes.
Termination (G_max = 1000 in Tables 3.1, 4.1, 5.1: :data:`GENERATIONS`) belongs to the
caller's loop.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, NamedTuple, TypeVar, Union

import jax
import jax.numpy as jp
import numpy as np
from flax import struct

from mjxswarm.config import check_int, check_leaf, is_number
from mjxswarm.measures.stats import finite_stats

GENERATIONS = 1000
"""G_max of Tables 3.1, 4.1 and 5.1 (the caller's loop length)."""


class Strategy(NamedTuple):
  """One optimiser as pure functions (shapes: ``pop`` = population / λ, ``dim`` = n).

  Attributes:
    init: ``(key, params, mean (dim,)) -> State``, the first population sampled around mean.
    ask: ``(key, state, params) -> (genomes (pop, dim), state)``.
    tell: ``(key, genomes (pop, dim), fitness (pop,), state, params) -> (state, metrics)``;
      metrics is a dict of scalars (see :func:`fitness_metrics`).
    config: the static config the functions were built from.
    params: the thesis's default Params for that config.
  """

  init: Callable
  ask: Callable
  tell: Callable
  config: Any
  params: Any


# ---------------------------------------------------------------------------- configs
@dataclasses.dataclass(frozen=True)
class GAConfig:
  """Shapes of the GA (Table 3.1).

  Attributes:
    dim: genome length n (>= 1).
    population: individuals per generation (>= 1).
    tournament: tournament size, 1 <= tournament <= population (1 means random parents).
    elite: best individuals copied unchanged into the next generation, 0 <= elite < population.
  """

  dim: int
  population: int = 50
  tournament: int = 2
  elite: int = 1

  def __post_init__(self):
    check_int('GAConfig', 'dim', self.dim, 1)
    check_int('GAConfig', 'population', self.population, 1)
    check_int('GAConfig', 'tournament', self.tournament, 1)
    check_int('GAConfig', 'elite', self.elite, 0)
    if self.tournament > self.population:
      raise ValueError(f'GAConfig.tournament={self.tournament}; must be <= population={self.population}')
    if self.elite >= self.population:
      raise ValueError(
        f'GAConfig.elite={self.elite}; must be < population={self.population} (at least one offspring per generation)'
      )


@dataclasses.dataclass(frozen=True)
class ESConfig:
  """Shapes of the (μ,λ)-ES (Table 4.1, Table 5.1).

  Attributes:
    dim: genome length n (>= 1); τ and τ' depend on it.
    mu: parents μ, 1 <= μ < λ (comma selection needs λ > μ to select at all).
    lam: offspring λ per generation.
  """

  dim: int
  mu: int = 20
  lam: int = 64

  def __post_init__(self):
    check_int('ESConfig', 'dim', self.dim, 1)
    check_int('ESConfig', 'mu', self.mu, 1)
    check_int('ESConfig', 'lam', self.lam, 2)
    if self.mu >= self.lam:
      raise ValueError(f'ESConfig.mu={self.mu}; a (μ,λ)-ES needs mu < lam={self.lam}')


@struct.dataclass
class GAParams:
  """GA numbers a sweep may vary (a pytree).

  Attributes:
    sigma: σ of Eq 3.1, the scalar mutation scale (Table 3.1: 0.02).
    init_scale: the first population is mean + init_scale · σ · ε (ours: 1, i.e. one
      mutation away from the mean; 0 starts every individual at the mean).
  """

  sigma: Union[float, jax.Array] = 0.02
  init_scale: Union[float, jax.Array] = 1.0

  def __post_init__(self):
    _check_fields('GAParams', self)


@struct.dataclass
class ESParams:
  """(μ,λ)-ES numbers a sweep may vary (a pytree; Table 4.1 defaults).

  Attributes:
    c, c_prime: the proportionality constants (c, c') of τ = c/√(2√n), τ' = c'/√(2n).
    sigma_init: initial step size of every weight (Table 4.1: 0.005).
    sigma_init_spread: initial σ per weight and individual ~ U(sigma_init ± spread);
      Ch5 Table 5.1's U(0.004, 0.006) is sigma_init 0.005, spread 0.001.  0: all equal.
    sigma_min, sigma_max: σ is clipped to [σ_min, σ_max] after every self-adaptation step
      (Table 4.1: [0.0005, 0.15]; the initial σ is clipped too, ours).
    init_scale: the first population is θ^(i) = mean + init_scale · σ^(i) ⊙ N_n(0, I)
      (ours: Algorithm 2 lines 8-11 do not say how θ^(i) starts; 0 starts all at the mean).
  """

  c: Union[float, jax.Array] = 0.5
  c_prime: Union[float, jax.Array] = 2.5
  sigma_init: Union[float, jax.Array] = 0.005
  sigma_init_spread: Union[float, jax.Array] = 0.0
  sigma_min: Union[float, jax.Array] = 0.0005
  sigma_max: Union[float, jax.Array] = 0.15
  init_scale: Union[float, jax.Array] = 1.0

  def __post_init__(self):
    _check_fields('ESParams', self)
    if all(is_number(v) for v in (self.sigma_init, self.sigma_init_spread, self.sigma_min, self.sigma_max)):
      _check_sigma_order('ESParams', self)


_POSITIVE = ('sigma_init', 'sigma_min', 'sigma_max')
"""Strategy fields that must be > 0; every other field of ESParams/GAParams must be >= 0."""


def _check_fields(owner: str, params: Union['ESParams', 'GAParams'], as_array: bool = False) -> None:
  """:func:`check_leaf` on every field of ``params`` (finite, >= 0, > 0 for :data:`_POSITIVE`);
  ``as_array``: each value as a numpy array first, so per-trial jax arrays are checked too."""
  for field in dataclasses.fields(params):
    value = getattr(params, field.name)
    check_leaf(owner, field.name, np.asarray(value) if as_array else value, 0.0, low_open=field.name in _POSITIVE)


def _check_sigma_order(owner: str, params: 'ESParams') -> None:
  """σ_min <= σ_init <= σ_max and spread < σ_init, on numbers or per-trial arrays."""
  lo, init, hi = (np.asarray(v) for v in (params.sigma_min, params.sigma_init, params.sigma_max))
  if (lo > hi).any():
    raise ValueError(
      f'{owner}.sigma_min={params.sigma_min!r} > sigma_max={params.sigma_max!r}; σ is clipped to [sigma_min, sigma_max]'
    )
  if ((init < lo) | (init > hi)).any():
    raise ValueError(
      f'{owner}.sigma_init={params.sigma_init!r}; must lie in [sigma_min, sigma_max] = '
      f'[{params.sigma_min!r}, {params.sigma_max!r}] (the initial σ would be clipped)'
    )
  if (np.asarray(params.sigma_init_spread) >= init).any():
    raise ValueError(
      f'{owner}.sigma_init_spread={params.sigma_init_spread!r}; must be < '
      f'sigma_init={params.sigma_init!r} (σ0 ~ U(sigma_init ± spread) must stay > 0)'
    )


def check_params(params: Union[ESParams, 'GAParams'], owner: str = 'strategy_params') -> None:
  """Refuses strategy numbers that would run to nonsense (NaN, negative or inverted step
  sizes), naming the field: ES 0 < σ_min <= σ_init <= σ_max, 0 <= spread < σ_init, c, c'
  and init_scale >= 0; GA σ and init_scale >= 0.  Works on floats and on per-trial arrays
  (the params' own construction checks numbers only; see ``config.check_leaf``)."""
  if not isinstance(params, (ESParams, GAParams)):
    raise ValueError(f'{owner} is {type(params).__name__}; allowed: ESParams, GAParams')
  _check_fields(owner, params, as_array=True)
  if isinstance(params, ESParams):
    _check_sigma_order(owner, params)


def tau(params: ESParams, dim: int) -> jax.Array:
  """τ = c / √(2√n), the per-weight learning rate (Algorithm 2 line 6)."""
  return params.c / math.sqrt(2.0 * math.sqrt(dim))


def tau_prime(params: ESParams, dim: int) -> jax.Array:
  """τ' = c' / √(2n), the per-individual (global) learning rate (Algorithm 2 line 6)."""
  return params.c_prime / math.sqrt(2.0 * dim)


# ---------------------------------------------------------------------------- presets
def ga_config_ch3(dim: int) -> GAConfig:
  """Table 3.1: population 50, tournament 2, elite 1 (pair with ``GAParams()``, σ = 0.02)."""
  return GAConfig(dim=dim, population=50, tournament=2, elite=1)


def es_config_ch4(dim: int) -> ESConfig:
  """Table 4.1: (μ, λ) = (20, 64) (pair with ``es_params_ch4()``)."""
  return ESConfig(dim=dim, mu=20, lam=64)


def es_config_ch5(dim: int) -> ESConfig:
  """Ch5 and Ch6: (μ, λ) = (64, 192).  Table 5.1 prints μ = 192, λ = 64, swapped: the text
  (Ch5 §5.2.1 "λ = 192", Ch6 §6.1 "μ and λ ... 64 and 192") and μ < λ say otherwise."""
  return ESConfig(dim=dim, mu=64, lam=192)


def es_params_ch4() -> ESParams:
  """Table 4.1: σ_init 0.005, σ ∈ [0.0005, 0.15], (c, c') = (0.5, 2.5)."""
  return ESParams()


def es_params_ch5() -> ESParams:
  """Table 5.1: as Ch4, but the initial σ ~ U(0.004, 0.006)."""
  return ESParams(sigma_init=0.005, sigma_init_spread=0.001)


# ---------------------------------------------------------------------------- shared
def sanitize(fitness: jax.Array) -> jax.Array:
  """Non-finite fitness (NaN, ±inf) -> -inf, so it ranks below every finite value."""
  return jp.where(jp.isfinite(fitness), fitness, -jp.inf)


def fitness_metrics(fitness: jax.Array) -> dict:
  """Scalars over the finite values of ``fitness`` (pop,): ``best``, ``mean``, ``std``
  (population std), ``min`` (all NaN when none is finite) and ``nonfinite`` (a count)."""
  s = finite_stats(fitness)
  none = s['n'] == 0
  nan = jp.asarray(jp.nan, s['mean'].dtype)
  return dict(
    best=jp.where(none, nan, s['max']),
    mean=jp.where(none, nan, s['mean']),
    std=jp.where(none, nan, s['std']),
    min=jp.where(none, nan, s['min']),
    nonfinite=fitness.size - s['n'],
  )


def _best_of(genomes, clean, best_genome, best_fitness):
  """Index of this generation's best, whether it beats the record, and the new record."""
  i = jp.argmax(clean)
  # a -inf best never beats the -inf start: only finite fitness becomes the best-so-far
  improved = clean[i] > best_fitness
  return (i, improved, jp.where(improved, genomes[i], best_genome), jp.where(improved, clean[i], best_fitness))


_State = TypeVar('_State', 'GAState', 'ESState')


def forget_best(state: _State) -> _State:
  """The state with its best-so-far record cleared (a new stage's fitness is not comparable)."""
  return state.replace(best_fitness=jp.full_like(state.best_fitness, -jp.inf))


# ---------------------------------------------------------------------------- GA
@struct.dataclass
class GAState:
  population: jax.Array  # (P, dim) the genomes the next ask hands out
  best_genome: jax.Array  # (dim,) best genome evaluated so far (the mean until one is finite)
  best_fitness: jax.Array  # () its fitness, -inf until a finite one appears
  generation: jax.Array  # () int32 generations told so far


def make_ga(config: GAConfig) -> Strategy:
  """Mutation-only GA of Ch3 §3.2.2 (Eq 3.1, Table 3.1).

  ``tell`` turns the evaluated population θ^{n-1} into θ^n in Algorithm 1's order:

  1. Elitism: the ``elite`` best individuals are copied unchanged into slots ``0..elite-1``
     (they are evaluated again with the rest of the next population, ours: under noisy
     rollouts a lucky elite does not keep a stale score).
  2. Parent selection: each of the other ``population - elite`` slots holds a tournament of
     ``tournament`` individuals drawn uniformly with replacement (ours) from the population
     (elites included); the fittest wins, the first drawn on a tie (ours).
  3. Mutation (Eq 3.1): offspring = winner + σ ε, ε ~ N_n(0, I); no recombination.

  Non-finite individuals never enter a tournament (the candidates are drawn from the finite
  ones) and are never elites (when fewer are finite than ``elite``, the last finite elite
  fills the remaining elite slots).  A generation with no finite fitness breeds from the
  best-so-far genome (all slots; elites are copies of it), or, before any finite fitness
  was seen, from the unranked population as it is.

  Random draws of ``tell(key, ...)``: ``k_tournament, k_mutation = split(key)``;
  candidates ``randint(k_tournament, (P - elite, tournament), 0, n_finite)`` index the finite
  individuals in population order; ε = ``normal(k_mutation, (P - elite, dim))``.
  """
  P, E, K, n = config.population, config.elite, config.tournament, config.dim

  def init(key, params: GAParams, mean) -> GAState:
    mean = jp.asarray(mean, jp.float32)
    if mean.shape != (n,):
      raise ValueError(f'GA init: mean has shape {mean.shape}; expected ({n},)')
    eps = jax.random.normal(key, (P, n))
    return GAState(
      population=mean + params.init_scale * params.sigma * eps,
      best_genome=mean,
      best_fitness=jp.asarray(-jp.inf, jp.float32),
      generation=jp.asarray(0, jp.int32),
    )

  def ask(key, state: GAState, params: GAParams):
    del key, params  # the population was bred by init / the last tell
    return state.population, state

  def tell(key, genomes, fitness, state: GAState, params: GAParams):
    k_tournament, k_mutation = jax.random.split(key)
    clean = sanitize(fitness)
    finite = jp.isfinite(clean)
    n_finite = finite.sum()
    i, improved, best_genome, best_fitness = _best_of(genomes, clean, state.best_genome, state.best_fitness)
    # Nothing finite: rank nothing; re-breed around the best genome known (if any).
    from_best = (n_finite == 0) & jp.isfinite(state.best_fitness)
    pool = jp.where(from_best, state.best_genome[None], genomes)
    n_valid = jp.where(n_finite > 0, n_finite, P)
    finite_first = jp.argsort((~finite).astype(jp.int32), stable=True)
    cand = finite_first[jax.random.randint(k_tournament, (P - E, K), 0, n_valid)]
    winner = jp.take_along_axis(cand, jp.argmax(clean[cand], axis=1)[:, None], axis=1)[:, 0]
    ranked = jp.argsort(-clean, stable=True)
    elites = ranked[jp.minimum(jp.arange(E), n_valid - 1)]
    offspring = pool[winner] + params.sigma * jax.random.normal(k_mutation, (P - E, n))
    population = jp.concatenate([pool[elites], offspring], axis=0)
    state = GAState(
      population=population, best_genome=best_genome, best_fitness=best_fitness, generation=state.generation + 1
    )
    return state, dict(fitness_metrics(fitness), best_so_far=best_fitness)

  return Strategy(init, ask, tell, config, GAParams())


# ---------------------------------------------------------------------------- (μ,λ)-ES
@struct.dataclass
class ESState:
  theta: jax.Array  # (λ, dim) genomes θ^(i) the next ask hands out
  sigma: jax.Array  # (λ, dim) their step sizes σ^(i)
  best_genome: jax.Array  # (dim,) best θ evaluated so far (the mean until one is finite)
  best_sigma: jax.Array  # (dim,) its σ
  best_fitness: jax.Array  # () its fitness, -inf until a finite one appears
  generation: jax.Array  # () int32 generation counter G (Algorithm 2 lines 7, 22)


def make_es(config: ESConfig) -> Strategy:
  """(μ,λ)-ES with self-adapted per-weight step sizes, Ch4 Algorithm 2.

  ``init`` is lines 6-11: λ individuals (θ^(i), σ^(i)), σ^(i) = ``sigma_init`` (± spread,
  Ch5), θ^(i) = mean + init_scale · σ^(i) ⊙ N_n(0, I) (ours).  ``ask`` hands out the θ of
  P_G for evaluation (lines 12 and 20).  ``tell`` is lines 20-22 and then 14-19 of the next
  loop iteration, which breed the next P_G:

  * line 20-21: F_G ← fitness, P_G ← the told genomes with their σ;
  * line 14: the μ individuals with the highest fitness are the parents (no parent of the
    last generation survives: comma selection);
  * line 15: each of the λ offspring picks one parent uniformly at random among those μ
    (with replacement; no recombination, as the pseudocode has none);
  * line 16: σ' = σ ⊙ exp(τ' N(0,1) + τ N_n(0, I)), one N(0,1) per offspring, then clipped
    to [σ_min, σ_max] (Table 4.1's range; ours: the clipped σ' is used in line 17 and
    inherited);
  * line 17: θ' = θ + σ' ⊙ N_n(0, I);
  * line 22: G ← G + 1.

  Non-finite individuals rank last and are never parents: with fewer than μ finite ones only
  the finite ones are drawn from; with none, every offspring comes from the best-so-far
  (θ, σ), or, before any finite fitness was seen, from the first μ individuals unranked.

  Random draws of ``tell(key, ...)``: ``k_parent, k_global, k_local, k_theta = split(key, 4)``;
  parent ``randint(k_parent, (λ,), 0, min(μ, n_finite))`` indexes the parents ranked by
  fitness (stable: the earlier individual first on a tie); ``normal(k_global, (λ, 1))``,
  ``normal(k_local, (λ, dim))``, ``normal(k_theta, (λ, dim))``.
  """
  mu, lam, n = config.mu, config.lam, config.dim

  def init(key, params: ESParams, mean) -> ESState:
    mean = jp.asarray(mean, jp.float32)
    if mean.shape != (n,):
      raise ValueError(f'ES init: mean has shape {mean.shape}; expected ({n},)')
    k_sigma, k_theta = jax.random.split(key)
    spread = params.sigma_init_spread * jax.random.uniform(k_sigma, (lam, n), minval=-1.0, maxval=1.0)
    sigma = jp.clip(params.sigma_init + spread, params.sigma_min, params.sigma_max)
    theta = mean + params.init_scale * sigma * jax.random.normal(k_theta, (lam, n))
    return ESState(
      theta=theta,
      sigma=sigma,
      best_genome=mean,
      best_sigma=sigma[0],
      best_fitness=jp.asarray(-jp.inf, jp.float32),
      generation=jp.asarray(0, jp.int32),
    )

  def ask(key, state: ESState, params: ESParams):
    del key, params  # P_G was bred by init / the last tell
    return state.theta, state

  def tell(key, genomes, fitness, state: ESState, params: ESParams):
    k_parent, k_global, k_local, k_theta = jax.random.split(key, 4)
    clean = sanitize(fitness)
    n_finite = jp.isfinite(clean).sum()
    i, improved, best_genome, best_fitness = _best_of(genomes, clean, state.best_genome, state.best_fitness)
    best_sigma = jp.where(improved, state.sigma[i], state.best_sigma)
    # line 14: the μ best; non-finite ones sort last and are cut off by n_valid below
    parents = jp.argsort(-clean, stable=True)[:mu]
    from_best = (n_finite == 0) & jp.isfinite(state.best_fitness)
    theta_p = jp.where(from_best, state.best_genome[None], genomes[parents])
    sigma_p = jp.where(from_best, state.best_sigma[None], state.sigma[parents])
    n_valid = jp.where(n_finite > 0, jp.minimum(n_finite, mu), mu)
    choice = jax.random.randint(k_parent, (lam,), 0, n_valid)  # line 15
    log_step = tau_prime(params, n) * jax.random.normal(k_global, (lam, 1)) + tau(params, n) * jax.random.normal(
      k_local, (lam, n)
    )
    sigma = jp.clip(sigma_p[choice] * jp.exp(log_step), params.sigma_min, params.sigma_max)  # line 16
    theta = theta_p[choice] + sigma * jax.random.normal(k_theta, (lam, n))  # line 17
    metrics = dict(fitness_metrics(fitness), best_so_far=best_fitness, sigma_mean=state.sigma.mean())
    state = ESState(
      theta=theta,
      sigma=sigma,
      best_genome=best_genome,
      best_sigma=best_sigma,
      best_fitness=best_fitness,
      generation=state.generation + 1,
    )
    return state, metrics

  return Strategy(init, ask, tell, config, ESParams())
