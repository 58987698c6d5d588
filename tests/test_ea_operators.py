"""The GA's operators (docs/design.md §7) with statistical assertions over many draws."""

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats as sps

from feaso_jax.ea import es
from feaso_jax.ea import operators as op
from feaso_jax.teams.home import KKBASE, LOWER, SPACE, UPPER

N_DRAWS = 20000


def test_rank_selection_follows_the_ranks():
    fitness = jnp.array([0.3, -1.0, 2.0, 0.9, 0.5])  # ranks 2, 1, 5, 4, 3
    probs = np.asarray(op.rank_probabilities(fitness), np.float64)
    np.testing.assert_allclose(probs, np.array([2, 1, 5, 4, 3]) / 15, rtol=1e-6)
    picks = np.asarray(op.select_parents(jax.random.PRNGKey(0), fitness, N_DRAWS))
    counts = np.bincount(picks, minlength=5)
    assert sps.chisquare(counts, counts.sum() * (probs / probs.sum())).pvalue > 1e-3
    assert counts[2] > counts[3] > counts[4] > counts[0] > counts[1]


def test_one_point_crossover_takes_each_side_from_one_parent():
    a, b = jnp.zeros(9), jnp.ones(9)
    keys = jax.random.split(jax.random.PRNGKey(1), 4000)
    c1, c2 = jax.vmap(op.one_point_crossover, in_axes=(0, None, None))(keys, a, b)
    c1, c2 = np.asarray(c1), np.asarray(c2)
    cuts = c1.sum(axis=1).astype(int)  # genes from b in child 1 = 9 - cut
    for x, y in zip(c1, c2):
        cut = int(np.argmax(x == 1)) if x.any() else 9
        assert np.all(x[:cut] == 0) and np.all(x[cut:] == 1)  # a's genes, then b's
        assert np.all(y == 1 - x)  # the other child is the complement
    # the cut is uniform over the 8 inner positions: never 0 or 9 genes swapped
    counts = np.bincount(cuts, minlength=10)
    assert counts[0] == 0 and counts[9] == 0
    assert sps.chisquare(counts[1:9]).pvalue > 1e-3


def test_crossover_pairs_consecutive_parents():
    parents = jnp.arange(4)[:, None] * jnp.ones((4, 9))
    kids = np.asarray(op.crossover_pairs(jax.random.PRNGKey(2), parents))
    assert set(np.unique(kids[:2])) <= {0.0, 1.0} and set(np.unique(kids[2:])) <= {2.0, 3.0}
    np.testing.assert_allclose(kids[0] + kids[1], 1.0)
    np.testing.assert_allclose(kids[2] + kids[3], 5.0)


def test_mutation_rate_and_sigma():
    x = jnp.broadcast_to(jnp.array([7.0, 7.0, 5.0, 5.0, 3.0, 3.0, 5.0, 4.0, 4.0]), (N_DRAWS, 9))
    y = np.asarray(op.mutate(jax.random.PRNGKey(3), SPACE, x, 0.3, 0.2))  # small sigma: the bounds never bite
    changed = y != np.asarray(x)
    rate = changed.mean()
    assert abs(rate - 0.3) < 4 * np.sqrt(0.3 * 0.7 / changed.size)
    steps = (y - np.asarray(x))[changed]
    assert abs(steps.std() - 0.2) < 0.005 and abs(steps.mean()) < 0.005
    assert sps.normaltest(steps).pvalue > 1e-3


def test_gaussian_mutations_of_the_seed_are_clipped_to_bounds():
    pop = np.asarray(op.gaussian_around(jax.random.PRNGKey(4), SPACE, KKBASE, N_DRAWS, 2.0))
    assert np.all(pop >= np.asarray(LOWER)) and np.all(pop <= np.asarray(UPPER))
    inside = (pop > np.asarray(LOWER) + 1e-6) & (pop < np.asarray(UPPER) - 1e-6)
    # away from the bounds the spread is sigma; the first gene (9 in [2, 15]) is rarely clipped
    g0 = pop[inside[:, 0], 0]
    assert abs(np.median(g0) - 9.0) < 0.05 and 1.8 < g0.std() < 2.05


def test_truncation_keeps_the_best():
    f = jnp.array([0.1, 3.0, -2.0, 3.0, 1.5, 0.7])
    np.testing.assert_array_equal(np.asarray(op.survivors(f, 3)), [1, 3, 4])  # ties in order


def test_es_fitness_shaping_is_centred_ranks():
    np.testing.assert_allclose(np.asarray(es.centred_ranks(jnp.array([5.0, -1.0, 2.0]))), [0.5, -0.5, 0.0])
