"""What both optimizers record per generation (row 0 is the initial population).

BSF is the best aggregated fitness of any new candidate evaluated so far (a generation's
offspring and random individuals; with ``ea.reevaluate`` the survivors' pooled re-estimates are
in the population's ``fitness``, not in BSF), and ASF the mean fitness of the population after
the generation (paper Fig. 9); ``seed_fitness`` is X_seed (KKBase)
scored by the same evaluation at generation 0, the line the evolved strategy must beat.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class History:
    bsf: jax.Array  # (G + 1,) best-so-far fitness
    asf: jax.Array  # (G + 1,) mean fitness of the population
    population: jax.Array  # (G + 1, n, 9) the population after each generation, m
    fitness: jax.Array  # (G + 1, n) its fitness
    best: jax.Array  # (9,) the best strategy evaluated so far, m
    best_fitness: jax.Array  # scalar, = bsf[generation]
    seed_fitness: jax.Array  # scalar: KKBase's fitness under the same evaluation
    matches: jax.Array  # (G + 1,) int: matches played up to each generation

    @staticmethod
    def start(generations: int, population, fitness, seed_fitness, matches) -> "History":
        g = generations + 1
        i = jnp.argmax(fitness)
        pop_hist = jnp.zeros((g, *population.shape)).at[0].set(population)
        fit_hist = jnp.full((g, fitness.shape[0]), jnp.nan).at[0].set(fitness)
        return History(
            bsf=jnp.full(g, jnp.nan).at[0].set(fitness[i]),
            asf=jnp.full(g, jnp.nan).at[0].set(jnp.mean(fitness)),
            population=pop_hist,
            fitness=fit_hist,
            best=population[i],
            best_fitness=fitness[i],
            seed_fitness=jnp.float32(seed_fitness),
            matches=jnp.zeros(g, jnp.int32).at[0].set(matches),
        )

    def record(
        self, generation, population, fitness, candidates, candidate_fitness, matches
    ) -> "History":
        """Row ``generation``: the new population and the candidates evaluated in it."""
        i = jnp.argmax(candidate_fitness)
        better = candidate_fitness[i] > self.best_fitness
        best_fitness = jnp.where(better, candidate_fitness[i], self.best_fitness)
        return History(
            bsf=self.bsf.at[generation].set(best_fitness),
            asf=self.asf.at[generation].set(jnp.mean(fitness)),
            population=self.population.at[generation].set(population),
            fitness=self.fitness.at[generation].set(fitness),
            best=jnp.where(better, candidates[i], self.best),
            best_fitness=best_fitness,
            seed_fitness=self.seed_fitness,
            matches=self.matches.at[generation].set(self.matches[generation - 1] + matches),
        )
