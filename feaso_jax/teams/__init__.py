"""Team policies: the scripted engine-test teams (more come with the FEASO home team)."""

from feaso_jax.teams.base import Team
from feaso_jax.teams.scripted import CHASER, STATUE

TEAMS: dict[str, Team] = {t.name: t for t in (CHASER, STATUE)}


def get_team(name: str) -> Team:
    try:
        return TEAMS[name]
    except KeyError:
        raise KeyError(f"unknown team {name!r}; choose from {', '.join(sorted(TEAMS))}") from None
