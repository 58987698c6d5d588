"""Strategy files: JSON objects that name their team and give each of its strategy parameters.

    {"team": "koalas", "lm_x": 9.0, "rm_x": 9.0, "ld_x": 4.0, "rd_x": 4.0, "ld_dy": 3.0,
     "rd_dy": 3.0, "cd_ball": 3.0, "ls_ball": 3.0, "rs_ball": 3.0}

``team`` is a built-in team or a team file ``PATH.py:NAME`` that declares a strategy space
(``engine.policy.StrategySpace``); a file without it belongs to the FEASO team (``koalas``, the
nine distances of Table 1 in metres, docs/design.md §4). ``load_strategy`` checks the names and
bounds against the team's space and refuses anything else with one line naming the file and
the field.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
from pathlib import Path

import numpy as np

from feaso_jax import shipped, userfiles
from feaso_jax.engine.policy import StrategySpace, Team
from feaso_jax.errors import UserError
from feaso_jax.files import atomic_write
from feaso_jax.teams.home import HOME
from feaso_jax.teams.registry import code_team
from feaso_jax.userfiles import FLOAT32_MAX

TEAM_FIELD = "team"


class StrategyFileError(UserError):
    """A strategy file that cannot be used; the message is one line for the user."""


@dataclasses.dataclass(frozen=True, eq=False)
class Strategy:
    """A strategy vector ``x`` (d,) of ``team``'s strategy space."""

    team: Team
    x: np.ndarray


def load_strategy(path: str | os.PathLike) -> Strategy:
    """The strategy in ``path``, checked against the strategy space of the team it names."""
    path = Path(path)
    text = userfiles.read_text(path, "strategy file", StrategyFileError)
    try:
        data = json.loads(text, object_pairs_hook=_unique_keys(path))
    except json.JSONDecodeError as e:
        raise StrategyFileError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from None
    except RecursionError:
        raise StrategyFileError(f"{path}: nested too deeply to be a strategy file") from None
    except StrategyFileError:
        raise  # a field given twice (_unique_keys)
    except ValueError:  # a number of more than 4 300 digits
        raise StrategyFileError(f"{path}: holds a number too long to read") from None
    if not isinstance(data, dict):
        raise StrategyFileError(
            f"{path}: expected a JSON object with a team and its strategy parameters"
        )
    name = data.pop(TEAM_FIELD, HOME.name)
    if not isinstance(name, str):
        raise StrategyFileError(
            f"{path}: field {TEAM_FIELD!r}: expected a team name, got {json.dumps(name)}"
        )
    try:
        owner = code_team(name)
    except UserError as e:
        raise StrategyFileError(f"{path}: field {TEAM_FIELD!r}: {e}") from None
    if owner.space is None:
        raise StrategyFileError(f"{path}: team {name!r} declares no strategy space")
    return Strategy(owner, _vector(path, data, owner.space))


def named_strategy(text: str) -> tuple[Path, Strategy, Path | None]:
    """(its file, the ``Strategy``, the run directory whose best.json it is or None) of a strategy
    file, a run directory or a shipped strategy's name (``shipped``)."""
    path = shipped.resolve(str(text), "strategy")
    run_dir = path if path.is_dir() else None
    file = path / "best.json" if run_dir else path
    return file, load_strategy(file), run_dir


def vector_for(strategy: Strategy, team: Team, what: str) -> np.ndarray:
    """``strategy`` as a vector of ``team``'s space: its own, or for ``koalas-full`` a ``koalas``
    strategy with KKBase's attack (``teams.full.with_attack``); ``what`` names it in the error."""
    from feaso_jax.teams.full import FULL, with_attack

    if strategy.team.name == team.name:
        return strategy.x
    if team is FULL and strategy.team is HOME:
        return np.asarray(with_attack(strategy.x), np.float32)
    raise StrategyFileError(
        f"{what}: a strategy of team {strategy.team.name!r}, not of {team.name!r}"
    )


def _vector(path: Path, data: dict, space: StrategySpace) -> np.ndarray:
    unknown = sorted(set(data) - set(space.names))
    if unknown:
        raise StrategyFileError(
            f"{path}: field {unknown[0]!r}: unknown (expected {', '.join(space.names)})"
        )
    x = []
    for name, lo, hi, unit in zip(space.names, space.lower, space.upper, space.units):
        if name not in data:
            raise StrategyFileError(f"{path}: field {name!r}: missing")
        v = data[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise StrategyFileError(
                f"{path}: field {name!r}: expected a number ({unit}), got {json.dumps(v)}"
            )
        # the bounds are float32 (0.3 is a little above 0.3)
        if not lo <= (float(np.float32(v)) if abs(v) <= FLOAT32_MAX else v) <= hi:
            raise StrategyFileError(
                f"{path}: field {name!r}: {v} is outside the bounds [{lo:g}, {hi:g}] {unit}"
            )
        x.append(float(v))
    return np.array(x, np.float32)


def _unique_keys(path):
    """A JSON object hook that refuses a field given twice (JSON would silently keep the last)."""

    def hook(pairs):
        seen = set()
        for k, _ in pairs:
            if k in seen:
                raise StrategyFileError(f"{path}: field {k!r}: given twice")
            seen.add(k)
        return dict(pairs)

    return hook


def strategy_team(path: str) -> Team:
    """The team of the strategy file ``path`` playing that strategy, as a fixed team (no space:
    a style of ``styles`` is an opponent, a koalas strategy an away side), named ``path``; the
    same object while the file is unchanged (a team keys the compiled match kernels)."""
    strategy = load_strategy(path)
    return _fixed(path, strategy.team, strategy.x.tobytes())


@functools.lru_cache(maxsize=256)
def _fixed(path: str, team: Team, x: bytes) -> Team:
    vector = np.frombuffer(x, np.float32).copy()
    return dataclasses.replace(
        team,
        name=path,
        description=f"{team.name} playing {path}",
        default_params=vector,
        space=None,
    )


def strategy_dict(x, team: Team = HOME) -> dict:
    """The strategy-file object of ``x``: the team's name, then each parameter by name."""
    return {
        TEAM_FIELD: team.name,
        **{n: round(float(v), 6) for n, v in zip(team.space.names, np.asarray(x).tolist())},
    }


def save_strategy(path: str | os.PathLike, x, team: Team = HOME) -> None:
    """Write ``x`` of ``team``'s space whole or not at all (``files.atomic_write``)."""
    atomic_write(Path(path), json.dumps(strategy_dict(x, team), indent=2) + "\n")
