"""Team policies: the FEASO home team, the five opponents and two scripted test teams."""

from feaso_jax.teams.base import Team
from feaso_jax.teams.opponents import OPPONENTS
from feaso_jax.teams.scripted import CHASER, STATUE

TEAMS: dict[str, Team] = {t.name: t for t in (*OPPONENTS, CHASER, STATUE)}
"""Every team `feaso match --opponent` can play, by name (opponents first, in design.md §5 order)."""


def get_team(name: str) -> Team:
    try:
        return TEAMS[name]
    except KeyError:
        raise KeyError(f"unknown team {name!r}; choose from {', '.join(TEAMS)}") from None
