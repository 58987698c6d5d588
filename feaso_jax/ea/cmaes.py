"""CMA-ES (Hansen 2016) from evosax beside the paper's GA and the ES, as the same ask/tell pair
of jitted functions: an optimizer made for noisy continuous search, whose rank-based weighted
recombination averages the noise of many candidates into each step of the mean.

The search runs in the strategy box scaled to [0, 1]^d (the genes' ranges differ from 5.5 m to
13 m), starting at the home team's seed (KKBase) with step size ``cmaes.sigma`` (a fraction of
every range). A sample outside the box plays clipped to it and is told its fitness minus a penalty
of its squared distance to the box, so the distribution is steered back inside rather than piling
on a bound. evosax minimises; the candidates' fitness is negated for it.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp

from feaso_jax.ea.estimates import Estimates
from feaso_jax.ea.history import History
from feaso_jax.ea.settings import Settings

OUTSIDE_PENALTY = 10.0
"""Fitness lost per squared unit (scaled box) that a sample lies outside the box."""


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class CMAState:
    es_state: Any  # evosax's CMA-ES state (mean, step size, paths, covariance) in the scaled box
    population: jax.Array  # (n, d) the strategies they played (clipped), m
    fitness: jax.Array  # (n,)
    key: jax.Array
    generation: jax.Array
    history: History


def _scaled(cm: Settings, x):
    space = cm.space
    return (x - space.lo) / (space.hi - space.lo)


def _strategy_of(cm: Settings, z):
    space = cm.space
    return space.lo + jnp.clip(z, 0.0, 1.0) * (space.hi - space.lo)


def _algorithm(cm: Settings):
    from evosax.algorithms import CMA_ES

    return CMA_ES(population_size=cm.params.population, solution=jnp.zeros(cm.space.dim))


def _params(cm: Settings):
    return _algorithm(cm).default_params.replace(std_init=jnp.float32(cm.params.sigma))


def candidates_per_generation(cm: Settings) -> int:
    return cm.params.population


def candidates_initial(cm: Settings) -> int:
    """Generation 0: X_seed and the first samples."""
    return cm.params.population + 1


def _first_state(cm: Settings, key):
    return _algorithm(cm).init(key, _scaled(cm, cm.space.x_seed), _params(cm))


def _sample(cm: Settings, key, es_state):
    """(samples (n, d) in the scaled box, the state after asking)."""
    return _algorithm(cm).ask(key, es_state, _params(cm))


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(cm: Settings, key):
    """Generation 0: X_seed in slot 0 (the reference line), then the first samples around it."""
    k_init, k_ask = jax.random.split(jax.random.split(key)[1])
    z, _ = _sample(cm, k_ask, _first_state(cm, k_init))
    return jnp.concatenate([cm.space.x_seed[None], _strategy_of(cm, z)])


def _told(cm: Settings, key, es_state, z, f):
    """evosax's update of the distribution by the samples ``z`` and their fitness ``f``."""
    outside = jnp.sum((z - jnp.clip(z, 0.0, 1.0)) ** 2, axis=-1)
    state, _ = _algorithm(cm).tell(key, z, -(f - OUTSIDE_PENALTY * outside), es_state, _params(cm))
    return state


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(cm: Settings, key, candidates, match_fitness) -> CMAState:
    k_main, k_gen = jax.random.split(key)
    k_init, k_ask = jax.random.split(k_gen)
    z, es_state = _sample(cm, k_ask, _first_state(cm, k_init))
    f = Estimates.of(match_fitness).score(*cm.aggregate)
    k_main, k_tell = jax.random.split(k_main)
    es_state = _told(cm, k_tell, es_state, z, f[1:])
    history = History.start(cm.generations, candidates[1:], f[1:], f[0], match_fitness.size)
    return CMAState(es_state, candidates[1:], f[1:], k_main, jnp.int32(0), history)


def _draws(s: CMAState):
    """The generation's keys (next state key, ask, tell); ask and tell split the same way."""
    return jax.random.split(s.key, 3)


@functools.partial(jax.jit, static_argnums=0)
def ask(cm: Settings, s: CMAState):
    z, _ = _sample(cm, _draws(s)[1], s.es_state)
    return _strategy_of(cm, z)


@functools.partial(jax.jit, static_argnums=0)
def tell(cm: Settings, s: CMAState, candidates, match_fitness) -> CMAState:
    key, k_ask, k_tell = _draws(s)
    z, es_state = _sample(cm, k_ask, s.es_state)  # the samples ``ask`` turned into candidates
    f = Estimates.of(match_fitness).score(*cm.aggregate)
    es_state = _told(cm, k_tell, es_state, z, f)
    generation = s.generation + 1
    matches = match_fitness.size
    history = s.history.record(generation, candidates, f, candidates, f, matches)
    return CMAState(es_state, candidates, f, key, generation, history)


def centre(cm: Settings, s: CMAState):
    """The distribution's mean, as a strategy: CMA-ES's own answer, a contestant of the final
    race."""
    return _strategy_of(cm, s.es_state.mean)
