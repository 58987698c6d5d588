"""Every fitness term (paper Eqs. 1-4, Table 6 with the erratum) on hand-made statistics."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax.engine.measures import per_match
from feaso_jax.engine.stats import (
    FitnessParams,
    MatchStats,
    count_cycle,
    count_team,
    fitness,
    fitness_terms,
    log_fields,
    pfem_aggregate,
    statistic,
    summaries,
)


def stats(goals=(0, 0), possession=0, regions=(0, 0, 0, 0)):
    return dataclasses.replace(
        MatchStats.zeros(),
        goals=jnp.array(goals, jnp.int32),
        possession_home=jnp.int32(possession),
        cycles=jnp.int32(sum(regions)),
        region_cycles=jnp.array(regions, jnp.int32),
    )


def test_terms_of_an_ordinary_match():
    s = stats(goals=(1, 3), possession=40, regions=(20, 30, 40, 10))
    t = {k: float(v) for k, v in fitness_terms(s).items()}
    assert t == pytest.approx({"goal_scored": -2.0, "possession": 0.4, "out_of_danger": 0.6, "penalty": 0.0})
    assert float(fitness(s)) == pytest.approx(-2 + 0.4 + 0.6)


def test_ball_never_in_the_home_half_counts_as_out_of_danger():
    t = fitness_terms(stats(possession=5, regions=(0, 0, 10, 0)))
    assert float(t["out_of_danger"]) == 1.0


def test_penalty_for_matches_spent_in_the_opponent_half():
    # 60 of 100 cycles in the right half > T_t = 0.5 x 100: penalised, and f is *reduced*
    s = stats(possession=50, regions=(10, 30, 40, 20))
    assert float(fitness_terms(s)["penalty"]) == 1.0
    assert float(fitness(s)) == pytest.approx(0 + 0.5 + 0.75 - 1.0)
    # exactly at the threshold: not more than T_t, no penalty
    assert float(fitness_terms(stats(regions=(20, 30, 40, 10)))["penalty"]) == 0.0
    assert float(fitness_terms(s, FitnessParams(penalty_fraction=0.7))["penalty"]) == 0.0


def test_zero_counted_cycles_is_finite():
    t = fitness_terms(stats())
    assert float(t["possession"]) == 0.0 and float(t["out_of_danger"]) == 1.0 and float(t["penalty"]) == 0.0


def test_batched_terms():
    s = stats(goals=(0, 1), possession=10, regions=(5, 5, 5, 5))
    batch = MatchStats(*[jnp.stack([getattr(s, f.name)] * 3) for f in dataclasses.fields(MatchStats)])
    np.testing.assert_allclose(fitness(batch), [float(fitness(s))] * 3)


def test_pfem_aggregation_by_hand():
    f = [0.5, 1.0, 1.5]
    mean = 1.0
    var = ((0.5 - mean) ** 2 + 0 + (1.5 - mean) ** 2) / 3
    assert float(pfem_aggregate(jnp.array(f))) == pytest.approx(mean - var)
    assert float(pfem_aggregate(jnp.array([0.7]))) == pytest.approx(0.7)  # one replica: no penalty
    rows = pfem_aggregate(jnp.array([[1.0, 1.0, 1.0], [0.0, 2.0, 1.0]]))
    np.testing.assert_allclose(rows, [1.0, 1.0 - 2.0 / 3.0], rtol=1e-6)


def test_count_cycle_nearest_player_and_region():
    s = MatchStats.zeros()
    home = jnp.array([[-10.0, 0.0], [0.0, 5.0]])
    away = jnp.array([[-8.0, 0.0]])
    s = count_cycle(s, jnp.array([-9.5, 0.0]), home, away, True)  # home nearer, LeftRegion1
    s = count_cycle(s, jnp.array([-8.2, 0.0]), home, away, True)  # away nearer, LeftRegion1
    s = count_cycle(s, jnp.array([-7.5, 0.0]), home, away, True)  # edge belongs to LeftRegion2
    s = count_cycle(s, jnp.array([9.0, 0.0]), home, away, False)  # not counted
    assert int(s.cycles) == 3 and int(s.possession_home) == 1
    assert s.region_cycles.tolist() == [2, 1, 0, 0]


def test_bad_penalty_fraction():
    with pytest.raises(ValueError, match="penalty_fraction"):
        FitnessParams(penalty_fraction=1.5)


def test_a_new_statistic_is_one_table_entry_plus_its_counter():
    """Adding a statistic (here headers per team, and shots that a log would show) is its
    entry in the table of ``MatchStats`` and the code that counts it: the value before
    kick-off, a match's record, the keys a log determines and every measure follow."""

    @jax.tree_util.register_dataclass
    @dataclasses.dataclass
    class WithHeaders(MatchStats):
        headers: jax.Array = statistic("headers per team", (2,))
        shots: jax.Array = statistic("shots per team", (2,), in_logs=True,
                                     summary=lambda s, i, dt: {"shots_for": s["shots"][i][0]})

    start = WithHeaders.zeros()
    assert start.headers.shape == (2,) and start.headers.dtype == jnp.int32 and float(start.first_goal_against_s) == -1.0
    flags = jnp.array([True, False, True, True])  # four touches, the last three by the right team
    right = jnp.array([False, True, True, True])
    counted = jax.lax.fori_loop(0, 4, lambda i, s: dataclasses.replace(s, headers=count_team(s.headers, right[i], flags[i])), start)
    counted = dataclasses.replace(counted, goals=jnp.array([1, 2], jnp.int32), shots=jnp.array([3, 5], jnp.int32))
    row = summaries(jax.tree.map(lambda a: a[None], counted), 0.1)[0]
    assert row["headers"] == {"home": 1, "opponent": 2} and row["shots_for"] == 3 and row["goals_against"] == 2
    assert log_fields(WithHeaders) == (*log_fields()[:-2], "shots_for", "fitness", "fitness_terms")
    assert "headers" not in log_fields(WithHeaders)
    measures = per_match(jax.tree.map(lambda a: a[None], counted), FitnessParams())
    assert measures["goal_difference"].tolist() == [-1.0] and measures["points"].tolist() == [0.0]

    @jax.tree_util.register_dataclass
    @dataclasses.dataclass
    class WithATotal(MatchStats):
        headers: jax.Array = statistic("headers of both teams")  # one number: no default record

    with pytest.raises(TypeError, match="'headers' of shape \\(\\) needs a summary"):
        summaries(jax.tree.map(lambda a: a[None], WithATotal.zeros()), 0.1)
