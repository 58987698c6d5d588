"""CMA-ES (Hansen 2016) from evosax beside the paper's GA and the ES, as the same ask/tell pair
of jitted functions: an optimizer made for noisy continuous search, whose rank-based weighted
recombination averages the noise of many candidates into each step of the mean.

The search runs in the strategy box scaled to [0, 1]^d (the genes' ranges differ from 5.5 m to
13 m), starting at the home team's seed (KKBase) with step size ``cmaes.sigma`` (a fraction of every range). A sample
outside the box plays clipped to it and is told its fitness minus a penalty of its squared
distance to the box, so the distribution is steered back inside rather than piling on a
bound. evosax minimises; the candidates' fitness is negated for it.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp

from feaso_jax.config import Config
from feaso_jax.ea.estimates import Estimates, aggregate_of
from feaso_jax.ea.history import History
from feaso_jax.evaluation.pfem import home_space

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


def _scaled(cfg: Config, x):
    space = home_space(cfg.evaluation)
    return (x - space.lo) / (space.hi - space.lo)


def _strategy_of(cfg: Config, z):
    space = home_space(cfg.evaluation)
    return space.lo + jnp.clip(z, 0.0, 1.0) * (space.hi - space.lo)


def _algorithm(cfg: Config):
    from evosax.algorithms import CMA_ES

    return CMA_ES(population_size=cfg.cmaes.population, solution=jnp.zeros(home_space(cfg.evaluation).dim))


def _params(cfg: Config):
    return _algorithm(cfg).default_params.replace(std_init=jnp.float32(cfg.cmaes.sigma))


def candidates_per_generation(cfg: Config) -> int:
    return cfg.cmaes.population


def candidates_initial(cfg: Config) -> int:
    """Generation 0: X_seed and the first samples."""
    return cfg.cmaes.population + 1


def _first_state(cfg: Config, key):
    return _algorithm(cfg).init(key, _scaled(cfg, home_space(cfg.evaluation).x_seed), _params(cfg))


def _sample(cfg: Config, key, es_state):
    """(samples (n, d) in the scaled box, the state after asking)."""
    return _algorithm(cfg).ask(key, es_state, _params(cfg))


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(cfg: Config, key):
    """Generation 0: X_seed in slot 0 (the reference line), then the first samples around it."""
    k_init, k_ask = jax.random.split(jax.random.split(key)[1])
    z, _ = _sample(cfg, k_ask, _first_state(cfg, k_init))
    return jnp.concatenate([home_space(cfg.evaluation).x_seed[None], _strategy_of(cfg, z)])


def _told(cfg: Config, key, es_state, z, f):
    """evosax's update of the distribution by the samples ``z`` and their fitness ``f``."""
    outside = jnp.sum((z - jnp.clip(z, 0.0, 1.0)) ** 2, axis=-1)
    state, _ = _algorithm(cfg).tell(key, z, -(f - OUTSIDE_PENALTY * outside), es_state, _params(cfg))
    return state


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(cfg: Config, key, candidates, match_fitness) -> CMAState:
    k_main, k_gen = jax.random.split(key)
    k_init, k_ask = jax.random.split(k_gen)
    z, es_state = _sample(cfg, k_ask, _first_state(cfg, k_init))
    f = Estimates.of(match_fitness).score(*aggregate_of(cfg.evaluation))
    k_main, k_tell = jax.random.split(k_main)
    es_state = _told(cfg, k_tell, es_state, z, f[1:])
    history = History.start(cfg.ea.generations, candidates[1:], f[1:], f[0], match_fitness.size)
    return CMAState(es_state, candidates[1:], f[1:], k_main, jnp.int32(0), history)


def _draws(s: CMAState):
    """The generation's keys (next state key, ask, tell); ask and tell split the same way."""
    return jax.random.split(s.key, 3)


@functools.partial(jax.jit, static_argnums=0)
def ask(cfg: Config, s: CMAState):
    z, _ = _sample(cfg, _draws(s)[1], s.es_state)
    return _strategy_of(cfg, z)


@functools.partial(jax.jit, static_argnums=0)
def tell(cfg: Config, s: CMAState, candidates, match_fitness) -> CMAState:
    key, k_ask, k_tell = _draws(s)
    z, es_state = _sample(cfg, k_ask, s.es_state)  # the samples ``ask`` turned into candidates
    f = Estimates.of(match_fitness).score(*aggregate_of(cfg.evaluation))
    es_state = _told(cfg, k_tell, es_state, z, f)
    generation = s.generation + 1
    matches = match_fitness.size
    history = s.history.record(generation, candidates, f, candidates, f, matches)
    return CMAState(es_state, candidates, f, key, generation, history)


def centre(cfg: Config, s: CMAState):
    """The distribution's mean, as a strategy: CMA-ES's own answer, a contestant of the final
    race."""
    return _strategy_of(cfg, s.es_state.mean)
