"""A real match log scored by the engine's own statistics and fitness (docs/design.md §6, Table 6).

Frames stream through ``stats.count_cycle`` (the function the engine calls every decision
step) in jitted blocks, so the formulas exist once. The home team is the log's left team, or
its right team mirrored (x, y -> -x, -y) so that it defends x < 0 as the engine's home team
does. The regions scale with the log's pitch (a quarter of its length each). Kicks, passes and
falls are not in the logs; only the statistics of the fitness are reported.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.stats import MatchStats, count_cycle, log_fields, summaries
from feaso_jax.logs.sexp import LogFormatError

BLOCK = 512  # frames per jitted call: memory stays flat on long logs
MAX_PLAYERS = 11
FAR = 1e6  # position of an absent player: never the nearest to the ball

LOG_FIELDS = log_fields()
"""The per-match statistics (``stats.summaries`` keys) that a log determines."""


@functools.partial(jax.jit, static_argnames="edges")
def _count_block(stats, ball, home, away, counted, edges):
    def body(s, x):
        return count_cycle(s, *x, edges), None

    return jax.lax.scan(body, stats, (ball, home, away, counted))[0]


def _padded(xy: np.ndarray, path, line) -> np.ndarray:
    if len(xy) > MAX_PLAYERS:
        raise LogFormatError(path, line, f"{len(xy)} players in one team (at most {MAX_PLAYERS})")
    out = np.full((MAX_PLAYERS, 2), FAR)
    out[: len(xy)] = xy
    return out


def score_frames(frames, info, home: str = "left", path="<log>") -> tuple[MatchStats, float]:
    """(``MatchStats`` of the home team, seconds per frame) over the ``frames`` of one log."""
    if home not in ("left", "right"):
        raise ValueError(f"home must be left or right, got {home!r}")
    h = 0 if home == "left" else 1
    sign = 1.0 if h == 0 else -1.0
    stats = MatchStats.zeros()
    first_against, times, block = -1.0, [], []

    def flush():
        nonlocal stats
        if not block:
            return
        edges = tuple(e * info.field_length / FIELD.length for e in FIELD.region_edges)
        pad = (np.zeros(2), np.full((MAX_PLAYERS, 2), FAR), np.full((MAX_PLAYERS, 2), FAR), False)
        block.extend([pad] * (BLOCK - len(block)))  # uncounted frames: one compiled block size
        cols = [np.array(c) for c in zip(*block)]
        stats = _count_block(
            stats, *(jnp.asarray(c, jnp.float32) for c in cols[:3]), jnp.asarray(cols[3]), edges
        )
        block.clear()

    for fr in frames:
        us, them = (fr.left, fr.right) if h == 0 else (fr.right, fr.left)
        if first_against < 0 and fr.score[1 - h] > 0:
            first_against = fr.time
        block.append(
            (
                sign * np.asarray(fr.ball),
                sign * _padded(us, path, fr.line),
                sign * _padded(them, path, fr.line),
                not fr.stopped,
            )
        )
        times.append(fr.time)
        if len(block) == BLOCK:
            flush()
    flush()
    if not times:
        raise LogFormatError(path, None, "no game frames (a header alone?): nothing to score")
    goals = (info.score[h], info.score[1 - h])
    stats = dataclasses.replace(
        stats, goals=jnp.array(goals, jnp.int32), first_goal_against_s=jnp.float32(first_against)
    )
    steps = np.diff(np.array(times)) if len(times) > 1 else np.array([])
    dt = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    return stats, dt


def summary(stats: MatchStats, dt: float, params=None) -> dict:
    """The log's statistics and fitness, as ``feaso match --json`` reports a match."""
    row = summaries(jax.tree.map(lambda a: jnp.asarray(a)[None], stats), dt, params)[0]
    return {k: row[k] for k in LOG_FIELDS}


def report(name: str, info, side: str, stats: MatchStats, dt: float) -> dict:
    """The record of the log ``name`` scored for the team on ``side`` (the home team; ``info``:
    its ``logs.read`` header): its format, the teams, players and score seen from that side, its
    play modes and frames, and its statistics and fitness (``summary``)."""
    h = 0 if side == "left" else 1
    return {
        "file": name,
        "format": info.format,
        "home_side": side,
        "teams": {"home": info.teams[h], "opponent": info.teams[1 - h]},
        "players": {"home": len(info.players[h]), "opponent": len(info.players[1 - h])},
        "score": {"home": info.score[h], "opponent": info.score[1 - h]},
        "play_modes": info.play_modes,
        "frames": info.frames,
        "seconds_per_frame": round(dt, 6),
        **summary(stats, dt),
    }
