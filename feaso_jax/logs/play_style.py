"""How a team plays, measured from positions alone: what scouting fits a style to
(docs/scouting.md).

A match log has the ball and every player's position each cycle, and so has an engine match
played with ``record=True``; the measures below are computed the same way from both
(``measure``, jitted), so a team seen only in its logs and a simulated style are compared on
equal terms. Everything is in the scouted team's own frame (it attacks toward +x), over the
cycles in which the ball is in play, its goalkeeper (the player nearest its own goal line in
each cycle) left out, distances scaled to the engine's 30 x 20 m pitch.

============== =========================================================================
measure        what it is, per match
============== =========================================================================
depth          mean x of its outfield players, m
length         mean distance from its deepest to its furthest-forward outfield player, m
width          mean distance across the pitch between its two widest outfield players, m
possession     share of play in which its player is nearer the ball than any opponent
pressers       its outfield players within 3 m of the ball while an opponent is nearer it
press_height   mean ball x while it presses (a player within 2 m of a ball an opponent
               holds), m
advance        mean ball x while it has the ball, m
flank          share of its possession with the ball in the outer third of the width
speed          mean speed of its outfield players, m/s
ball_speed     mean speed of the ball while it has it, m/s
goals          goals it scores per 300 s of play
============== =========================================================================

A measure that a match cannot give (no press in it, say) is NaN for that match, and the means
over matches leave it out.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import FIELD

MEASURES = (
    "depth",
    "length",
    "width",
    "possession",
    "pressers",
    "press_height",
    "advance",
    "flank",
    "speed",
    "ball_speed",
    "goals",
)
UNITS = ("m", "m", "m", "share", "players", "m", "m", "share", "m/s", "m/s", "per 300 s")
PRESS_RADIUS, CLOSE_RADIUS = 3.0, 2.0  # m
MAX_SPEED = 4.0
"""m/s: a player or ball moving faster between two cycles was moved by the referee (a restart,
a beam), not by play, and that step is left out."""


def _mean(x, mask):
    n = jnp.sum(mask)
    return jnp.where(n > 0, jnp.sum(jnp.where(mask, x, 0.0)) / jnp.maximum(n, 1), jnp.nan)


@functools.partial(jax.jit, static_argnames="dt")
def measure(ball, team, other, counted, goals, dt: float):
    """(len(MEASURES),) the measures of one match: ``ball`` (T, 2), ``team`` (T, n, 2) the scouted
    team's players and ``other`` (T, m, 2) its opponents' (NaN rows for players not there), in
    the scouted team's frame and the engine's pitch; ``counted`` (T,) the cycles in play;
    ``goals`` the goals it scored; ``dt`` the seconds between cycles."""
    present = ~jnp.isnan(team[..., 0])
    x = jnp.where(present, team[..., 0], jnp.inf)
    keeper = jnp.argmin(x, axis=1)
    outfield = present & (jnp.arange(team.shape[1])[None, :] != keeper[:, None])
    tx, ty = team[..., 0], team[..., 1]
    big = 1e6
    mean_x = jnp.sum(jnp.where(outfield, tx, 0.0), 1) / jnp.maximum(jnp.sum(outfield, 1), 1)
    length = jnp.max(jnp.where(outfield, tx, -big), 1) - jnp.min(jnp.where(outfield, tx, big), 1)
    width = jnp.max(jnp.where(outfield, ty, -big), 1) - jnp.min(jnp.where(outfield, ty, big), 1)
    d_team = jnp.linalg.norm(team - ball[:, None], axis=-1)
    d_other = jnp.linalg.norm(other - ball[:, None], axis=-1)
    near_team = jnp.min(jnp.where(present, d_team, jnp.inf), 1)
    near_other = jnp.min(jnp.where(jnp.isnan(d_other), jnp.inf, d_other), 1)
    ours = counted & (near_team <= near_other)
    theirs = counted & ~ours
    pressers = jnp.sum(outfield & (d_team < PRESS_RADIUS), 1).astype(jnp.float32)
    pressing = theirs & (jnp.min(jnp.where(outfield, d_team, jnp.inf), 1) < CLOSE_RADIUS)
    wide = jnp.abs(ball[:, 1]) > FIELD.half_width / 3.0
    # speeds between consecutive cycles, both in play, without the referee's moves
    step = jnp.linalg.norm(team[1:] - team[:-1], axis=-1) / dt
    moving = (
        outfield[1:] & outfield[:-1] & (counted[1:] & counted[:-1])[:, None] & (step < MAX_SPEED)
    )
    ball_step = jnp.linalg.norm(ball[1:] - ball[:-1], axis=-1) / dt
    ball_moving = ours[1:] & ours[:-1] & (ball_step < 3 * MAX_SPEED)
    seconds = jnp.sum(counted) * dt
    spread = counted & (jnp.sum(outfield, 1) >= 2)  # a line needs two players
    return jnp.stack(
        [
            _mean(mean_x, counted & jnp.any(outfield, 1)),
            _mean(length, spread),
            _mean(width, spread),
            _mean(ours.astype(jnp.float32), counted),
            _mean(pressers, theirs),
            _mean(ball[:, 0], pressing),
            _mean(ball[:, 0], ours),
            _mean(wide.astype(jnp.float32), ours),
            _mean(step, moving),
            _mean(ball_step, ball_moving),
            jnp.where(seconds > 0, goals * 300.0 / jnp.maximum(seconds, 1e-6), jnp.nan),
        ]
    )


def engine_frames(frames, side: int = 1):
    """(ball, team, other, counted, goals) of a batch of recorded engine matches (``rollout.Frame``
    with leading (matches, T) axes) for the home (0) or away (1) side, in that side's frame."""
    sign = 1.0 if side == 0 else -1.0
    pos = sign * frames.pos
    team, other = (
        (pos[..., :11, :], pos[..., 11:, :]) if side == 0 else (pos[..., 11:, :], pos[..., :11, :])
    )
    counted = ~pm.mode_in(frames.mode, pm.STOPPED)
    return (
        sign * frames.ball[..., :2],
        team,
        other,
        counted,
        frames.goals[:, -1, side].astype(jnp.float32),
    )


