"""The paper's EA (EAEM, Tables 2-3, 8; Table 9's settings; design.md §7) as an ask/tell pair
of jitted functions (``feaso_jax.ea.generation`` plays the matches between them).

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
from feaso_jax.evaluate import matches_per_candidate, replicated, scores
from feaso_jax.teams.home import SEED


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class FeasoState:
    population: jax.Array  # (n_size, 9) m
    fitness: jax.Array  # (n_size,) PFEM-aggregated fitness
    replica_fitness: jax.Array  # (n_size, opponents, p) per-match fitness behind it
    key: jax.Array
    generation: jax.Array  # int: generations done (0 after the initial population)
    history: History


def candidates_per_generation(cfg: Config) -> int:
    return cfg.ea.parents + cfg.ea.random_injections


def candidates_initial(cfg: Config) -> int:
    """Generation 0: X_seed and the n_size initial individuals."""
    return cfg.ea.population + 1


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(cfg: Config, key):
    """Generation 0's candidates: X_seed in slot 0 (every optimizer's reference line), then the
    n_size Gaussian mutations of it."""
    _, k_pop = jax.random.split(key)
    return jnp.concatenate([SEED[None], op.gaussian_around(k_pop, SEED, cfg.ea.population, cfg.ea.sigma)])


@functools.partial(jax.jit, static_argnums=(0, 1))
def tell_initial(cfg: Config, mesh, key, candidates, stats) -> FeasoState:
    n = candidates.shape[0]
    f, fr, _ = scores(cfg.evaluation, stats, n)
    key, _ = jax.random.split(key)
    population = candidates[1:]
    return replicated(mesh, FeasoState(
        population=population,
        fitness=f[1:],
        replica_fitness=fr[1:],
        key=key,
        generation=jnp.int32(0),
        history=History.start(cfg.ea.generations, population, f[1:], f[0], n * matches_per_candidate(cfg.evaluation)),
    ))


def _draws(s: FeasoState):
    """The generation's keys; ask and tell split the same way."""
    return jax.random.split(s.key, 5)


@functools.partial(jax.jit, static_argnums=0)
def ask(cfg: Config, s: FeasoState):
    """Steps 1-2: the r offspring, then the n_rand random individuals."""
    ea = cfg.ea
    _, k_sel, k_cx, k_mut, k_rand = _draws(s)
    parents = s.population[op.select_parents(k_sel, s.fitness, ea.parents)]
    children = op.mutate(k_mut, op.crossover_pairs(k_cx, parents), ea.mutation_rate, ea.sigma)
    randoms = op.gaussian_around(k_rand, SEED, ea.random_injections, ea.sigma)
    return jnp.concatenate([children, randoms])


@functools.partial(jax.jit, static_argnums=(0, 1))
def tell(cfg: Config, mesh, s: FeasoState, candidates, stats) -> FeasoState:
    """Step 4 with the candidates' matches: steady-state truncation plus the random individuals."""
    ea = cfg.ea
    key = _draws(s)[0]
    f, fr, _ = scores(cfg.evaluation, stats, candidates.shape[0])
    children, randoms = candidates[: ea.parents], candidates[ea.parents :]
    generation = s.generation + 1
    pool = jnp.concatenate([s.population, children])
    pool_f = jnp.concatenate([s.fitness, f[: ea.parents]])
    pool_fr = jnp.concatenate([s.replica_fitness, fr[: ea.parents]])
    order = op.survivors(pool_f, ea.population - ea.random_injections)
    population = jnp.concatenate([pool[order], randoms])
    fitness = jnp.concatenate([pool_f[order], f[ea.parents :]])
    replica_fitness = jnp.concatenate([pool_fr[order], fr[ea.parents :]])
    matches = candidates.shape[0] * matches_per_candidate(cfg.evaluation)
    history = s.history.record(generation, population, fitness, candidates, f, matches)
    return replicated(mesh, FeasoState(population, fitness, replica_fitness, key, generation, history))
