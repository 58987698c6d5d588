"""The referee: SimSpark's play modes, goals, restarts (docs/design.md §3, simspark-formats.md
§2.3).

``detect`` runs after every physics step (0.02 s) so that a fast ball cannot enter and leave a
goal between two decision steps; ``judge`` runs once per decision step and turns the first
event seen into the next play mode:

* goal: the ball wholly over the goal line, between the posts, below the crossbar. The scorer's
  mode (``Goal_Left`` = scored by the left team) lasts ``goal_pause`` s, then both teams are
  beamed to their kick-off formation and the conceding side kicks off;
* over a side line: kick-in for the opponent of the last team to touch the ball, on the line;
* over a goal line: corner kick if the defending team touched it last, else goal kick;
* a restart nobody takes within ``set_piece_timeout`` becomes PlayOn (SimSpark's drop ball).

During a restart the ball is held on its spot and opponents inside ``free_kick_distance`` are
moved out to ``free_kick_move_dist``; at kick-off each team also stays in its own half.
"""

from __future__ import annotations

import jax.numpy as jnp

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import Field
from feaso_jax.engine.vectors import norm

NO_EVENT = 0
BALL_IN_LEFT_GOAL = 1  # right team scores
BALL_IN_RIGHT_GOAL = 2  # left team scores
OUT_OVER_SIDE_LINE = 3
OUT_OVER_LEFT_GOAL_LINE = 4
OUT_OVER_RIGHT_GOAL_LINE = 5

RESTART_MODES = pm.RESTARTS_LEFT + pm.RESTARTS_RIGHT


def detect(ball_xyz, field: Field):
    """The event that the ball position (x, y, z) shows, or NO_EVENT."""
    x, y, z = ball_xyz[0], ball_xyz[1], ball_xyz[2]
    over_line = jnp.abs(x) > field.half_length + field.ball_radius
    in_mouth = (jnp.abs(y) < field.goal_width / 2) & (z < field.goal_height)
    goal = jnp.where(x < 0, BALL_IN_LEFT_GOAL, BALL_IN_RIGHT_GOAL)
    line = jnp.where(x < 0, OUT_OVER_LEFT_GOAL_LINE, OUT_OVER_RIGHT_GOAL_LINE)
    side = jnp.abs(y) > field.half_width + field.ball_radius
    return jnp.where(
        over_line, jnp.where(in_mouth, goal, line), jnp.where(side, OUT_OVER_SIDE_LINE, NO_EVENT)
    )


def judge(event, event_pos, last_touch, field: Field):
    """Play mode and restart spot after ``event`` in PlayOn.

    ``last_touch``: 0 left team, 1 right team (-1, nobody yet, counts as the right team: the
    kick-off side). Returns (mode, restart_xy); ``mode`` is PLAY_ON for NO_EVENT.
    """
    hl, hw = field.half_length, field.half_width
    left_touched = last_touch == 0
    side_sign = jnp.where(event_pos[1] >= 0, 1.0, -1.0)
    corner_y = side_sign * hw
    modes = jnp.array(
        [
            pm.PLAY_ON,
            pm.GOAL_RIGHT,
            pm.GOAL_LEFT,
            jnp.where(left_touched, pm.KICK_IN_RIGHT, pm.KICK_IN_LEFT),
            jnp.where(left_touched, pm.CORNER_KICK_RIGHT, pm.GOAL_KICK_LEFT),
            jnp.where(left_touched, pm.GOAL_KICK_RIGHT, pm.CORNER_KICK_LEFT),
        ]
    )
    spots = jnp.stack(
        [
            event_pos,
            event_pos,
            event_pos,
            jnp.stack([jnp.clip(event_pos[0], -hl, hl), corner_y]),
            jnp.where(
                left_touched,
                jnp.stack([-hl, corner_y]),
                jnp.array([-hl + field.goal_kick_dist, 0.0]),
            ),
            jnp.where(
                left_touched, jnp.array([hl - field.goal_kick_dist, 0.0]), jnp.stack([hl, corner_y])
            ),
        ]
    )
    return modes[event], spots[event]


def restart_side(mode):
    """0 if the left team takes the restart ``mode``, 1 if the right team does, -1 otherwise."""
    return jnp.where(
        pm.mode_in(mode, pm.RESTARTS_LEFT), 0, jnp.where(pm.mode_in(mode, pm.RESTARTS_RIGHT), 1, -1)
    )


def clear_players(pos, mode, ball_xy, field: Field, body_radius: float):
    """Move the non-restarting team out of the free-kick circle and everybody off the ball's
    spot; keep each team in its own half at kick-off."""
    n = pos.shape[0]
    team = (jnp.arange(n) >= n // 2).astype(jnp.int32)
    side = restart_side(mode)
    # a player standing exactly on the spot is pushed along +x (left team) or -x (right team)
    on_spot_dir = jnp.stack([1.0 - 2.0 * team, 0.0 * team], -1)

    def push_out(pos, who, within, to):
        d = pos - ball_xy
        dist = norm(d)
        unit = jnp.where((dist > 1e-6)[:, None], d / jnp.maximum(dist, 1e-6)[:, None], on_spot_dir)
        return jnp.where((who & (dist < within))[:, None], ball_xy + unit * to, pos)

    pos = push_out(
        pos, (side >= 0) & (team != side), field.free_kick_distance, field.free_kick_move_dist
    )
    # nobody, of either team, may stand on the ball's spot (it would be pressed into the ground)
    spot = body_radius + field.ball_radius + 0.05
    pos = push_out(pos, jnp.broadcast_to(side >= 0, team.shape), spot, spot)
    kickoff = pm.mode_in(mode, (pm.KICK_OFF_LEFT, pm.KICK_OFF_RIGHT))
    own_half_x = jnp.where(
        team == 0,
        jnp.minimum(pos[:, 0], -body_radius * (team != side)),
        jnp.maximum(pos[:, 0], body_radius * (team != side)),
    )
    return jnp.stack([jnp.where(kickoff, own_half_x, pos[:, 0]), pos[:, 1]], -1)
