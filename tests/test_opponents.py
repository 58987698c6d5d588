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
    assert per_goal["passing"] > 1.5 * per_goal["direct"]


def test_strategy_matters_against_the_training_opponent(engine):
    """Issue 3: over 120 matches each, KKBase concedes significantly fewer goals than KKRandom,
    and a deliberately bad strategy (defenders far upfield) concedes more than KKBase."""
    n, seconds = 120, 120.0
    keys = rollout.match_keys(11, jnp.arange(3 * n))
    strategies = jnp.concatenate(
        [jnp.broadcast_to(KKBASE, (n, 9)), SPACE.random(jax.random.PRNGKey(3), n), jnp.broadcast_to(BAD, (n, 9))]
    )
    st = jax.device_get(rollout.play_matches(engine, HOME, TRAINING_OPPONENT, strategies, jnp.zeros(3 * n), keys, seconds))
    against = st.goals[:, 1].reshape(3, n)
    base, rand, bad = against
    p_random = sps.ttest_ind(base, rand, equal_var=False, alternative="less").pvalue
    p_bad = sps.ttest_ind(base, bad, equal_var=False, alternative="less").pvalue
    print(f"goals against per {seconds:g} s: KKBase {base.mean():.3f}, KKRandom {rand.mean():.3f} (p={p_random:.2g}), bad {bad.mean():.3f} (p={p_bad:.2g})")
    assert p_random < 0.01
    assert p_bad < 0.01
