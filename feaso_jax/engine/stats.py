"""Per-match statistics of the paper's fitness (section 4.3, Table 6), counted on the device.

One implementation serves the MJX engine (one ``count_cycle`` per decision step, inside the
jitted rollout) and the readers of real SimSpark / rcssserver logs (one per log frame), so a
strategy is scored by the same formulas on both. "Home" is the left team (docs/design.md §2).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import FIELD, REGION_NAMES, region_index
from feaso_jax.engine.vectors import norm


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
    passes: jax.Array  # (2,) int: the ball went from one player to a teammate >= PASS_METRES away
    scoring_distance: jax.Array  # (2,) float: sum over goals of the scoring kick's distance to goal, m
    invalid_decisions: jax.Array  # (2,) int: decision steps in which a team's policy gave a non-finite target or aim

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
            passes=z2,
            scoring_distance=jnp.zeros(2, jnp.float32),
            invalid_decisions=z2,
        )


PASS_METRES = 2.0
"""A change of the player on the ball counts as a pass when the ball travelled at least this far
between the two players' touches (closer hand-overs are scrambles, not passes)."""


def count_team(counts, team_mask, flag):
    """Add 1 to the team's entry of a (2,) counter where ``flag``."""
    return counts + jnp.stack([flag & ~team_mask, flag & team_mask]).astype(jnp.int32)


def count_pass(last_player, last_pos, passes, happened, player, where, team_of):
    """A player had the ball at ``where``: count a pass when it took it over from a teammate
    at least ``PASS_METRES`` away (``team_of``: each player's team, True for the right one).
    Returns (last player, spot, passes)."""
    is_pass = (
        happened
        & (last_player >= 0)
        & (player != last_player)
        & (team_of[player] == team_of[jnp.maximum(last_player, 0)])
        & (norm(where - last_pos) >= PASS_METRES)
    )
    passes = count_team(passes, team_of[player], is_pass)
    return jnp.where(happened, player, last_player), jnp.where(happened, where, last_pos), passes


def count_events(stats: MatchStats, mode, new_mode, time, kick_pos, field) -> MatchStats:
    """The referee's decision counted: goals (with the first goal against's time and the
    scoring kick's distance to the goal) and the kick-ins, corners and goal kicks awarded."""
    changed = new_mode != mode
    scored_right = changed & (new_mode == pm.GOAL_RIGHT)
    scored_left = changed & (new_mode == pm.GOAL_LEFT)
    to_goal = jnp.stack([norm(kick_pos[0] - jnp.array([field.half_length, 0.0])),
                         norm(kick_pos[1] + jnp.array([field.half_length, 0.0]))])

    def awarded(counts, left, right):
        return count_team(counts, new_mode == right, changed & pm.mode_in(new_mode, (left, right)))

    return dataclasses.replace(
        stats,
        goals=stats.goals + jnp.stack([scored_left, scored_right]).astype(jnp.int32),
        first_goal_against_s=jnp.where(scored_right & (stats.goals[1] == 0), time, stats.first_goal_against_s),
        scoring_distance=stats.scoring_distance + jnp.where(jnp.stack([scored_left, scored_right]), to_goal, 0.0),
        kick_ins=awarded(stats.kick_ins, pm.KICK_IN_LEFT, pm.KICK_IN_RIGHT),
        corners=awarded(stats.corners, pm.CORNER_KICK_LEFT, pm.CORNER_KICK_RIGHT),
        goal_kicks=awarded(stats.goal_kicks, pm.GOAL_KICK_LEFT, pm.GOAL_KICK_RIGHT),
    )


