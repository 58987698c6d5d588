"""What a match is at one moment, as a pytree: the ``MatchState`` the rollout advances, the
``Frame`` a recorded match keeps of each decision step, and ``init``, the state at kick-off."""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.model import N_PER_TEAM, N_PLAYERS, Engine
from feaso_jax.engine.policy import (
    KICKOFF_FORMATION,
)
from feaso_jax.engine.stats import MatchStats

TEAM_OF = jnp.arange(N_PLAYERS) >= N_PER_TEAM  # False: left (home), True: right


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class MatchState:
    # the physics backend's ball state (engine.physics): .pos (3,) m, .vel (3,) m/s, world frame
    ball: Any
    pos: jax.Array  # (22, 2) player positions, world frame, m
    heading: jax.Array  # (22,) rad
    vel: jax.Array  # (22, 2) m/s, held over a decision step
    fallen_timer: jax.Array  # (22,) s until a fallen player stands again (0 = standing)
    kick_timer: jax.Array  # (22,) s of kick wind-up left (0 = not kicking)
    kick_aim: jax.Array  # (22, 2) aim of the kick being wound up
    mode: jax.Array  # int, SimSpark play mode (feaso_jax.engine.playmodes)
    mode_time: jax.Array  # s spent in the current mode
    restart_pos: jax.Array  # (2,) ball spot of the current restart
    last_touch: jax.Array  # int: 0 left team, 1 right team, -1 nobody yet
    last_player: jax.Array  # int: index of the last player to touch or kick the ball, -1 nobody
    last_player_pos: jax.Array  # (2,) where that player last had the ball (for counting passes)
    kick_pos: jax.Array  # (2, 2) ball spot of each team's latest kick (for the scoring distance)
    time: jax.Array  # s of game time
    key: jax.Array
    stats: MatchStats


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Frame:
    """What ``play(record=True)`` keeps of each decision step (for replays and logs)."""

    time: jax.Array
    ball: jax.Array  # (3,)
    pos: jax.Array  # (22, 2)
    heading: jax.Array  # (22,)
    fallen: jax.Array  # (22,) bool
    mode: jax.Array
    goals: jax.Array  # (2,)


def kickoff_positions():
    pos = jnp.concatenate([KICKOFF_FORMATION, -KICKOFF_FORMATION])
    heading = jnp.where(TEAM_OF, jnp.pi, 0.0)
    return pos, heading


def init(engine: Engine, key, ball_xy=None, ball_vel=None, mode=None, last_touch=-1) -> MatchState:
    """A match at kick-off (the side of ``EngineParams.kickoff_left``), or from a given
    ball spot, ball velocity (2,) and play mode (for tests and set-piece studies)."""
    p = engine.params
    if mode is None:
        mode = pm.KICK_OFF_LEFT if p.kickoff_left else pm.KICK_OFF_RIGHT
    ball_xy = jnp.zeros(2) if ball_xy is None else jnp.asarray(ball_xy, jnp.float32)
    pos, heading = kickoff_positions()
    ball_vel = jnp.zeros(2) if ball_vel is None else jnp.asarray(ball_vel, jnp.float32)
    zeros = jnp.zeros(N_PLAYERS)
    return MatchState(
        ball=engine.physics.init(ball_xy, engine.field.ball_radius, ball_vel, pos),
        pos=pos,
        heading=heading,
        vel=jnp.zeros((N_PLAYERS, 2)),
        fallen_timer=zeros,
        kick_timer=zeros,
        kick_aim=jnp.zeros((N_PLAYERS, 2)),
        mode=jnp.int32(mode),
        mode_time=jnp.float32(0.0),
        restart_pos=ball_xy,
        last_touch=jnp.int32(last_touch),
        last_player=jnp.int32(-1),
        last_player_pos=jnp.zeros(2),
        kick_pos=jnp.zeros((2, 2)),
        time=jnp.float32(0.0),
        key=key,
        stats=MatchStats.zeros(),
    )
