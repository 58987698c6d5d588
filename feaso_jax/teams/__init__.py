"""Team policies: the FEASO home team, the five opponents and two scripted test teams."""

from feaso_jax.engine.policy import Team
from feaso_jax.errors import UserError
from feaso_jax.teams.from_file import is_file_spec, key_index, load_team
from feaso_jax.teams.opponents import OPPONENTS
from feaso_jax.teams.scripted import CHASER, STATUE

TEAMS: dict[str, Team] = {t.name: t for t in (*OPPONENTS, CHASER, STATUE)}
"""Every team `feaso match --opponent` can play, by name (opponents first, in docs/design.md §5 order)."""


def get_team(name: str) -> Team:
    """A built-in team by name, or a team from a user's file (``path/to/file.py:NAME``,
    ``teams.from_file``); anything else is a ``UnknownTeamError``."""
    if name in TEAMS:
        return TEAMS[name]
    if is_file_spec(name):
        return load_team(name)
    raise UnknownTeamError(f"unknown team {name!r} (choose from {', '.join(TEAMS)}, or PATH.py:NAME for a team file)")


def team_index(name: str) -> int:
    """A number that identifies the team in match keys: its place in ``TEAMS``, or a stable
    number for a team file."""
    return list(TEAMS).index(name) if name in TEAMS else key_index(name)


class UnknownTeamError(UserError):
    """A team name that is neither built in nor a team file."""


def home_side(spec: str, keys, strategy=None):
    """The home team and its per-match parameters for ``len(keys)`` matches.

    ``spec``: "base" (KKBase), "random" (KKRandom: a new draw per match, from that match's own
    key), "file" with the ``strategy`` vector of a strategy file, or the name of a scripted team.
    """
    import jax
    import jax.numpy as jnp

    from feaso_jax.teams import home

    if spec in TEAMS or is_file_spec(spec):
        return get_team(spec), ()
    if spec == "random":
        return home.HOME, jax.vmap(lambda k: home.random_strategies(jax.random.fold_in(k, 1), 1)[0])(keys)
    if spec == "base":
        x = home.KKBASE
    elif spec == "file" and strategy is not None:
        x = jnp.asarray(strategy)
    else:
        raise ValueError(f"unknown home side {spec!r}")
    return home.HOME, jnp.broadcast_to(x, (keys.shape[0], x.shape[0]))
