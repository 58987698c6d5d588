"""The README's headline claims, re-run at reduced scale on fresh match keys (a seed no benchmark
of the docs used): each shipped strategy against KKBase on the opponents where the README says
it wins, paired on the same matches; the ball backend against MJX's pipeline on 300 s matches.
Slow (``python -m pytest -m slow tests/test_claims.py``, 4 min 20 s on the 2-core CPU): a
claim that does not hold on new matches fails here."""

import numpy as np
import pytest

import feaso_jax
from feaso_jax.studies import significance

SEED = 20_261_218
"""Fresh keys: no result in the docs was measured on this seed."""
MATCHES, SECONDS = 300, 300.0

CLAIMS = [
    # (strategy, opponent, measure, sign of strategy - KKBase that the README claims)
    ("robust-direct", "direct", "goals_against", -1),
    ("robust-direct", "champion", "goals_against", -1),
    ("robust-direct-wings", "direct", "goals_against", -1),
    ("robust-direct-wings", "champion", "goals_against", -1),
    ("robust-direct-wings", "swarm", "goals_against", -1),
    ("robust-general", "direct", "goals_against", -1),
    ("robust-general", "swarm", "goals_against", -1),
    ("robust-general", "champion", "goals_against", -1),
    ("robust-general-shallow", "swarm", "goals_against", -1),
    ("robust-general-shallow", "champion", "goals_against", -1),
    ("full-general", "swarm", "goal_difference", +1),
    ("full-general", "champion", "goal_difference", +1),
]
"""Claims whose effect (0.18 to 1.2 goals per match in the README) a paired test on 300 matches
sees at p < 0.01; the README's smaller or not significant differences are not claims."""

_kkbase = {}


def _played(home: str, opponent: str):
    if home == "base" and opponent in _kkbase:
        return _kkbase[opponent]
    out = feaso_jax.play(home, opponent, MATCHES, SECONDS, SEED)
    if home == "base":
        _kkbase[opponent] = out
    return out


@pytest.mark.slow
@pytest.mark.parametrize("strategy, opponent, measure, sign", CLAIMS)
def test_a_shipped_strategy_beats_kkbase_where_the_readme_says(strategy, opponent, measure, sign):
    feaso_jax.configure_cpu()
    ours, base = _played(strategy, opponent)[measure], _played("base", opponent)[measure]
    test = significance.compare(ours, base)
    assert sign * test["mean_difference"] > 0 and test["paired"]["p"] < 0.01, (strategy, opponent, measure, test)


@pytest.mark.slow
def test_the_ball_backend_plays_mjx_football_on_300_s_matches():
    """engine.md's equivalence at a tenth of its scale: KKBase against direct, 128 matches of
    300 s on the same keys with each backend; the goals against differ by less than their paired
    CI half-width and not significantly."""
    feaso_jax.configure_cpu()
    ball = feaso_jax.play("base", "direct", 128, SECONDS, SEED, physics="ball")["goals_against"]
    mjx = feaso_jax.play("base", "direct", 128, SECONDS, SEED, physics="mjx")["goals_against"]
    test = significance.compare(ball, mjx)
    assert test["paired"]["p"] > 0.05 or np.isnan(test["paired"]["p"]), test
    assert abs(test["mean_difference"]) < 0.15, test
