"""An evolution strategy beside the paper's GA, on the same evaluation: OpenAI-ES (Salimans
et al. 2017) with antithetic sampling, centred-rank fitness shaping and the mean updated by
optax Adam, as the same ask/tell pair of jitted functions as ``feaso_jax.ea.ga``.

Each generation evaluates population/2 antithetic pairs mean +- sigma eps (clipped to the
strategy bounds) in one batched rollout, and steps the mean along the estimated gradient
sum_i shaped_i eps_i / (n sigma). The mean starts at X_seed (KKBase, or the home team's seed).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import optax

from feaso_jax.ea.estimates import Estimates
from feaso_jax.ea.history import History
from feaso_jax.ea.settings import Settings


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class ESState:
    mean: jax.Array  # (d,) a strategy of the home team's space
    opt_state: Any  # optax Adam state of the mean
    population: jax.Array  # (n, d) the last generation's candidates
    fitness: jax.Array  # (n,)
    key: jax.Array
    generation: jax.Array
    history: History


def _optimizer(es: Settings):
    return optax.adam(es.params.learning_rate)


def candidates_per_generation(es: Settings) -> int:
    return es.params.population


def candidates_initial(es: Settings) -> int:
    """Generation 0: X_seed and the first samples."""
    return es.params.population + 1


def centred_ranks(f):
    """Fitness shaping: ranks mapped linearly onto [-0.5, 0.5] (robust to noisy outliers)."""
    n = f.shape[0]
    ranks = jnp.empty(n).at[jnp.argsort(f, stable=True)].set(jnp.arange(n, dtype=jnp.float32))
    return ranks / max(n - 1, 1) - 0.5


def _sample(es: Settings, key, mean):
    eps = jax.random.normal(key, (es.params.population // 2, mean.shape[0]))
    eps = jnp.concatenate([eps, -eps])
    return es.space.clip(mean + es.params.sigma * eps)


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(es: Settings, key):
    """Generation 0: X_seed in slot 0 (the reference line), then the first samples around it."""
    seed = es.space.x_seed
    return jnp.concatenate([seed[None], _sample(es, jax.random.split(key)[1], seed)])


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(es: Settings, key, candidates, match_fitness) -> ESState:
    f = Estimates.of(match_fitness).score(*es.aggregate)
    cands = candidates[1:]
    history = History.start(es.generations, cands, f[1:], f[0], match_fitness.size)
    seed = es.space.x_seed
    return ESState(
        seed,
        _optimizer(es).init(seed),
        cands,
        f[1:],
        jax.random.split(key)[0],
        jnp.int32(0),
        history,
    )


def _moved_mean(es: Settings, s: ESState):
    """The gradient of the last evaluated generation moves the mean (Adam)."""
    eps = (s.population - s.mean) / es.params.sigma  # clipped candidates: the step they really took
    grad = -jnp.sum(centred_ranks(s.fitness)[:, None] * eps, axis=0) / (
        eps.shape[0] * es.params.sigma
    )
    updates, opt_state = _optimizer(es).update(grad, s.opt_state, s.mean)
    return es.space.clip(optax.apply_updates(s.mean, updates)), opt_state


@functools.partial(jax.jit, static_argnums=0)
def ask(es: Settings, s: ESState):
    mean, _ = _moved_mean(es, s)
    return _sample(es, jax.random.split(s.key)[1], mean)


@functools.partial(jax.jit, static_argnums=0)
def tell(es: Settings, s: ESState, candidates, match_fitness) -> ESState:
    mean, opt_state = _moved_mean(es, s)
    f = Estimates.of(match_fitness).score(*es.aggregate)
    generation = s.generation + 1
    matches = match_fitness.size
    history = s.history.record(generation, candidates, f, candidates, f, matches)
    return ESState(mean, opt_state, candidates, f, jax.random.split(s.key)[0], generation, history)


def centre(es: Settings, s: ESState):
    """The search distribution's mean after the last generation: the ES's own answer, a
    contestant of the final race."""
    return _moved_mean(es, s)[0]
