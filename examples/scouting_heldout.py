"""Two attacking teams written for the scouting pipeline's held-out test (docs/scouting.md), after
every setting of `feaso scout` and of the scouting configs was fixed: no fit, config or guard was
tuned on them.

    python perf/scout_end_to_end.py --teams examples/scouting_heldout.py:CROSSER,examples/scouting_heldout.py:THROUGH --out runs/heldout

``CROSSER``  a 4-3-3 whose wingers hold the touchlines: the ball goes out wide from its own half,
             is carried down the flank to the byline and crossed to the far post's side of the
             penalty spot, where the centre-forward and a midfielder arrive; shoots from 11 m
             through a 0.25 m lane.
``THROUGH``  a 4-2-4 whose four forwards spread across the last line: every pass is played 3 m
             into the space ahead of the forward with the most room, not to his feet; shoots from
             14 m through a 0.25 m lane.

Like ``examples/heldout_teams.py``, none of their rules is a dimension of ``styles``.
"""

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.policy import Team
from feaso_jax.engine.vectors import norm
from feaso_jax.teams.opponents import best_dribble, formation, lane_clearance, shot_or, take_ball

HL, HW = FIELD.half_length, FIELD.half_width
N = 11


CROSSER_BASE = jnp.array([[-14.5, 0.0], [-10.0, 5.0], [-10.0, -5.0], [-11.0, 1.5], [-11.0, -1.5],
                          [-5.0, 0.0], [-3.0, 3.5], [-3.0, -3.5], [3.0, 8.5], [3.0, -8.5], [5.0, 0.0]])


def crosser_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    target = formation(CROSSER_BASE, ball, jnp.array([0.55, 0.1]))
    # the centre-forward and the far midfielder attack the penalty spot once the ball is wide and high
    wide_high = (ball[0] > HL / 3) & (jnp.abs(ball[1]) > 4.0)
    target = target.at[10].set(jnp.where(wide_high, jnp.array([HL - 4.0, -1.0 * side]), target[10]))
    target = target.at[6 + (side > 0)].set(
        jnp.where(wide_high, jnp.array([HL - 6.0, 1.5 * side]), target[6 + (side > 0)]))
    winger = obs.own_pos[jnp.where(side > 0, 8, 9)]
    out_wide = winger + jnp.array([2.0, 0.0])
    down_flank = jnp.stack([jnp.minimum(ball[0] + 4.0, HL - 0.8), side * 7.5])
    cross = jnp.array([HL - 4.0, -1.0]) * jnp.stack([1.0, side])
    aim = jnp.where(ball[0] < 0, out_wide, jnp.where(ball[0] > HL - 3.5, cross, down_flank))
    aim = jnp.where(jnp.abs(ball[1]) < 3.0, jnp.where(ball[0] < 0, out_wide, best_dribble(ball, obs.opp_pos, 4.0)), aim)
    return take_ball(obs, target, shot_or(obs.ball_pos, obs.opp_pos, 11.0, 0.25, aim))


THROUGH_BASE = jnp.array([[-14.5, 0.0], [-9.0, 6.0], [-9.0, -6.0], [-10.0, 2.0], [-10.0, -2.0],
                          [-5.0, 2.5], [-5.0, -2.5], [2.0, 7.0], [3.0, 2.5], [3.0, -2.5], [2.0, -7.0]])


def through_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    target = formation(THROUGH_BASE, ball, jnp.array([0.6, 0.3]))
    # the four forwards hold the last line of the defence, spread across the pitch
    last_line = jnp.clip(jnp.max(obs.opp_pos[:, 0] * (obs.opp_pos[:, 0] < HL - 1.0)), 2.0, HL - 3.0)
    target = target.at[7:].set(jnp.stack([jnp.full(4, last_line - 0.5), jnp.array([7.0, 2.5, -2.5, -7.0])], axis=1))
    # the pass goes 3 m ahead of the forward with the most room and an open lane to that space
    space = obs.own_pos[7:] + jnp.array([3.0, 0.0])
    room = jnp.min(norm(space[:, None] - obs.opp_pos[None]), axis=1)
    open_lane = (lane_clearance(ball, space, obs.opp_pos) > 0.8) & ~obs.own_fallen[7:] & (space[:, 0] > ball[0] + 2.0)
    j = jnp.argmax(jnp.where(open_lane, room, -jnp.inf))
    aim = jnp.where(open_lane[j], space[j], best_dribble(ball, obs.opp_pos, 4.0))
    return take_ball(obs, target, shot_or(obs.ball_pos, obs.opp_pos, 14.0, 0.25, aim))


CROSSER = Team("crosser", "a 4-3-3 crossing from the byline to a centre-forward", crosser_act, speed=1.55, kick_noise=0.3)
THROUGH = Team("through", "a 4-2-4 playing passes into the space ahead of its forwards", through_act, speed=1.5,
               kick_noise=0.4)
