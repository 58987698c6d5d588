"""Teams from a user's own Python file: ``path/to/file.py:NAME`` wherever a team is named
(``--home``, ``--opponent``, ``evaluation.opponents``, the benchmark's and the sweep's lists).

The file is imported as a module and must define ``NAME`` as a ``feaso_jax.engine.policy.Team``
whose ``act(params, obs, key) -> TeamAction`` is written in the team's own frame (it attacks
toward +x; the engine mirrors the right-hand side). The team plays with its own
``default_params``; a team that declares a ``space`` (``engine.policy.StrategySpace``) can be
the evolved home team (``evaluation.home``), its ``act`` then receiving each candidate's
strategy vector. Before any match its policy is traced once with the engine's shapes
(``TeamObservation.example()``), so a file that does not exist, does not import, lacks the
name, holds something else under it, or whose policy does not trace to an action of the
engine's shapes is one line naming the file and the problem (``TeamFileError``).
``examples/wall_team.py`` is a complete team; docs/teams.md documents the API.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import importlib.util
import re
import signal
import sys
import threading
import zlib
from pathlib import Path

import jax
import jax.numpy as jnp

from feaso_jax import shipped
from feaso_jax.engine.policy import Team, TeamAction, TeamObservation
from feaso_jax.errors import UserError

SPEC = re.compile(r"^(?P<path>.+\.py):(?P<name>[A-Za-z_][A-Za-z0-9_]*)$")


class TeamFileError(UserError):
    """A team file that cannot be played; the message names the file and the problem."""


def is_file_spec(text: str) -> bool:
    return bool(SPEC.match(text))


def key_index(spec: str) -> int:
    """A stable number for a team file's matches' keys (the built-in teams use their place in
    ``teams.TEAMS``; a file's number is a CRC of its spec, above any such place)."""
    return 1000 + zlib.crc32(spec.encode()) % 1_000_000


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0][:200]}" if text else type(e).__name__


def _expected():
    return TeamAction(
        target=jax.ShapeDtypeStruct((11, 2), jnp.float32),
        kick=jax.ShapeDtypeStruct((11,), jnp.bool_),
        aim=jax.ShapeDtypeStruct((11, 2), jnp.float32),
    )


@functools.lru_cache(maxsize=None)
def load_team(spec: str) -> Team:
    """The team ``spec`` names, checked, and the same object every time (a team keys the
    compiled match kernels)."""
    m = SPEC.match(spec)
    if not m:
        raise TeamFileError(f"{spec}: a team file is named PATH.py:NAME")
    path, name = shipped.team_file(Path(m["path"])), m["name"]
    if not path.is_file():
        raise TeamFileError(f"{path}: no such team file")
    module_name = f"feaso_user_team_{zlib.crc32(str(path.resolve()).encode()):08x}"
    try:
        with _time_limit(
            IMPORT_SECONDS,
            f"{path}: does not import within {IMPORT_SECONDS:g} s (does it wait for something?)",
        ):
            loader = importlib.util.spec_from_file_location(module_name, path)
            module = importlib.util.module_from_spec(loader)
            sys.modules[module_name] = module
            loader.loader.exec_module(module)
    except TeamFileError:
        sys.modules.pop(module_name, None)
        raise
    except SystemExit as e:  # sys.exit() at import: the file is a script, not a team
        sys.modules.pop(module_name, None)
        raise TeamFileError(
            f"{path}: does not import: it calls sys.exit({e.code!r}) while importing"
        ) from None
    except KeyboardInterrupt:
        sys.modules.pop(module_name, None)
        raise
    except BaseException as e:  # anything else the user's code raises while importing
        sys.modules.pop(module_name, None)
        raise TeamFileError(f"{path}: does not import: {_first_line(e)}") from None
    if not hasattr(module, name):
        found = sorted(k for k, v in vars(module).items() if isinstance(v, Team))
        raise TeamFileError(
            f"{path}: defines no {name!r}"
            + (f" (its teams: {', '.join(found)})" if found else " (and no Team at all)")
        )
    team = getattr(module, name)
    if not isinstance(team, Team):
        raise TeamFileError(f"{path}:{name} is a {type(team).__name__}, not a feaso_jax Team")
    if team.space is not None and jnp.shape(team.default_params) != (team.space.dim,):
        raise TeamFileError(
            f"{path}:{name}: its default_params must be a vector of its {team.space.dim} strategy "
            f"parameters, got shape {jnp.shape(team.default_params)}"
        )
    try:
        got = jax.eval_shape(
            team.act, team.default_params, TeamObservation.example(), jax.random.PRNGKey(0)
        )
    except Exception as e:
        raise TeamFileError(
            f"{path}:{name}: its policy fails to trace with the engine's shapes: {_first_line(e)}"
        ) from None
    want = _expected()
    if not isinstance(got, TeamAction) or jax.tree.map(
        lambda a: (a.shape, a.dtype), got
    ) != jax.tree.map(lambda a: (a.shape, a.dtype), want):
        shapes = (
            jax.tree.map(lambda a: f"{a.dtype}{list(a.shape)}", got)
            if isinstance(got, TeamAction)
            else type(got).__name__
        )
        raise TeamFileError(
            f"{path}:{name}: its policy must return TeamAction(target float32[11, 2], kick "
            f"bool[11], aim float32[11, 2]); it returned {shapes}"
        )
    kickoff = jax.jit(team.act)(
        team.default_params, TeamObservation.example(), jax.random.PRNGKey(0)
    )
    for field in ("target", "aim"):
        if not bool(jnp.all(jnp.isfinite(getattr(kickoff, field)))):
            raise TeamFileError(
                f"{path}:{name}: its policy returns a non-finite {field} (nan or inf) at the "
                "kick-off; every target and aim must be a point in metres"
            )
    return dataclasses.replace(team, name=spec)


IMPORT_SECONDS = 60.0
"""How long a team file may take to import (a file that waits for input or a network would
otherwise hang the command in silence)."""


@contextlib.contextmanager
def _time_limit(seconds: float, message: str):
    """Raise ``TeamFileError(message)`` if the block runs longer than ``seconds`` (a real-time
    timer: only in the main thread, where signals arrive; elsewhere no limit)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def expired(signum, frame):
        raise TeamFileError(message)

    before = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, before)
