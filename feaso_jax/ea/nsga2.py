"""NSGA-II (Deb et al. 2002) for noisy objectives: a front of strategies instead of one best
(the paper's future work: attack and defence as separate objectives; docs/multi-objective.md).

The algorithm (``NSGA2``, ``init_ask``/``init_tell``/``step_ask``/``step_tell``) knows nothing of
football: it sees a box, its settings and, per candidate, samples of k objectives (every one
maximised), as evosax's algorithms do. Each generation:

1. ``offspring`` parents by binary tournaments on (non-domination rank, crowding distance);
   simulated binary crossover of consecutive pairs, polynomial mutation, clipped to the box;
2. the offspring (and, with ``reevaluate``, the population again) are evaluated;
3. each candidate's estimate of every objective is the mean of all the samples it has played
   (a survivor's pool grows every generation, so a lucky first estimate regresses, as the GA's
   ``ea.reevaluate``);
4. population + offspring, ordered by rank then crowding (``ea.pareto.order``), truncated to
   ``population``.

Below ``step_tell``, the ask/tell interface every optimizer of ``feaso_jax.ea`` has, on its
``Settings`` (hyperparameters: ``params``, the ``[nsga2]`` table): X_seed as slot 0 of generation
0 (a member of the first population: a front may keep it), a warm ``start`` and each candidate's
samples of ``params.objectives`` (names only; every one maximised) as candidates x columns x
replicas x objectives (what ``evolution.step`` tells it: each match's values of those measures). The
history's scalar fitness is the sum of the objectives (for goals against and goals for, the goal
difference): what BSF and ASF plot; selection never uses it.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from feaso_jax.ea import operators as op
from feaso_jax.ea import pareto
from feaso_jax.ea.history import History
from feaso_jax.ea.settings import Settings


@dataclasses.dataclass(frozen=True)
class NSGA2:
    """The algorithm's static settings: the box [lower, upper] (d,), the population kept and the
    offspring made each generation (even), the crossover's and mutation's distribution indices,
    the per-gene mutation probability (0: 1/d), the spread of the first population around its
    centre (a fraction of each range) and whether survivors are evaluated again."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    population: int = 16
    offspring: int = 16
    crossover_eta: float = 15.0
    mutation_eta: float = 20.0
    mutation_rate: float = 0.0
    init_sigma: float = 0.1
    reevaluate: bool = True

    @property
    def lo(self):
        return jnp.array(self.lower, jnp.float32)

    @property
    def hi(self):
        return jnp.array(self.upper, jnp.float32)

    @property
    def rate(self) -> float:
        return self.mutation_rate or 1.0 / len(self.lower)

    @property
    def candidates(self) -> int:
        """Candidates asked each generation: the offspring, then (``reevaluate``) the population."""
        return self.offspring + (self.population if self.reevaluate else 0)


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class NSGA2State:
    population: jax.Array  # (n, d)
    count: jax.Array  # (n,) samples each individual has played
    total: jax.Array  # (n, k) their sum per objective
    key: jax.Array
    generation: jax.Array  # int: generations done (0 after the first population)

    @property
    def objectives(self):
        """(n, k) each individual's mean of every objective over all its samples."""
        return self.total / self.count[:, None]


@functools.partial(jax.jit, static_argnums=0)
def init_ask(alg: NSGA2, key, centre):
    """The first population: ``centre`` (d,) itself, then Gaussian draws around it (std
    ``init_sigma`` x each range), clipped."""
    noise = (
        alg.init_sigma
        * (alg.hi - alg.lo)
        * jax.random.normal(key, (alg.population - 1, alg.lo.shape[0]))
    )
    return jnp.concatenate([centre[None], jnp.clip(centre + noise, alg.lo, alg.hi)])


@functools.partial(jax.jit, static_argnums=0)
def init_tell(alg: NSGA2, key, candidates, samples) -> NSGA2State:
    """The first population's state from its ``samples`` (n, k, m)."""
    samples = jnp.asarray(samples, jnp.float32)
    count = jnp.full(samples.shape[0], samples.shape[2], jnp.float32)
    return NSGA2State(candidates, count, samples.sum(-1), jax.random.split(key)[0], jnp.int32(0))


