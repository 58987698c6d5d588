"""Multi-objective selection (``ea.pareto``) against pymoo's reference implementation, and NSGA-II
(``ea.nsga2``) on a known bi-objective test problem, jitted, with no football."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pymoo.indicators.hv import HV
from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
from pymoo.problems import get_problem
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from feaso_jax.ea import nsga2, pareto


def _points(seed, n, k):
    rng = np.random.default_rng(seed)
    F = rng.random((n, k))
    if seed % 2:  # clustered fronts: many ranks
        F = np.round(F * 6) / 6 + 1e-3 * rng.random((n, k))
    return F


@pytest.mark.parametrize("seed,n,k", [(0, 40, 2), (1, 60, 2), (2, 50, 3), (3, 80, 3), (4, 30, 4), (5, 1, 2), (6, 2, 3)])
def test_ranks_and_crowding_match_pymoo(seed, n, k):
    F = _points(seed, n, k)
    rank = np.asarray(jax.jit(pareto.ranks)(F))
    # pymoo minimises: our points are maximised, so it sorts -F
    _, want = NonDominatedSorting().do(-F, return_rank=True)
    np.testing.assert_array_equal(rank, want)
    crowd = np.asarray(jax.jit(pareto.crowding)(F, rank))
    for r in np.unique(rank):
        members = np.flatnonzero(rank == r)
        if len(members) == 1:  # a front of one is its own extreme (pymoo gives 0)
            assert crowd[members[0]] == np.inf
            continue
        ref = calc_crowding_distance(-F[members], filter_out_duplicates=False) * k  # pymoo averages over the objectives, Deb sums
        np.testing.assert_allclose(crowd[members], ref, rtol=1e-5, atol=1e-6)
    # the survivors: whole fronts in rank order, the last front cut by crowding
    o = np.asarray(pareto.order(F))
    assert sorted(o.tolist()) == list(range(n))
    assert np.all(np.diff(rank[o]) >= 0)
    assert pareto.front_mask(F).tolist() == (rank == 0).tolist()


@pytest.mark.parametrize("seed,n,k", [(0, 12, 2), (1, 25, 2), (2, 15, 3), (3, 10, 4)])
def test_hypervolume_matches_pymoo(seed, n, k):
    F = _points(seed, n, k)
    ref = np.full(k, 0.1)
    want = HV(ref_point=-ref)(-F)
    assert pareto.hypervolume(F, ref) == pytest.approx(want, rel=1e-9)
    assert pareto.hypervolume(F[:1], np.ones(k)) == 0.0  # no point dominates the reference


def test_hypervolume_of_known_fronts():
    assert pareto.hypervolume([[1.0, 2.0], [2.0, 1.0]], [0.0, 0.0]) == pytest.approx(3.0)
    assert pareto.hypervolume([[1.0, 1.0, 1.0]], [0.0, 0.0, 0.0]) == pytest.approx(1.0)
    assert pareto.hypervolume([[2.0, 2.0], [1.0, 1.0]], [0.0, 0.0]) == pytest.approx(4.0)  # a dominated point adds nothing


def test_nans_count_as_the_worst_value():
    F = np.array([[1.0, 1.0], [np.nan, 2.0], [0.5, 0.5]])
    assert np.asarray(pareto.ranks(F)).tolist() == [0, 0, 1]


def _zdt1(x):
    """ZDT1, two objectives to minimise; returned negated (maximised)."""
    f1 = x[:, 0]
    g = 1.0 + 9.0 * jnp.mean(x[:, 1:], axis=1)
    return -jnp.stack([f1, g * (1.0 - jnp.sqrt(f1 / g))], axis=1)


def test_nsga2_recovers_the_zdt1_front():
    d = 12
    alg = nsga2.NSGA2(lower=(0.0,) * d, upper=(1.0,) * d, population=40, offspring=40, init_sigma=0.5, reevaluate=False)
    key = jax.random.PRNGKey(0)
    x = nsga2.init_ask(alg, key, jnp.full(d, 0.5))
    state = nsga2.init_tell(alg, key, x, _zdt1(x)[:, :, None])

    @jax.jit
    def generation(s, _):
        c = nsga2.step_ask(alg, s)
        return nsga2.step_tell(alg, s, c, _zdt1(c)[:, :, None]), None

    state, _ = jax.lax.scan(generation, state, None, length=400)
    F = -np.asarray(state.objectives)
    true_front = get_problem("zdt1", n_var=d).pareto_front()
    # every point near the true front f2 = 1 - sqrt(f1) (most on it), and the front covered from end to end
    gaps = F[:, 1] - (1.0 - np.sqrt(F[:, 0]))
    assert gaps.min() > -1e-6 and gaps.max() < 0.05 and np.median(gaps) < 0.005, gaps
    assert F[:, 0].min() < 0.02 and F[:, 0].max() > 0.95
    hv = HV(ref_point=np.array([1.1, 1.1]))
    assert hv(F) > 0.97 * hv(true_front)


def test_nsga2_pools_a_survivors_samples():
    """With re-evaluation a survivor's estimate is the mean of every sample it has played."""
    alg = nsga2.NSGA2(lower=(0.0, 0.0), upper=(1.0, 1.0), population=4, offspring=4)
    key = jax.random.PRNGKey(1)
    x = nsga2.init_ask(alg, key, jnp.full(2, 0.5))
    s = nsga2.init_tell(alg, key, x, jnp.ones((4, 2, 3)))
    c = nsga2.step_ask(alg, s)
    assert c.shape == (8, 2)
    np.testing.assert_array_equal(c[4:], s.population)
    samples = jnp.concatenate([jnp.full((4, 2, 3), -5.0), jnp.full((4, 2, 3), 3.0)])  # offspring worse: survivors stay
    s2 = nsga2.step_tell(alg, s, c, samples)
    np.testing.assert_array_equal(s2.count, np.full(4, 6.0))
    np.testing.assert_allclose(s2.objectives, np.full((4, 2), 2.0))  # (3 x 1 + 3 x 3) / 6
    assert int(s2.generation) == 1
