"""The per-match measures that benchmarks, races and multi-objective runs report or select on
(goals against and for, goal difference, points, Eq. 4's fitness, ...), each computed from a
batch of ``engine.stats.MatchStats`` by one formula for NumPy and for jax.numpy, and the names
of multi-objective runs' objectives (a measure, or a measure restricted to one opponent)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine.stats import FitnessParams, MatchStats, fitness_terms, fitness_total


@dataclasses.dataclass(frozen=True)
class Measure:
    """One per-match measure that benchmarks, races and multi-objective runs report or select
    on: what it means (a table's column), whether the smaller value is the better, whether an
    optimizer can be told it (``[nsga2] objectives``), and ``value(stats, terms, xp)``: its value
    per match from a batch of ``MatchStats`` and ``fitness_terms`` with the array module ``xp``
    (NumPy for a report, jax.numpy inside a jitted step), so each formula is written once."""

    description: str
    value: Callable
    minimised: bool = False
    objective: bool = True

    def maximised(self, value):
        """``value`` in the sense an optimizer maximises: negated where smaller is better."""
        return -value if self.minimised else value


def _points(stats, terms, xp):
    home, away = stats.goals[..., 0], stats.goals[..., 1]
    return xp.where(home > away, 3.0, xp.where(home == away, 1.0, 0.0))


MEASURES = {
    "goals_against": Measure(
        "goals against per match", lambda s, t, xp: s.goals[..., 1], minimised=True
    ),
    "first_goal_against_s": Measure(
        "time of the first goal against, s (matches with one)",
        lambda s, t, xp: xp.where(s.first_goal_against_s >= 0, s.first_goal_against_s, xp.nan),
        objective=False,
    ),
    "possession_against": Measure(
        "possession against (nearest player is an opponent), fraction",
        lambda s, t, xp: 1.0 - t["possession"],
        minimised=True,
    ),
    "out_of_danger": Measure(
        "out-of-danger ratio C_LR2 / (C_LR1 + C_LR2)", lambda s, t, xp: t["out_of_danger"]
    ),
    "fitness": Measure("fitness f(x) per match (Eq. 4)", lambda s, t, xp: fitness_total(t)),
    "goals_for": Measure("goals for per match", lambda s, t, xp: s.goals[..., 0]),
    "goal_difference": Measure(
        "goal difference per match (goals for - goals against)",
        lambda s, t, xp: s.goals[..., 0] - s.goals[..., 1],
    ),
    "points": Measure("points per match: 3 a win, 1 a draw, 0 a loss", _points),
}
"""The per-match measures (docs/design.md §6): a benchmark, a race and the generalisation
benchmark report each by its mean and confidence interval; a multi-objective run selects on
those marked ``objective``. A new measure is one entry here."""

FRONT_MEASURES = ("goals_against", "goals_for", "goal_difference", "points", "fitness")
"""What a multi-objective run's front race reports per contestant, each a mean per match, and so
what its pick can aim at (``race.front_aim``)."""
OBJECTIVES = {name: m.description for name, m in MEASURES.items() if m.objective}
"""The measures a multi-objective run (``[nsga2] objectives``) can be told."""


def split_objective(name: str) -> tuple[str, str]:
    """An objective's measure and the opponent it is restricted to: "goals_against@wings" is
    the goals against in the matches against ``wings`` alone, ("goals_against", "wings"); a plain
    measure name is the mean over every opponent, (name, "")."""
    measure, _, opponent = name.partition("@")
    return measure, opponent


def measure_of(name: str) -> Measure:
    """The ``MEASURES`` entry of a measure or of an objective restricted to one opponent."""
    return MEASURES[split_objective(name)[0]]


def describe(name: str) -> str:
    """A table's words for a measure or an objective restricted to one opponent."""
    measure, opponent = split_objective(name)
    return MEASURES[measure].description + (f" against {opponent}" if opponent else "")


def per_match(stats, params: FitnessParams) -> dict[str, np.ndarray]:
    """Each of ``MEASURES`` per match, float64 NumPy (``nan`` first-goal time where none was
    scored)."""
    stats = jax.device_get(stats)
    terms = {k: np.asarray(v, np.float64) for k, v in fitness_terms(stats, params).items()}
    return {name: np.asarray(m.value(stats, terms, np), np.float64) for name, m in MEASURES.items()}


def objective_values(
    stats: MatchStats, names: tuple[str, ...], params: FitnessParams = FitnessParams()
):
    """(..., len(names)) float32: each of ``OBJECTIVES`` ``names`` per match, in the sense an
    optimizer maximises (a minimised measure negated): ``per_match``'s values, jittable. A name
    restricted to an opponent ("goals_against@wings") gives its measure in every match here:
    keeping only that opponent's matches is the caller's (``evaluation.pfem``)."""
    terms = fitness_terms(stats, params)
    chosen = [measure_of(n) for n in names]
    return jnp.stack(
        [m.maximised(m.value(stats, terms, jnp).astype(jnp.float32)) for m in chosen], axis=-1
    )
