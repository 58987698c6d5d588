"""The paper's EA (EAEM, Tables 2-3, 8; Table 9's settings; docs/design.md §7) as an ask/tell pair
of jitted functions on its ``Settings`` (``feaso_jax.evolution`` plays the matches between them).

Initial population: n_size Gaussian mutations of X_seed (KKBase, or the home team's seed), evaluated
(X_seed too, as the reference, outside the population). Each generation:

1. choose r parents by rank; cross consecutive pairs at one point; mutate each gene with
   probability k (sigma); clip to bounds;
2. draw n_rand random individuals (Gaussian mutations of X_seed);
3. evaluate offspring and random individuals in one batched rollout (PFEM, p replicas); with
   ``ea.reevaluate`` the surviving population plays the same generation's matches too, and each
   survivor's estimate pools every match it has played (``ea.estimates``);
4. steady state: population + offspring, truncated to the best n_size - n_rand, plus the
   n_rand random individuals.

Without ``reevaluate`` (the paper) a survivor keeps its first estimate forever, so the
population fills with the luckiest draws; with it, luck regresses and the survivors are the
candidates whose many matches say they are good.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from feaso_jax.ea import operators as op
from feaso_jax.ea.estimates import Estimates
from feaso_jax.ea.history import History
from feaso_jax.ea.settings import Settings


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class FeasoState:
    population: jax.Array  # (n_size, d) strategies of the home team's space
    fitness: jax.Array  # (n_size,) the score selection ranks (evaluation.aggregate)
    estimates: Estimates  # (n_size,) every match each individual has played, pooled
    key: jax.Array
    generation: jax.Array  # int: generations done (0 after the initial population)
    history: History


def candidates_per_generation(ga: Settings) -> int:
    """Offspring and random individuals, then (``reevaluate``) the population again."""
    return (
        ga.params.parents
        + ga.params.random_injections
        + (ga.params.population if ga.params.reevaluate else 0)
    )


def candidates_initial(ga: Settings) -> int:
    """Generation 0: X_seed and the n_size initial individuals."""
    return ga.params.population + 1


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(ga: Settings, key):
    """Generation 0's candidates: X_seed in slot 0 (every optimizer's reference line), then the
    n_size Gaussian mutations of it."""
    _, k_pop = jax.random.split(key)
    space, p = ga.space, ga.params
    return jnp.concatenate(
        [space.x_seed[None], op.gaussian_around(k_pop, space, space.x_seed, p.population, p.sigma)]
    )


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(ga: Settings, key, candidates, match_fitness) -> FeasoState:
    """The initial population's state from its matches' fitness (n, opponents, p)."""
    est = Estimates.of(match_fitness)
    f = est.score(*ga.aggregate)
    key, _ = jax.random.split(key)
    population = candidates[1:]
    return FeasoState(
        population=population,
        fitness=f[1:],
        estimates=est.take(slice(1, None)),
        key=key,
        generation=jnp.int32(0),
        history=History.start(ga.generations, population, f[1:], f[0], match_fitness.size),
    )


def _draws(s: FeasoState):
    """The generation's keys; ask and tell split the same way."""
    return jax.random.split(s.key, 5)


@functools.partial(jax.jit, static_argnums=0)
def ask(ga: Settings, s: FeasoState):
    """Steps 1-2: the r offspring, then the n_rand random individuals, then (``reevaluate``)
    the population to be played again."""
    space, p = ga.space, ga.params
    _, k_sel, k_cx, k_mut, k_rand = _draws(s)
    parents = s.population[op.select_parents(k_sel, s.fitness, p.parents)]
    children = op.mutate(k_mut, space, op.crossover_pairs(k_cx, parents), p.mutation_rate, p.sigma)
    randoms = op.gaussian_around(k_rand, space, space.x_seed, p.random_injections, p.sigma)
    return jnp.concatenate([children, randoms, *([s.population] if p.reevaluate else [])])


@functools.partial(jax.jit, static_argnums=0)
def tell(ga: Settings, s: FeasoState, candidates, match_fitness) -> FeasoState:
    """Step 4 with the candidates' matches: steady-state truncation plus the random individuals."""
    agg, p = ga.aggregate, ga.params
    r, n_new = p.parents, p.parents + p.random_injections
    key = _draws(s)[0]
    est = Estimates.of(match_fitness)
    new_f = est.score(*agg)[:n_new]
    children, randoms = candidates[:r], candidates[r:n_new]
    pop_est = s.estimates.merge(est.take(slice(n_new, None))) if p.reevaluate else s.estimates
    pool = jnp.concatenate([s.population, children])
    pool_est = pop_est.concat(est.take(slice(0, r)))
    order = op.survivors(pool_est.score(*agg), p.population - p.random_injections)
    population = jnp.concatenate([pool[order], randoms])
    estimates = pool_est.take(order).concat(est.take(slice(r, n_new)))
    fitness = estimates.score(*agg)
    generation = s.generation + 1
    matches = match_fitness.size
    history = s.history.record(generation, population, fitness, candidates[:n_new], new_f, matches)
    return FeasoState(population, fitness, estimates, key, generation, history)
