"""The teams a name gives without reading a strategy file: the built-in teams by name, and team
files (``PATH.py:NAME``); their numbers in match keys. ``teams.get_team`` adds strategy files,
whose own ``team`` field is resolved here (a strategy file names a team with code)."""

from feaso_jax.engine.policy import Team
from feaso_jax.errors import UserError
from feaso_jax.teams.from_file import is_file_spec, key_index, load_team
from feaso_jax.teams.home import HOME
from feaso_jax.teams.opponents import OPPONENTS
from feaso_jax.teams.scripted import CHASER, STATUE
from feaso_jax.teams.styles import STYLES

TEAMS: dict[str, Team] = {t.name: t for t in (*OPPONENTS, CHASER, STATUE, HOME, STYLES)}
"""Every built-in team by name (opponents first, in docs/design.md §5 order; the order numbers
the teams in match keys, so a new team goes last)."""


class UnknownTeamError(UserError):
    """A team name that is neither built in nor a team file."""


def code_team(name: str, also: str = "") -> Team:
    """The built-in team ``name`` or the team of the team file ``path/to/file.py:NAME``
    (``teams.from_file``); anything else is an ``UnknownTeamError`` (``also``: the other forms
    the caller accepts, for its message)."""
    if name in TEAMS:
        return TEAMS[name]
    if is_file_spec(name):
        return load_team(name)
    raise UnknownTeamError(f"unknown team {name!r} (choose from {', '.join(TEAMS)}, PATH.py:NAME for a team file{also})")


def team_index(name: str) -> int:
    """A number that identifies the team in match keys: its place in ``TEAMS``, or a stable
    number for a team file."""
    return list(TEAMS).index(name) if name in TEAMS else key_index(name)
