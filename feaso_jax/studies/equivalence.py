"""Do two engines play the same football? The same matches under each, statistic by statistic.

An engine variant that is meant to be faster only (another physics backend, an unrolled loop)
must leave the game as it was: KKBase against an opponent on the same match keys under both
engines, and every per-match statistic (goals each way, kicks, passes, possession, falls,
restarts, the fitness of Eq. 4) compared by a paired t-test on the per-match differences, with
Holm's correction over all of them (``significance``). The matches start equal and drift apart
(a last-bit difference grows over the chaos of a match), so the pairing removes the
kick-off's share of the noise and the test is stricter than two independent samples.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.engine.stats import FitnessParams, fitness_terms, fitness_total
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.studies import significance
from feaso_jax.teams import get_team, home_side

EQUIVALENCE_STREAM = 0xE9
"""First index of the keys of these matches, a stream apart from the EA's and the benchmark's."""


def per_match(stats, params: FitnessParams = FitnessParams()) -> dict[str, np.ndarray]:
    """The statistics compared, per match: both teams' goals, kicks, passes, falls and restarts
    awarded, the home possession fraction and the fitness."""
    terms = fitness_terms(stats, params)
    out = {
        "fitness": np.asarray(fitness_total(terms), np.float64),
        "possession_home": np.asarray(terms["possession"], np.float64),
    }
    for name in ("goals", "kicks", "passes", "falls", "kick_ins", "corners", "goal_kicks"):
        v = np.asarray(getattr(stats, name), np.float64)
        out[f"{name}_home"], out[f"{name}_opponent"] = v[:, 0], v[:, 1]
    return out


def play(engine, opponent: str, matches: int, seconds: float, seed: int, batch_size: int = 0):
    """KKBase against ``opponent`` on ``matches`` keys of this study's stream. Returns
    (per-match statistics, seconds of play after the compile)."""
    keys = rollout.match_keys(seed, EQUIVALENCE_STREAM, np.arange(matches))
    home, hp = home_side("base", keys)
    stats, _, play_s = play_batches(
        engine, home, get_team(opponent), hp, (), keys, seconds, batch_size
    )
    return per_match(stats), play_s


def compare(a: dict, b: dict, alpha: float = 0.01) -> dict:
    """Statistic by statistic, b's mean minus a's with its paired confidence interval and the
    paired test's p, Holm-corrected over the statistics; ``same`` is true when no difference is
    significant at ``alpha`` after the correction."""
    rows = {}
    for name in a:
        c = significance.compare(b[name], a[name])
        rows[name] = {
            "a": float(np.mean(a[name])),
            "b": float(np.mean(b[name])),
            "difference": c["mean_difference"],
            "low": c["difference_low"],
            "high": c["difference_high"],
            "p": c["paired"]["p"],
        }
    for row, p in zip(rows.values(), significance.holm([r["p"] for r in rows.values()])):
        row["p_holm"] = float(p)
    return {
        "statistics": rows,
        "alpha": alpha,
        "same": all(not (r["p_holm"] < alpha) for r in rows.values()),
    }