def count_cycle(stats: MatchStats, ball_xy, home_xy, away_xy, counted, edges=FIELD.region_edges) -> MatchStats:
    """Count one cycle (Table 6, lines 7-22): ball region and the nearest player's team.

    ``home_xy``/``away_xy``: (n, 2) player positions; ``counted``: False while the ball is dead
    (before kick-off, goal pause, game over), when nothing is counted.
    """
    d_home = jnp.min(norm(home_xy - ball_xy))
    d_away = jnp.min(norm(away_xy - ball_xy))
    c = jnp.asarray(counted, jnp.int32)
    region = jax.nn.one_hot(region_index(ball_xy[0], edges), 4, dtype=jnp.int32)
    return dataclasses.replace(
        stats,
        possession_home=stats.possession_home + c * (d_home <= d_away),
        cycles=stats.cycles + c,
        region_cycles=stats.region_cycles + c * region,
    )


def summaries(stats: MatchStats, cycle_seconds: float, params: "FitnessParams | None" = None) -> list[dict]:
    """A batch of matches' statistics as plain Python records (the `feaso match --json` rows)."""
    terms = fitness_terms(stats, params or FitnessParams())
    total = fitness_total(terms).tolist()
    terms = {k: v.tolist() for k, v in jax.device_get(terms).items()}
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
                "passes": pair("passes"),
                "mean_scoring_distance_m": {
                    side: (round(s["scoring_distance"][i][j] / s["goals"][i][j], 3) if s["goals"][i][j] else None)
                    for j, side in enumerate(("home", "opponent"))
                },
                "invalid_decisions": pair("invalid_decisions"),
                "fitness": total[i],
                "fitness_terms": {k: v[i] for k, v in terms.items()},
            }
        )
    return rows


def invalid_warning(stats: MatchStats, home: str, away: str) -> str | None:
    """A line for each side whose policy gave a non-finite target or aim (NaN, inf) in some
    decision steps of a batch of matches (those players stood where they were and did not kick,
    ``rollout._decide``), or None when every decision was a number: such matches are not the
    team's football, and their statistics say nothing of it."""
    steps = np.asarray(stats.invalid_decisions).reshape(-1, 2)
    lines = [f"{side} {name}: its policy gave non-finite targets or aims in {int(steps[:, j].sum())} decision steps of "
             f"{int((steps[:, j] > 0).sum())} of {len(steps)} matches, where its players stood still"
             for j, (side, name) in enumerate((("the home team", home), ("the opponent", away))) if steps[:, j].any()]
    return "; ".join(lines) or None


@dataclasses.dataclass(frozen=True)
class FitnessParams:
    """The paper's fitness (Eq. 4, Table 6) settings.

    ``penalty_fraction``: T_t as a fraction of T_c. The paper gives no value for its threshold
    ("more than delta cycles in the opponent half"); 0.5 penalises a match in which the ball
    spent more than half the counted time in the opponent's half.
    """

    penalty_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 <= self.penalty_fraction <= 1.0:
            raise ValueError(f"penalty_fraction must be in [0, 1], got {self.penalty_fraction}")


def fitness_terms(stats: MatchStats, params: FitnessParams = FitnessParams()) -> dict:
    """The four terms of f(x) (paper Eqs. 1-4, docs/design.md §6), batched over leading axes.

    ``out_of_danger`` is C_LR2 / (C_LR1 + C_LR2), and 1 when the ball never entered the home
    half. The penalty is 1 when C_RR1 + C_RR2 > T_t: the text's penalty, not Table 6's
    erratum (which sets it to -1 and then subtracts it).
    """
    goal_scored = (stats.goals[..., 0] - stats.goals[..., 1]).astype(jnp.float32)
    cycles = stats.cycles.astype(jnp.float32)
    possession = stats.possession_home / jnp.maximum(cycles, 1.0)
    lr1, lr2, rr2, rr1 = (stats.region_cycles[..., i].astype(jnp.float32) for i in range(4))
    home_half = lr1 + lr2
    out_of_danger = jnp.where(home_half > 0, lr2 / jnp.maximum(home_half, 1.0), 1.0)
    penalty = ((rr1 + rr2) > params.penalty_fraction * cycles).astype(jnp.float32)
    return {"goal_scored": goal_scored, "possession": possession, "out_of_danger": out_of_danger, "penalty": penalty}


def fitness_total(t: dict):
    """Eq. 4's sum of the terms of ``fitness_terms`` (per match, in the terms' own dtype)."""
    return t["goal_scored"] + t["possession"] + t["out_of_danger"] - t["penalty"]


