"""Per-match statistics of the paper's fitness (section 4.3, Table 6), counted on the device.

One implementation serves the MJX engine (one ``count_cycle`` per decision step, inside the
jitted rollout) and the readers of real SimSpark / rcssserver logs (one per log frame), so a
strategy is scored by the same formulas on both. "Home" is the left team (design.md §2).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from feaso_jax.field import FIELD, REGION_NAMES, region_index


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class MatchStats:
    goals: jax.Array  # (2,) int: [home (left), opponent (right)]
    first_goal_against_s: jax.Array  # float s of game time; -1 when the opponent never scored
    possession_home: jax.Array  # int C_ph: cycles in which the nearest player is a home player
    cycles: jax.Array  # int T_c: counted cycles (ball in play or at a restart)
    region_cycles: jax.Array  # (4,) int ball cycles per strip, in REGION_NAMES order
    kicks: jax.Array  # (2,) int kicks per team
    kick_ins: jax.Array  # (2,) int kick-ins awarded per team
    corners: jax.Array  # (2,) int corner kicks awarded per team
    goal_kicks: jax.Array  # (2,) int goal kicks awarded per team
    falls: jax.Array  # (2,) int falls per team

    @staticmethod
    def zeros() -> "MatchStats":
        z2 = jnp.zeros(2, jnp.int32)
        return MatchStats(
            goals=z2,
            first_goal_against_s=jnp.float32(-1.0),
            possession_home=jnp.int32(0),
            cycles=jnp.int32(0),
            region_cycles=jnp.zeros(4, jnp.int32),
            kicks=z2,
            kick_ins=z2,
            corners=z2,
            goal_kicks=z2,
            falls=z2,
        )


def count_cycle(stats: MatchStats, ball_xy, home_xy, away_xy, counted, edges=FIELD.region_edges) -> MatchStats:
    """Count one cycle (Table 6, lines 7-22): ball region and the nearest player's team.

    ``home_xy``/``away_xy``: (n, 2) player positions; ``counted``: False while the ball is dead
    (before kick-off, goal pause, game over), when nothing is counted.
    """
    d_home = jnp.min(jnp.linalg.norm(home_xy - ball_xy, axis=-1))
    d_away = jnp.min(jnp.linalg.norm(away_xy - ball_xy, axis=-1))
    c = jnp.asarray(counted, jnp.int32)
    region = jax.nn.one_hot(region_index(ball_xy[0], edges), 4, dtype=jnp.int32)
    return dataclasses.replace(
        stats,
        possession_home=stats.possession_home + c * (d_home <= d_away),
        cycles=stats.cycles + c,
        region_cycles=stats.region_cycles + c * region,
    )


def summaries(stats: MatchStats, cycle_seconds: float) -> list[dict]:
    """A batch of matches' statistics as plain Python records (the `feaso match --json` rows)."""
    s = {k: v.tolist() for k, v in dataclasses.asdict(jax.device_get(stats)).items()}
    rows = []
    for i in range(len(s["cycles"])):
        pair = lambda name: {"home": s[name][i][0], "opponent": s[name][i][1]}
        first = s["first_goal_against_s"][i]
        rows.append(
            {
                "goals_for": s["goals"][i][0],
                "goals_against": s["goals"][i][1],
                "first_goal_against_s": None if first < 0 else round(first, 3),
                "possession_home": s["possession_home"][i] / max(s["cycles"][i], 1),
                "ball_seconds_per_region": {
                    n: round(c * cycle_seconds, 3) for n, c in zip(REGION_NAMES, s["region_cycles"][i])
                },
                "counted_seconds": round(s["cycles"][i] * cycle_seconds, 3),
                "kicks": pair("kicks"),
                "kick_ins": pair("kick_ins"),
                "corners": pair("corners"),
                "goal_kicks": pair("goal_kicks"),
                "falls": pair("falls"),
            }
        )
    return rows
