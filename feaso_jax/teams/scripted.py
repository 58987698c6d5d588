"""Two simple scripted teams for the engine's own tests and for `feaso match`.

``chaser``: the nearest standing player runs behind the ball and shoots at the goal centre;
the others hold the kick-off formation shifted toward the ball. ``statue``: nobody moves
(the "standing-still home team" that every opponent must beat).
"""

from __future__ import annotations

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD, clip_to_field
from feaso_jax.engine.policy import (
    KICKOFF_FORMATION,
    THEIR_RESTART,
    Team,
    TeamAction,
    behind_ball,
    nearest_player,
    with_player,
)

GOAL = jnp.array([FIELD.half_length, 0.0])
SHOT_AIM = GOAL + jnp.array([3.0, 0.0])  # aim behind the goal line: a shot keeps its pace


def chaser_act(params, obs, key):
    del params, key
    shift = jnp.array([0.5, 0.3]) * obs.ball_pos
    target = clip_to_field(KICKOFF_FORMATION + shift, margin=-0.3)
    i = nearest_player(obs.own_pos, obs.ball_pos, ~obs.own_fallen)
    chase = obs.situation != THEIR_RESTART
    target = jnp.where(
        chase, with_player(target, i, behind_ball(obs.ball_pos, SHOT_AIM, 0.3)), target
    )
    kick = (jnp.arange(11) == i) & chase
    return TeamAction(target=target, kick=kick, aim=jnp.broadcast_to(SHOT_AIM, (11, 2)))


def statue_act(params, obs, key):
    del params, key
    return TeamAction(target=obs.own_pos, kick=jnp.zeros(11, bool), aim=jnp.zeros((11, 2)))


CHASER = Team(
    "chaser",
    "nearest player chases the ball and shoots; the rest hold a shifted formation",
    chaser_act,
)
STATUE = Team("statue", "nobody moves or kicks (a standing-still team)", statue_act)
