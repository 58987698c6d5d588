"""Team policies: the FEASO home team, the five opponents, the attack-style space and two
scripted test teams; a team file (``PATH.py:NAME``) or a strategy file (``PATH.json``) names a
team too."""

from feaso_jax.engine.policy import Team
from feaso_jax.teams.from_file import is_file_spec
from feaso_jax.teams.home import HOME
from feaso_jax.teams.registry import TEAMS, UnknownTeamError, code_team, team_index
from feaso_jax.teams.strategy import strategy_team

__all__ = [
    "TEAMS",
    "UnknownTeamError",
    "get_team",
    "home_side",
    "home_team",
    "is_file_spec",
    "names_team",
    "team_index",
]


def get_team(name: str) -> Team:
    """A built-in team by name, a team from a user's file (``path/to/file.py:NAME``,
    ``teams.from_file``) or a strategy file (``path/to/style.json``: its team playing that
    strategy, ``teams.strategy.strategy_team``); anything else is a ``UnknownTeamError``."""
    if name.endswith(".json") and name not in TEAMS:
        return strategy_team(name)
    return code_team(name, " or PATH.json for a strategy file")


def names_team(name: str) -> bool:
    """Whether ``name`` has the form of a team (built in, ``PATH.py:NAME`` or ``PATH.json``),
    before any file is read."""
    return name in TEAMS or is_file_spec(name) or name.endswith(".json")


def home_team(name: str) -> Team:
    """The team ``evaluation.home`` names: one that declares a strategy space to evolve."""
    team = get_team(name)
    if team.space is None:
        raise UnknownTeamError(
            f"team {name!r} declares no strategy space (Team(..., space=StrategySpace(...))), "
            "so it cannot be the evolved home team"
        )
    return team


def home_side(spec: str, keys, strategy=None, team: Team = HOME):
    """The home team and its per-match parameters for ``len(keys)`` matches.

    ``spec``: "base" (``team``'s seed; KKBase for the FEASO team), "random" (KKRandom: a new
    uniform draw in ``team``'s strategy space per match, from that match's own key), "file"
    with the ``strategy`` vector of a strategy file of ``team``, or the name of any team (which
    plays its own default parameters).
    """
    import jax
    import jax.numpy as jnp

    if names_team(spec):
        team = get_team(spec)
        if team.space is None:
            return team, ()
        x = team.default_params
    elif spec == "random":
        return team, jax.vmap(lambda k: team.space.random(jax.random.fold_in(k, 1), 1)[0])(keys)
    elif spec == "base":
        x = team.space.x_seed
    elif spec == "file" and strategy is not None:
        x = jnp.asarray(strategy, jnp.float32)
    else:
        raise ValueError(f"unknown home side {spec!r}")
    return team, jnp.broadcast_to(x, (keys.shape[0], x.shape[0]))
