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


def statistic(
    doc: str,
    shape: tuple = (),
    dtype=jnp.int32,
    initial: float = 0,
    summary=None,
    in_logs: bool = False,
):
    """An entry of the table of match statistics (the fields of ``MatchStats``): what it counts
    and in which unit (``doc``), its per-match shape and dtype, its value before kick-off, how a
    match's record shows it (``summary(s, i, cycle_seconds) -> {key: value}`` over the batch's
    host values ``s``; by default, for a (2,) per-team count, ``{name: {"home", "opponent"}}``),
    and whether a real match log determines it (``in_logs``: the keys ``feaso score`` reports).
    A new statistic is one such field plus its counter in the rollout."""
    return dataclasses.field(
        metadata={
            "doc": doc,
            "shape": shape,
            "dtype": dtype,
            "initial": initial,
            "summary": summary,
            "in_logs": in_logs,
        }
    )


def _first_goal(s, i, dt):
    first = s["first_goal_against_s"][i]
    return {"first_goal_against_s": None if first < 0 else round(first, 3)}


def _scoring_distance(s, i, dt):
    goals, total = s["goals"][i], s["scoring_distance"][i]
    return {
        "mean_scoring_distance_m": {
            side: (round(total[j] / goals[j], 3) if goals[j] else None)
            for j, side in enumerate(("home", "opponent"))
        }
    }


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class MatchStats:
    """One match's statistics (batched: a leading axis per batch dimension), counted on the
    device; each field is an entry of the statistics table (``statistic``)."""

    goals: jax.Array = statistic(
        "goals per team, [home (left), opponent (right)]",
        (2,),
        in_logs=True,
        summary=lambda s, i, dt: {"goals_for": s["goals"][i][0], "goals_against": s["goals"][i][1]},
    )
    first_goal_against_s: jax.Array = statistic(
        "game time of the first goal against, s; -1 when the opponent never scored",
        dtype=jnp.float32,
        initial=-1.0,
        summary=_first_goal,
        in_logs=True,
    )
    possession_home: jax.Array = statistic(
        "C_ph: counted cycles in which the nearest player is a home player (reported as a fraction "
        "of T_c)",
        summary=lambda s, i, dt: {
            "possession_home": s["possession_home"][i] / max(s["cycles"][i], 1)
        },
        in_logs=True,
    )
    region_cycles: jax.Array = statistic(
        "counted cycles with the ball in each strip, in REGION_NAMES order (reported in seconds)",
        (4,),
        in_logs=True,
        summary=lambda s, i, dt: {
            "ball_seconds_per_region": {
                n: round(c * dt, 3) for n, c in zip(REGION_NAMES, s["region_cycles"][i])
            }
        },
    )
    cycles: jax.Array = statistic(
        "T_c: counted cycles, the ball in play or at a restart (reported in seconds)",
        in_logs=True,
        summary=lambda s, i, dt: {"counted_seconds": round(s["cycles"][i] * dt, 3)},
    )
    kicks: jax.Array = statistic("kicks per team", (2,))
    kick_ins: jax.Array = statistic("kick-ins awarded per team", (2,))
    corners: jax.Array = statistic("corner kicks awarded per team", (2,))
    goal_kicks: jax.Array = statistic("goal kicks awarded per team", (2,))
    falls: jax.Array = statistic("falls per team", (2,))
    passes: jax.Array = statistic(
        "passes per team: the ball went from one player to a teammate >= PASS_METRES away", (2,)
    )
    scoring_distance: jax.Array = statistic(
        "sum over goals of the scoring kick's distance to goal, m, per team (reported as a mean "
        "per goal)",
        (2,),
        dtype=jnp.float32,
        summary=_scoring_distance,
    )
    invalid_decisions: jax.Array = statistic(
        "decision steps in which a team's policy gave a non-finite target or aim, per team", (2,)
    )

    @classmethod
    def zeros(cls):
        """One match's statistics before kick-off."""
        return cls(**{f.name: _before(f, jnp) for f in dataclasses.fields(cls)})


def _before(f, xp):
    """Statistic ``f``'s value before kick-off, an ``xp`` (jax.numpy or NumPy) array."""
    return xp.full(f.metadata["shape"], f.metadata["initial"], f.metadata["dtype"])


