"""The GA's operators (paper Tables 2, 3 and 8; docs/design.md §7) as small pure functions.

Genomes are strategy vectors (..., d) of the home team's strategy space (the nine distances
of Table 1 for the FEASO team); every operator that moves a genome clips it to the space's
box (``StrategySpace.clip``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from feaso_jax.engine.policy import StrategySpace


def gaussian_around(key, space: StrategySpace, centre, n: int, sigma: float):
    """``n`` Gaussian mutations of ``centre`` (every gene, std ``sigma``), clipped: the initial
    population and the random injections are drawn this way around X_seed."""
    noise = sigma * jax.random.normal(key, (n, centre.shape[-1]))
    return space.clip(centre + noise)


def rank_probabilities(fitness):
    """Linear rank selection: the worst of n has rank 1, the best rank n, and P(i) = rank_i /
    sum of ranks. Ties are ranked in population order."""
    n = fitness.shape[0]
    ranks = (
        jnp.empty(n)
        .at[jnp.argsort(fitness, stable=True)]
        .set(jnp.arange(1, n + 1, dtype=jnp.float32))
    )
    return ranks / jnp.sum(ranks)


def select_parents(key, fitness, r: int):
    """Indices of ``r`` parents drawn by rank, with replacement."""
    return jax.random.choice(
        key, fitness.shape[0], (r,), replace=True, p=rank_probabilities(fitness)
    )


def one_point_crossover(key, a, b):
    """Two children of parents ``a`` and ``b`` (d,): a cut c uniform in 1..d-1, then
    (a[:c] + b[c:], b[:c] + a[c:])."""
    d = a.shape[-1]
    cut = jax.random.randint(key, (), 1, d)
    left = jnp.arange(d) < cut
    return jnp.where(left, a, b), jnp.where(left, b, a)


def crossover_pairs(key, parents):
    """One-point crossover of consecutive parents (0, 1), (2, 3), ...: as many children."""
    r = parents.shape[0]
    a, b = parents[0::2], parents[1::2]
    c1, c2 = jax.vmap(one_point_crossover)(jax.random.split(key, r // 2), a, b)
    return jnp.stack([c1, c2], axis=1).reshape(r, -1)


def mutate(key, space: StrategySpace, genomes, rate: float, sigma: float):
    """Each gene gets N(0, sigma^2) noise with probability ``rate`` (k), then the bounds."""
    k_mask, k_noise = jax.random.split(key)
    mask = jax.random.bernoulli(k_mask, rate, genomes.shape)
    return space.clip(genomes + mask * sigma * jax.random.normal(k_noise, genomes.shape))


def survivors(fitness, n: int):
    """Truncation: indices of the ``n`` fittest, best first; ties keep population order."""
    return jnp.argsort(-fitness, stable=True)[:n]


def sbx_pairs(key, parents, lo, hi, eta: float):
    """Simulated binary crossover (Deb & Agrawal 1995) of consecutive parents (0, 1), (2, 3), ...
    (r, d) in the box [lo, hi]: each gene of a pair, with probability 1/2, is spread around the
    pair's mean by a factor beta whose distribution has index ``eta`` (large: children near their
    parents); as many children, clipped to the box."""
    a, b = parents[0::2], parents[1::2]
    k_u, k_on = jax.random.split(key)
    u = jax.random.uniform(k_u, a.shape)
    beta = jnp.where(
        u <= 0.5,
        (2.0 * u) ** (1.0 / (eta + 1.0)),
        (0.5 / jnp.maximum(1.0 - u, 1e-12)) ** (1.0 / (eta + 1.0)),
    )
    beta = jnp.where(jax.random.bernoulli(k_on, 0.5, a.shape), beta, 1.0)
    c1 = 0.5 * ((1.0 + beta) * a + (1.0 - beta) * b)
    c2 = 0.5 * ((1.0 - beta) * a + (1.0 + beta) * b)
    return jnp.clip(jnp.stack([c1, c2], axis=1).reshape(parents.shape), lo, hi)


def polynomial_mutation(key, genomes, lo, hi, rate: float, eta: float):
    """Polynomial mutation (Deb & Goyal 1996): each gene, with probability ``rate``, moves by
    delta x its range, delta in (-1, 1) with index ``eta`` (large: small moves); clipped."""
    k_on, k_u = jax.random.split(key)
    u = jax.random.uniform(k_u, genomes.shape)
    delta = jnp.where(
        u < 0.5,
        (2.0 * u) ** (1.0 / (eta + 1.0)) - 1.0,
        1.0 - (2.0 * (1.0 - u)) ** (1.0 / (eta + 1.0)),
    )
    moved = genomes + jax.random.bernoulli(k_on, rate, genomes.shape) * delta * (hi - lo)
    return jnp.clip(moved, lo, hi)
