"""The opponents (docs/design.md §5) and the "strategy matters" check of issue 3, on real matches."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats as sps

from feaso_jax.engine import rollout
from feaso_jax.engine.policy import mixture
from feaso_jax.teams import UnknownTeamError, get_team
from feaso_jax.teams.home import HOME, KKBASE, LOWER, SPACE, UPPER
from feaso_jax.teams.opponents import OPPONENTS, TRAINING_OPPONENT
from feaso_jax.teams.scripted import STATUE

BAD = jnp.array([15.0, 15.0, 10.0, 10.0, 0.5, 0.5, 10.0, 8.0, 8.0])
"""Defenders far upfield: midfielders on the halfway line, full backs 10 m out and tucked in
behind CD, CD 10 m from the ball, supporters 8 m away."""


def test_five_distinct_named_opponents():
    assert len(OPPONENTS) >= 5
    assert TRAINING_OPPONENT.name == "direct"
    assert len({t.name for t in OPPONENTS}) == len(OPPONENTS)
    assert all(get_team(t.name) is t and t.description for t in OPPONENTS)
    with pytest.raises(UnknownTeamError, match="unknown team 'rcss'"):
        get_team("rcss")


def test_bad_strategy_is_within_bounds():
    assert bool(jnp.all((BAD >= LOWER) & (BAD <= UPPER)))


@pytest.fixture(scope="module")
def against_statue(engine):
    """8 matches of 90 s of each opponent against the standing-still home team, in one batch
    (a ``Mixture`` plays exactly like its members: tests/test_evaluate.py)."""
    n, k = 8, len(OPPONENTS)
    keys = rollout.match_keys(7, jnp.arange(n * k))
    which = jnp.arange(n * k) % k
    st = jax.device_get(rollout.play_matches(engine, STATUE, mixture(OPPONENTS), jnp.zeros(n * k), which, keys, 90.0))
    return {team.name: jax.tree.map(lambda a: a[i::k], st) for i, team in enumerate(OPPONENTS)}


@pytest.mark.parametrize("name", [t.name for t in OPPONENTS])
def test_each_opponent_beats_a_standing_home_team(against_statue, name):
    st = against_statue[name]
    assert np.all(st.goals[:, 0] == 0)
    assert st.goals[:, 1].sum() >= 4, st.goals[:, 1]  # at least a goal every 180 s


def test_opponents_attack_differently(against_statue):
    passes = {n: st.passes[:, 1].mean() for n, st in against_statue.items()}
    kicks = {n: st.kicks[:, 1].mean() for n, st in against_statue.items()}
    # the passing team passes most and the swarm (everyone on the ball) hardly at all
    assert passes["passing"] == max(passes.values())
    assert passes["swarm"] == min(passes.values())
    assert passes["passing"] > 4 * max(passes["swarm"], 0.25)
    # the passing team needs many more kicks per goal than the direct attack
    per_goal = {n: kicks[n] / max(st.goals[:, 1].mean(), 1e-6) for n, st in against_statue.items()}
    assert per_goal["passing"] > 1.3 * per_goal["direct"]


def test_every_opponent_is_dangerous_and_punishes_a_random_defence(engine):
    """Issue 17: against every opponent KKBase concedes (at least 4 goals in 48 matches of 120 s;
    the GPU profile of docs/cli.md measures it on 500 matches of 300 s) and KKRandom, on the same
    keys, concedes more; over all opponents significantly more (one-sided paired p < 0.01). Against
    the training opponent a deliberately bad strategy (defenders far upfield) concedes more than
    KKBase too (issue 3), on 144 matches of their own (48 saw +41 % at p = 0.065: too few)."""
    n, n_bad, seconds, k = 48, 144, 120.0, len(OPPONENTS)
    which = jnp.tile(jnp.arange(k), n)  # match i against opponent i % k
    keys = rollout.match_keys(11, jnp.arange(n * k))
    bad_keys = rollout.match_keys(12, jnp.arange(n_bad))  # KKBase and the bad strategy against the training opponent
    strategies = jnp.concatenate([jnp.broadcast_to(KKBASE, (n * k + n_bad, 9)), SPACE.random(jax.random.PRNGKey(3), n * k),
                                  jnp.broadcast_to(BAD, (n_bad, 9))])
    st = jax.device_get(rollout.play_matches(engine, HOME, mixture(OPPONENTS), strategies,
                                             jnp.concatenate([which, jnp.zeros(n_bad, jnp.int32), which, jnp.zeros(n_bad, jnp.int32)]),
                                             jnp.concatenate([keys, bad_keys, keys, bad_keys]), seconds))
    against = st.goals[:, 1].astype(float)
    base, base_direct = against[: n * k], against[n * k: n * k + n_bad]
    rand, bad = against[n * k + n_bad: 2 * n * k + n_bad], against[2 * n * k + n_bad:]
    for i, team in enumerate(OPPONENTS):
        b, r = base[np.asarray(which) == i], rand[np.asarray(which) == i]
        print(f"{team.name}: KKBase {b.mean():.3f}, KKRandom {r.mean():.3f} goals per {seconds:g} s")
        assert b.sum() >= 4, team.name
        assert r.sum() > b.sum(), team.name
    p_random = sps.ttest_rel(rand, base, alternative="greater").pvalue
    p_bad = sps.ttest_rel(bad, base_direct, alternative="greater").pvalue
    print(f"all opponents: p = {p_random:.2g}; bad vs KKBase against direct: {bad.mean():.3f} vs {base_direct.mean():.3f} (p = {p_bad:.2g})")
    assert p_random < 0.01
    assert p_bad < 0.01