def fitness(stats: MatchStats, params: FitnessParams = FitnessParams()):
    """f(x) = GoalScored + b_p + Avg C_outofdanger - penalty for each match (paper Eq. 4)."""
    return fitness_total(fitness_terms(stats, params))


def pfem_aggregate(f, axis=-1):
    """PFEM's aggregate of p replicas (paper Table 4): mean - sum((f_i - mean)^2) / p.

    That is the mean less the (population) variance: noisy candidates are marked down."""
    f = jnp.asarray(f, jnp.float32)
    mean = jnp.mean(f, axis=axis, keepdims=True)
    var = jnp.sum((f - mean) ** 2, axis=axis, keepdims=True) / f.shape[axis]
    return jnp.squeeze(mean - var, axis=axis)


MEASURES = {
    "goals_against": "goals against per match",
    "first_goal_against_s": "time of the first goal against, s (matches with one)",
    "possession_against": "possession against (nearest player is an opponent), fraction",
    "out_of_danger": "out-of-danger ratio C_LR2 / (C_LR1 + C_LR2)",
    "fitness": "fitness f(x) per match (Eq. 4)",
    "goals_for": "goals for per match",
    "goal_difference": "goal difference per match (goals for - goals against)",
    "points": "points per match: 3 a win, 1 a draw, 0 a loss",
}
"""The per-match measures a benchmark, a race and the generalisation benchmark report (docs/design.md
§6), each summarised by its mean and confidence interval."""


def per_match(stats, params: FitnessParams) -> dict[str, np.ndarray]:
    """Each measure of ``MEASURES`` per match (``nan`` first-goal time where none was scored)."""
    terms = {k: np.asarray(v, np.float64) for k, v in fitness_terms(stats, params).items()}
    first = np.asarray(stats.first_goal_against_s, np.float64)
    return {
        "goals_against": np.asarray(stats.goals[:, 1], np.float64),
        "first_goal_against_s": np.where(first >= 0, first, np.nan),
        "possession_against": 1.0 - terms["possession"],
        "out_of_danger": terms["out_of_danger"],
        "fitness": fitness_total(terms),
        "goals_for": np.asarray(stats.goals[:, 0], np.float64),
        "goal_difference": np.asarray(stats.goals[:, 0], np.float64) - np.asarray(stats.goals[:, 1], np.float64),
        "points": np.select([stats.goals[:, 0] > stats.goals[:, 1], stats.goals[:, 0] == stats.goals[:, 1]], [3.0, 1.0], 0.0),
    }


OBJECTIVES = {name: MEASURES[name] for name in ("goals_against", "goals_for", "goal_difference", "points", "fitness",
                                               "possession_against", "out_of_danger")}
"""The per-match measures (``MEASURES``) a multi-objective run (``[nsga2] objectives``) can be
told: the same names and values a benchmark and a front race report."""
MINIMISED = frozenset({"goals_against", "possession_against"})
"""The measures whose smaller value is the better (an optimizer is told them negated)."""


def objective_values(stats: MatchStats, names: tuple[str, ...], params: FitnessParams = FitnessParams()):
    """(..., len(names)) float32: each of ``OBJECTIVES`` ``names`` per match, in the sense an
    optimizer maximises (a minimised measure negated): ``per_match``'s values, jittable."""
    terms = fitness_terms(stats, params)
    home, away = stats.goals[..., 0].astype(jnp.float32), stats.goals[..., 1].astype(jnp.float32)
    values = {
        "goals_against": away,
        "goals_for": home,
        "goal_difference": home - away,
        "points": jnp.where(home > away, 3.0, jnp.where(home == away, 1.0, 0.0)),
        "fitness": fitness_total(terms),
        "possession_against": 1.0 - terms["possession"],
        "out_of_danger": terms["out_of_danger"],
    }
    return jnp.stack([-values[n] if n in MINIMISED else values[n] for n in names], axis=-1).astype(jnp.float32)