@functools.partial(jax.jit, static_argnums=0)
def step_ask(alg: NSGA2, s: NSGA2State):
    """Step 1: the offspring by tournament, crossover and mutation, then (``reevaluate``) the
    population to be evaluated again."""
    _, k_sel, k_cx, k_mut = jax.random.split(s.key, 4)
    rank = pareto.ranks(s.objectives)
    parents = s.population[
        pareto.tournament(k_sel, rank, pareto.crowding(s.objectives, rank), alg.offspring)
    ]
    children = op.polynomial_mutation(
        k_mut,
        op.sbx_pairs(k_cx, parents, alg.lo, alg.hi, alg.crossover_eta),
        alg.lo,
        alg.hi,
        alg.rate,
        alg.mutation_eta,
    )
    return jnp.concatenate([children, *([s.population] if alg.reevaluate else [])])


@functools.partial(jax.jit, static_argnums=0)
def step_tell(alg: NSGA2, s: NSGA2State, candidates, samples) -> NSGA2State:
    """Steps 3-4 with the candidates' ``samples`` (c, k, m), in ``step_ask``'s order."""
    samples = jnp.asarray(samples, jnp.float32)
    r, m = alg.offspring, samples.shape[2]
    count, total = s.count, s.total
    if alg.reevaluate:
        count, total = count + m, total + samples[r:].sum(-1)
    pool = jnp.concatenate([s.population, candidates[:r]])
    pool_count = jnp.concatenate([count, jnp.full(r, m, jnp.float32)])
    pool_total = jnp.concatenate([total, samples[:r].sum(-1)])
    keep = pareto.order(pool_total / pool_count[:, None])[: alg.population]
    return NSGA2State(
        pool[keep], pool_count[keep], pool_total[keep], jax.random.split(s.key)[0], s.generation + 1
    )


# --- the ask/tell interface of every optimizer of feaso_jax.ea --------------------------------


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class FrontState:
    search: NSGA2State
    history: History

    @property
    def fitness(self):
        """(n,) the sum of each individual's objectives (the history's scalar)."""
        return self.search.objectives.sum(-1)

    @property
    def population(self):
        return self.search.population

    @property
    def generation(self):
        return self.search.generation

    @property
    def objectives(self):
        return self.search.objectives


def algorithm(ns: Settings) -> NSGA2:
    """The ``NSGA2`` of these settings: the box, and ``[nsga2]``'s population (as many
    offspring), indices, rate, spread and re-evaluation."""
    p = ns.params
    return NSGA2(
        ns.space.lower,
        ns.space.upper,
        p.population,
        p.population,
        p.crossover_eta,
        p.mutation_eta,
        p.mutation_rate,
        p.sigma,
        p.reevaluate,
    )


def candidates_per_generation(ns: Settings) -> int:
    return algorithm(ns).candidates


def candidates_initial(ns: Settings) -> int:
    """Generation 0: X_seed and the rest of the first population."""
    return ns.params.population


def _samples(match_objectives):
    """(c, k, columns x replicas) from the matches' objectives (c, columns, replicas, k)."""
    c, cols, p, k = match_objectives.shape
    return jnp.moveaxis(jnp.asarray(match_objectives, jnp.float32), -1, 1).reshape(c, k, cols * p)


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(ns: Settings, key):
    """X_seed and draws around it; with a warm start, X_seed, the start and draws around the
    start."""
    seed = ns.space.x_seed
    if not ns.start:
        return init_ask(algorithm(ns), jax.random.split(key)[1], seed)
    first = init_ask(algorithm(ns), jax.random.split(key)[1], jnp.asarray(ns.start, jnp.float32))
    return jnp.concatenate([seed[None], first[:-1]])


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(ns: Settings, key, candidates, match_objectives) -> FrontState:
    s = init_tell(algorithm(ns), key, candidates, _samples(match_objectives))
    fitness = s.objectives.sum(-1)
    return FrontState(
        s,
        History.start(
            ns.generations, s.population, fitness, fitness[0], match_objectives[..., 0].size
        ),
    )


@functools.partial(jax.jit, static_argnums=0)
def ask(ns: Settings, s: FrontState):
    return step_ask(algorithm(ns), s.search)


@functools.partial(jax.jit, static_argnums=0)
def tell(ns: Settings, s: FrontState, candidates, match_objectives) -> FrontState:
    alg = algorithm(ns)
    samples = _samples(match_objectives)
    front = FrontState(step_tell(alg, s.search, candidates, samples), s.history)
    offspring = samples[: alg.offspring].mean(-1).sum(-1)
    history = s.history.record(
        front.generation,
        front.population,
        front.fitness,
        candidates[: alg.offspring],
        offspring,
        match_objectives[..., 0].size,
    )
    return FrontState(front.search, history)