def measure_matches(frames, dt: float, side: int = 1):
    """(matches, len(MEASURES)) the measures of every recorded engine match, for ``side``."""
    ball, team, other, counted, goals = engine_frames(frames, side)
    return jax.vmap(lambda *a: measure(*a, dt=dt))(ball, team, other, counted, goals)


def log_arrays(frames, info, side: str):
    """(ball, team, other, counted, goals, dt) of one log's ``LogFrame``s for its ``side`` ("left"
    or "right", ``LogInfo``'s team), in that team's frame on the engine's pitch (NaN for absent
    players), as ``measure`` takes them; ``dt`` is the median step between its frames."""
    import numpy as np

    frames = list(frames)
    if side not in ("left", "right"):
        raise ValueError(f"side must be left or right, got {side!r}")
    sign = 1.0 if side == "left" else -1.0
    scale = np.array([FIELD.length / info.field_length, FIELD.width / info.field_width])

    def padded(xy):
        out = np.full((11, 2), np.nan)
        xy = np.asarray(xy, np.float64).reshape(-1, 2)[:11]
        out[: len(xy)] = xy
        return sign * out * scale

    ball = np.array([sign * np.asarray(f.ball, np.float64) * scale for f in frames]).reshape(-1, 2)
    ours = np.array([padded(f.left if side == "left" else f.right) for f in frames]).reshape(
        -1, 11, 2
    )
    theirs = np.array([padded(f.right if side == "left" else f.left) for f in frames]).reshape(
        -1, 11, 2
    )
    counted = np.array([not f.stopped for f in frames], bool)
    times = np.array([f.time for f in frames], np.float64)
    steps = np.diff(times)
    dt = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    goals = float(info.score[0 if side == "left" else 1])
    return ball, ours, theirs, counted, goals, dt
