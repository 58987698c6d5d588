"""How the opponents attack: each plays a batch of matches against fixed home sides, and the
per-match statistics (docs/design.md §6) are reduced to one row per (opponent, home) pair.

The columns say how a team attacks, not only how well: passes (the ball moving between two
teammates at least ``stats.PASS_METRES`` apart), kicks, and the distance to goal of the kicks
that scored. Every home side plays the same keys, so KKRandom's row also tests, match by match,
whether the opponent punishes a random defence: the one-sided paired t-test of KKRandom's goals
against over KKBase's (an opponent "with teeth" punishes it at p < 0.01 on 500 matches).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats

from feaso_jax.engine import rollout
from feaso_jax.engine.policy import Team
from feaso_jax.teams import home_side

HOME_SIDES = {"statue": "statue", "KKBase": "base", "KKRandom": "random"}
"""The home sides of a profile: display name -> ``teams.home_side`` spec."""


def profile(
    engine, opponents: list[Team], sides=HOME_SIDES, matches=256, seconds=120.0, seed=0
) -> list[dict]:
    """One row per (opponent, home side): means per match of ``seconds`` game time, with the
    standard error of the goals against."""
    keys = rollout.match_keys(seed, jnp.arange(matches))
    rows = []
    for team in opponents:
        against = {}
        for side in sides:
            h, hp = home_side(HOME_SIDES[side], keys)
            st = jax.device_get(rollout.play_matches(engine, h, team, hp, (), keys, seconds))
            goals = st.goals[:, 1].astype(float)
            against[side] = goals
            scored = st.goals[:, 1].sum()
            rows.append(
                {
                    "opponent": team.name,
                    "home": side,
                    "matches": matches,
                    "seconds": seconds,
                    "goals_against": float(goals.mean()),
                    "goals_against_se": float(goals.std(ddof=1) / np.sqrt(matches))
                    if matches > 1
                    else None,
                    "goals_for": float(st.goals[:, 0].mean()),
                    "opponent_possession": float(
                        1.0 - np.mean(st.possession_home / np.maximum(st.cycles, 1))
                    ),
                    "opponent_kicks": float(st.kicks[:, 1].mean()),
                    "opponent_passes": float(st.passes[:, 1].mean()),
                    "scoring_distance_m": float(st.scoring_distance[:, 1].sum() / scored)
                    if scored
                    else None,
                    "p_more_than_kkbase": _more(goals, against.get("KKBase"))
                    if side == "KKRandom"
                    else None,
                }
            )
    return rows


def _more(goals, base) -> float | None:
    """One-sided paired p that ``goals`` (per match) exceed ``base`` on the same keys."""
    if base is None or len(goals) < 2:
        return None
    d = goals - base
    if not np.any(d != d[0]):
        return 0.0 if d[0] > 0 else 1.0
    return float(stats.ttest_rel(goals, base, alternative="greater").pvalue)


def markdown(rows: list[dict]) -> str:
    """The rows as the README's table."""
    head = (
        "| opponent | home | goals against | possession | kicks | passes | scoring distance (m) "
        "| p (more than KKBase) |"
    )
    lines = [head, "|" + " --- |" * 8]
    for r in rows:
        dist = "–" if r["scoring_distance_m"] is None else f"{r['scoring_distance_m']:.1f}"
        se = "" if r["goals_against_se"] is None else f" ± {r['goals_against_se']:.2f}"
        lines.append(
            f"| {r['opponent']} | {r['home']} | {r['goals_against']:.2f}{se} | "
            f"{100 * r['opponent_possession']:.0f} % | {r['opponent_kicks']:.1f} | "
            f"{r['opponent_passes']:.1f} | {dist} | {_p(r['p_more_than_kkbase'])} |"
        )
    return "\n".join(lines)


def _p(p) -> str:
    return "" if p is None else (f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}")
