"""Three attacking teams written outside the attack-style space, to test a defence against
attacks it never trained on (docs/generalisation.md):

    feaso benchmark --strategy robust-general --opponents examples/heldout_teams.py:LONGBALL,examples/heldout_teams.py:COUNTER,examples/heldout_teams.py:OVERLOAD

``LONGBALL``  a deep 4-4-2 that plays 18 m switches of play behind the defence into the far
              channel, two strikers always on the last line; shoots from 16 m.
``COUNTER``   a low block that, on winning the ball, plays first time to its most advanced
              teammate with an open lane; shoots from 11 m through a 0.2 m lane.
``OVERLOAD``  five players on the ball's flank, the taker cutting inside toward the penalty spot;
              shoots from 13 m through a 0.2 m lane.

None of their rules is a dimension of ``styles``: each is a formation and a decision of its own,
built from the policy helpers of ``feaso_jax.teams.opponents``.
"""

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.policy import Team
from feaso_jax.engine.vectors import norm
from feaso_jax.teams.opponents import best_dribble, formation, lane_clearance, shot_or, take_ball

HL, HW = FIELD.half_length, FIELD.half_width
N = 11


LONGBALL_BASE = jnp.array([[-14.5, 0.0], [-11.0, 2.0], [-11.0, -2.0], [-10.0, 6.0], [-10.0, -6.0],
                           [-5.0, 2.0], [-5.0, -2.0], [-4.0, 7.0], [-4.0, -7.0], [6.0, 2.5], [6.0, -2.5]])


def longball_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    target = formation(LONGBALL_BASE, ball, jnp.array([0.5, 0.3]))
    # the two strikers stay on the last line of the defence, whatever the ball does
    last_line = jnp.clip(jnp.max(obs.opp_pos[:, 0] * (obs.opp_pos[:, 0] < HL - 1.0)), 4.0, HL - 3.0)
    target = target.at[9:].set(jnp.stack([jnp.full(2, last_line), jnp.array([2.5, -2.5])], axis=1))
    switch = jnp.stack([jnp.minimum(ball[0] + 18.0, HL - 2.0), -jnp.where(ball[1] >= 0, 1.0, -1.0) * 6.0])
    aim = jnp.where(ball[0] < HL / 3, switch, best_dribble(ball, obs.opp_pos, 4.0))
    return take_ball(obs, target, shot_or(obs.ball_pos, obs.opp_pos, 16.0, 0.4, aim))


COUNTER_BASE = jnp.array([[-14.5, 0.0], [-12.0, 2.5], [-12.0, -2.5], [-11.0, 6.0], [-11.0, -6.0],
                          [-8.0, 0.0], [-8.0, 4.0], [-8.0, -4.0], [-3.0, 6.5], [-3.0, -6.5], [2.0, 0.0]])


def counter_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    target = formation(COUNTER_BASE, ball, jnp.array([0.6, 0.25]))
    ours = jnp.min(norm(obs.own_pos - ball)) < jnp.min(norm(obs.opp_pos - ball))
    # while it has the ball, the front three sprint into the channels ahead of it
    runs = jnp.stack([jnp.minimum(ball[0] + jnp.array([6.0, 8.0, 8.0]), HL - 2.0), jnp.array([0.0, 5.0, -5.0])], axis=1)
    target = target.at[8:].set(jnp.where(ours, runs, target[8:]))
    # first time to the most advanced teammate with an open lane, else a carry
    open_lane = lane_clearance(ball, obs.own_pos, obs.opp_pos) > 1.0
    ahead = jnp.where(open_lane & ~obs.own_fallen & (obs.own_pos[:, 0] > ball[0] + 3.0), obs.own_pos[:, 0], -jnp.inf)
    j = jnp.argmax(ahead)
    aim = jnp.where(jnp.isfinite(ahead[j]), obs.own_pos[j] + jnp.array([1.5, 0.0]), best_dribble(ball, obs.opp_pos, 5.0))
    return take_ball(obs, target, shot_or(obs.ball_pos, obs.opp_pos, 11.0, 0.2, aim))


OVERLOAD_BASE = jnp.array([[-14.5, 0.0], [-10.0, 2.0], [-10.0, -2.0], [-7.0, 0.0], [-4.0, 5.0],
                           [-2.0, 3.0], [-1.0, 7.0], [2.0, 5.0], [3.0, 8.0], [5.0, 3.0], [5.0, -3.0]])


def overload_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    # the formation is drawn for the +y flank; it flips to the ball's side
    base = OVERLOAD_BASE * jnp.stack([jnp.ones(N), jnp.where(jnp.arange(N) >= 4, side, 1.0)], axis=1)
    target = formation(base, ball, jnp.array([0.7, 0.15]))
    spot = jnp.array([HL - 5.0, 0.0])
    cut = ball + 3.0 * (spot - ball) / jnp.maximum(norm(spot - ball), 1e-6)
    aim = jnp.where(ball[0] > 0, cut, best_dribble(ball, obs.opp_pos, 6.0))
    return take_ball(obs, target, shot_or(obs.ball_pos, obs.opp_pos, 13.0, 0.2, aim))


LONGBALL = Team("longball", "a deep 4-4-2 playing long switches behind the defence", longball_act, speed=1.3, kick_noise=0.4)
COUNTER = Team("counter", "a low block that counters first time to its most advanced teammate", counter_act,
               speed=1.45, kick_noise=0.35)
OVERLOAD = Team("overload", "five players on the ball's flank, cutting inside to shoot", overload_act, speed=1.5, kick_noise=0.3)
