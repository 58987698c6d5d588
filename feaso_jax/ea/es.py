"""An evolution strategy beside the paper's GA, on the same evaluation: OpenAI-ES (Salimans
et al. 2017) with antithetic sampling, centred-rank fitness shaping and the mean updated by
optax Adam.

Each generation evaluates population/2 antithetic pairs mean +- sigma eps (clipped to the
strategy bounds) in one batched rollout, and steps the mean along the estimated gradient
sum_i shaped_i eps_i / (n sigma). The mean starts at X_seed (KKBase).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import optax

from feaso_jax.config import Config
from feaso_jax.ea.history import History
from feaso_jax.evaluate import Evaluator, evaluate, evaluate_with_seed, replicated
from feaso_jax.teams.home import SEED, clip_strategy


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class ESState:
    mean: jax.Array  # (9,) m
    opt_state: Any  # optax Adam state of the mean
    population: jax.Array  # (n, 9) the last generation's candidates
    fitness: jax.Array  # (n,)
    key: jax.Array
    generation: jax.Array
    history: History


def _optimizer(cfg: Config):
    return optax.adam(cfg.es.learning_rate)


def candidates_per_generation(cfg: Config) -> int:
    return cfg.es.population


def centred_ranks(f):
    """Fitness shaping: ranks mapped linearly onto [-0.5, 0.5] (robust to noisy outliers)."""
    n = f.shape[0]
    ranks = jnp.empty(n).at[jnp.argsort(f, stable=True)].set(jnp.arange(n, dtype=jnp.float32))
    return ranks / max(n - 1, 1) - 0.5


def _sample(cfg: Config, key, mean):
    eps = jax.random.normal(key, (cfg.es.population // 2, mean.shape[0]))
    eps = jnp.concatenate([eps, -eps])
    return eps, clip_strategy(mean + cfg.es.sigma * eps)


@functools.partial(jax.jit, static_argnums=(0, 1))
def init(cfg: Config, ev: Evaluator, key) -> ESState:
    key, k = jax.random.split(key)
    mean = SEED
    eps, cands = _sample(cfg, k, mean)
    seed_f, f, _ = evaluate_with_seed(ev, cands)
    history = History.start(cfg.ea.generations, cands, f, seed_f, (cands.shape[0] + 1) * ev.matches_per_candidate)
    return replicated(ev, ESState(mean, _optimizer(cfg).init(mean), cands, f, key, jnp.int32(0), history))


@functools.partial(jax.jit, static_argnums=(0, 1))
def step(cfg: Config, ev: Evaluator, s: ESState) -> ESState:
    # the gradient of the last evaluated generation moves the mean, then a new one is drawn
    eps = (s.population - s.mean) / cfg.es.sigma  # clipped candidates: the step they really took
    grad = -jnp.sum(centred_ranks(s.fitness)[:, None] * eps, axis=0) / (eps.shape[0] * cfg.es.sigma)
    updates, opt_state = _optimizer(cfg).update(grad, s.opt_state, s.mean)
    mean = clip_strategy(optax.apply_updates(s.mean, updates))
    key, k = jax.random.split(s.key)
    _, cands = _sample(cfg, k, mean)
    generation = s.generation + 1
    f, _, _ = evaluate(ev, cands, generation, jnp.arange(cands.shape[0]))
    history = s.history.record(generation, cands, f, cands, f, cands.shape[0] * ev.matches_per_candidate)
    return replicated(ev, ESState(mean, opt_state, cands, f, key, generation, history))
