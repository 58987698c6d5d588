"""Team policies: the FEASO home team, the five opponents, the attack-style space and two
scripted test teams; a team file (``PATH.py:NAME``) or a strategy file (``PATH.json``) names a
team too."""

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


def get_team(name: str) -> Team:
    """A built-in team by name, a team from a user's file (``path/to/file.py:NAME``,
    ``teams.from_file``) or a strategy file (``path/to/style.json``: its team playing that
    strategy, ``teams.strategy.strategy_team``); anything else is a ``UnknownTeamError``."""
    if name in TEAMS:
        return TEAMS[name]
    if is_file_spec(name):
        return load_team(name)
    if name.endswith(".json"):
        from feaso_jax.teams.strategy import strategy_team

        return strategy_team(name)
    raise UnknownTeamError(f"unknown team {name!r} (choose from {', '.join(TEAMS)}, PATH.py:NAME for a team file "
                           "or PATH.json for a strategy file)")


def team_index(name: str) -> int:
    """A number that identifies the team in match keys: its place in ``TEAMS``, or a stable
    number for a team file."""
    return list(TEAMS).index(name) if name in TEAMS else key_index(name)


def names_team(name: str) -> bool:
    """Whether ``name`` has the form of a team (built in, ``PATH.py:NAME`` or ``PATH.json``),
    before any file is read."""
    return name in TEAMS or is_file_spec(name) or name.endswith(".json")


class UnknownTeamError(UserError):
    """A team name that is neither built in nor a team file."""


def home_team(name: str) -> Team:
    """The team ``evaluation.home`` names: one that declares a strategy space to evolve."""
    team = get_team(name)
    if team.space is None:
        raise UnknownTeamError(f"team {name!r} declares no strategy space (Team(..., space=StrategySpace(...))), "
                               "so it cannot be the evolved home team")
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
