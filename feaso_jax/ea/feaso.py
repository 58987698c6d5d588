"""The paper's EA (EAEM, Tables 2-3, 8; Table 9's settings; design.md §7), one generation per
jitted ``step``.

Initial population: n_size Gaussian mutations of X_seed (KKBase), evaluated (X_seed too, as the
reference, outside the population). Each generation:

1. choose r parents by rank; cross consecutive pairs at one point; mutate each gene with
   probability k (sigma); clip to bounds;
2. draw n_rand random individuals (Gaussian mutations of X_seed);
3. evaluate offspring and random individuals in one batched rollout (PFEM, p replicas);
4. steady state: population + offspring, truncated to the best n_size - n_rand, plus the
   n_rand random individuals.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from feaso_jax.config import Config
from feaso_jax.ea import operators as op
from feaso_jax.ea.history import History
from feaso_jax.evaluate import Evaluator, evaluate, evaluate_with_seed, replicated
from feaso_jax.teams.home import SEED


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class FeasoState:
    population: jax.Array  # (n_size, 9) m
    fitness: jax.Array  # (n_size,) PFEM-aggregated fitness
    replica_fitness: jax.Array  # (n_size, opponents, p) per-match fitness behind it
    key: jax.Array
    generation: jax.Array  # int: generations done (0 after init)
    history: History


def candidates_per_generation(cfg: Config) -> int:
    return cfg.ea.parents + cfg.ea.random_injections


@functools.partial(jax.jit, static_argnums=(0, 1))
def init(cfg: Config, ev: Evaluator, key) -> FeasoState:
    ea = cfg.ea
    key, k_pop = jax.random.split(key)
    population = op.gaussian_around(k_pop, SEED, ea.population, ea.sigma)
    seed_f, f, fr = evaluate_with_seed(ev, population)
    return replicated(ev, FeasoState(
        population=population,
        fitness=f,
        replica_fitness=fr,
        key=key,
        generation=jnp.int32(0),
        history=History.start(ea.generations, population, f, seed_f, (ea.population + 1) * ev.matches_per_candidate),
    ))


@functools.partial(jax.jit, static_argnums=(0, 1))
def step(cfg: Config, ev: Evaluator, s: FeasoState) -> FeasoState:
    ea = cfg.ea
    key, k_sel, k_cx, k_mut, k_rand = jax.random.split(s.key, 5)
    parents = s.population[op.select_parents(k_sel, s.fitness, ea.parents)]
    children = op.mutate(k_mut, op.crossover_pairs(k_cx, parents), ea.mutation_rate, ea.sigma)
    randoms = op.gaussian_around(k_rand, SEED, ea.random_injections, ea.sigma)
    cands = jnp.concatenate([children, randoms])
    generation = s.generation + 1
    f, fr, _ = evaluate(ev, cands, generation, jnp.arange(cands.shape[0]))

    pool = jnp.concatenate([s.population, children])
    pool_f = jnp.concatenate([s.fitness, f[: ea.parents]])
    pool_fr = jnp.concatenate([s.replica_fitness, fr[: ea.parents]])
    order = op.survivors(pool_f, ea.population - ea.random_injections)
    population = jnp.concatenate([pool[order], randoms])
    fitness = jnp.concatenate([pool_f[order], f[ea.parents :]])
    replica_fitness = jnp.concatenate([pool_fr[order], fr[ea.parents :]])
    history = s.history.record(generation, population, fitness, cands, f, cands.shape[0] * ev.matches_per_candidate)
    return replicated(ev, FeasoState(population, fitness, replica_fitness, key, generation, history))
