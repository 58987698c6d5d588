"""The teams a name gives without reading a strategy file: the built-in teams by name, and team
files (``PATH.py:NAME``); their numbers in match keys. ``teams.get_team`` adds strategy files,
whose own ``team`` field is resolved here (a strategy file names a team with code)."""

from feaso_jax.engine.policy import Team
from feaso_jax.errors import UserError
from feaso_jax.teams.from_file import is_file_spec, key_index, load_team
from feaso_jax.teams.full import FULL
from feaso_jax.teams.home import HOME
from feaso_jax.teams.opponents import OPPONENTS
from feaso_jax.teams.scripted import CHASER, STATUE
from feaso_jax.teams.styles import STYLES

TEAMS: dict[str, Team] = {t.name: t for t in (*OPPONENTS, CHASER, STATUE, HOME, STYLES, FULL)}
"""Every built-in team by name (opponents first, in docs/design.md §5 order)."""

KEY_INDEX = {
    "direct": 0,
    "swarm": 1,
    "wings": 2,
    "passing": 3,
    "champion": 4,
    "chaser": 5,
    "statue": 6,
    "koalas": 7,
    "styles": 8,
    "koalas-full": 9,
}
"""Each built-in team's number in match keys (a benchmark's matches against it), by name: a
new team takes the next free number, and no team's matches change when another is added or
the list above is reordered."""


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
    raise UnknownTeamError(
        f"unknown team {name!r} (choose from {', '.join(TEAMS)}, PATH.py:NAME for a team "
        f"file{also})"
    )


def team_index(name: str) -> int:
    """A number that identifies the team in match keys: its ``KEY_INDEX``, or a stable number
    for a team file (or a strategy file) computed from its name."""
    return KEY_INDEX[name] if name in TEAMS else key_index(name)