def log_fields(cls=MatchStats) -> tuple[str, ...]:
    """The keys of a match's record (``summaries``) that a real match log determines (the
    entries ``in_logs``), the fitness and its terms included."""
    fields = dataclasses.fields(cls)
    before = {f.name: [_before(f, np).tolist()] for f in fields}  # one match, on the host
    return (
        *(k for f in fields if f.metadata["in_logs"] for k in _summary(f)(before, 0, 1.0)),
        "fitness",
        "fitness_terms",
    )


def _summary(f):
    """How a match's record shows ``f``: its own ``summary``, or a (2,) count's home/opponent."""
    if f.metadata["summary"] is not None:
        return f.metadata["summary"]
    if tuple(f.metadata["shape"]) != (2,):
        raise TypeError(f"statistic {f.name!r} of shape {f.metadata['shape']} needs a summary")
    return lambda s, i, dt: {f.name: {"home": s[f.name][i][0], "opponent": s[f.name][i][1]}}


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
    to_goal = jnp.stack(
        [
            norm(kick_pos[0] - jnp.array([field.half_length, 0.0])),
            norm(kick_pos[1] + jnp.array([field.half_length, 0.0])),
        ]
    )

    def awarded(counts, left, right):
        return count_team(counts, new_mode == right, changed & pm.mode_in(new_mode, (left, right)))

    return dataclasses.replace(
        stats,
        goals=stats.goals + jnp.stack([scored_left, scored_right]).astype(jnp.int32),
        first_goal_against_s=jnp.where(
            scored_right & (stats.goals[1] == 0), time, stats.first_goal_against_s
        ),
        scoring_distance=stats.scoring_distance
        + jnp.where(jnp.stack([scored_left, scored_right]), to_goal, 0.0),
        kick_ins=awarded(stats.kick_ins, pm.KICK_IN_LEFT, pm.KICK_IN_RIGHT),
        corners=awarded(stats.corners, pm.CORNER_KICK_LEFT, pm.CORNER_KICK_RIGHT),
        goal_kicks=awarded(stats.goal_kicks, pm.GOAL_KICK_LEFT, pm.GOAL_KICK_RIGHT),
    )


def count_cycle(
    stats: MatchStats, ball_xy, home_xy, away_xy, counted, edges=FIELD.region_edges
) -> MatchStats:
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


def summaries(
    stats: MatchStats, cycle_seconds: float, params: "FitnessParams | None" = None
) -> list[dict]:
    """A batch of matches' statistics as plain Python records (the `feaso match --json` rows):
    each statistic as its table entry shows it, then the fitness and its terms."""
    terms = fitness_terms(stats, params or FitnessParams())
    total = fitness_total(terms).tolist()
    terms = {k: v.tolist() for k, v in jax.device_get(terms).items()}
    host = jax.device_get(stats)
    s = {f.name: np.asarray(getattr(host, f.name)).tolist() for f in dataclasses.fields(host)}
    shown = [_summary(f) for f in dataclasses.fields(host)]
    return [
        {
            **{k: v for summary in shown for k, v in summary(s, i, cycle_seconds).items()},
            "fitness": total[i],
            "fitness_terms": {k: v[i] for k, v in terms.items()},
        }
        for i in range(len(s["cycles"]))
    ]


def invalid_warning(stats: MatchStats, home: str, away: str) -> str | None:
    """A line for each side whose policy gave a non-finite target or aim (NaN, inf) in some
    decision steps of a batch of matches (those players stood where they were and did not kick,
    ``phases.decide``), or None when every decision was a number: such matches are not the
    team's football, and their statistics say nothing of it."""
    steps = np.asarray(stats.invalid_decisions).reshape(-1, 2)
    lines = [
        f"{side} {name}: its policy gave non-finite targets or aims in {int(steps[:, j].sum())} "
        f"decision steps of {int((steps[:, j] > 0).sum())} of {len(steps)} matches, where its "
        "players stood still"
        for j, (side, name) in enumerate((("the home team", home), ("the opponent", away)))
        if steps[:, j].any()
    ]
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
    return {
        "goal_scored": goal_scored,
        "possession": possession,
        "out_of_danger": out_of_danger,
        "penalty": penalty,
    }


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
