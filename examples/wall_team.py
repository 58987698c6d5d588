"""An example team from a file: play it with ``--opponent examples/wall_team.py:WALL`` or
``--home examples/wall_team.py:WALL``, or evolve its three parameters with
``feaso evolve --set evaluation.home=examples/wall_team.py:WALL`` (docs/teams.md documents the API).

"Wall" defends deep and counter-attacks: four players hold a line in front of their goal that
slides with the ball, three midfielders shadow the ball from a few metres goal-side, and the
nearest standing player goes to the ball and shoots at the far post (or, from its own half,
clears it to the wing). Everything is in the team's own frame: its goal is at x = -15, it
attacks toward +x. Its strategy space: how deep the line stands, how far it slides with the
ball, and how far goal-side the midfield shadows it.
"""

import jax.numpy as jnp

from feaso_jax.engine.policy import (
    KICKOFF_FORMATION,
    LIVE_BALL,
    OUR_RESTART,
    StrategySpace,
    Team,
    TeamAction,
    behind_ball,
    nearest_player,
    with_player,
)

HALF_LENGTH, HALF_WIDTH = 15.0, 10.0
FAR_POST = jnp.array([HALF_LENGTH + 2.0, 0.8])
LINE_Y = jnp.array([-4.5, -1.5, 1.5, 4.5])

SPACE = StrategySpace(
    names=("line_depth", "line_slide", "shadow_gap"),
    lower=(1.5, 0.0, 3.0),
    upper=(9.0, 0.9, 12.0),
    seed=(4.0, 0.4, 8.0),
    units=("m", "1", "m"),
)
"""line_depth: the back four's distance from the goal line, m; line_slide: how far the line
follows the ball sideways (fraction of the ball's y); shadow_gap: how far goal-side of the ball
the three midfielders stand, m."""


def wall_act(params, obs, key):
    """One decision: targets for the 11 players, who kicks, and where the kick goes."""
    del key
    line_depth, line_slide, shadow_gap = params[0], params[1], params[2]
    ball = obs.ball_pos
    target = KICKOFF_FORMATION
    line_x = -HALF_LENGTH + line_depth
    # the back four (roles LS, RS, LD, RD: indices 4, 5, 8, 9) on a line that slides with the ball
    line = jnp.stack([jnp.full(4, line_x), jnp.clip(LINE_Y + line_slide * ball[1], -HALF_WIDTH + 1, HALF_WIDTH - 1)], axis=-1)
    target = target.at[jnp.array([4, 5, 8, 9])].set(line)
    # three midfielders (LM, RM, CD: 6, 7, 10) shadow_gap goal-side of the ball
    shadow = jnp.stack([jnp.full(3, jnp.maximum(ball[0] - shadow_gap, line_x + 2.0)), ball[1] + jnp.array([-3.0, 3.0, 0.0])], axis=-1)
    target = target.at[jnp.array([6, 7, 10])].set(shadow)
    # the nearest standing player takes the ball when it may
    may_take = (obs.situation == LIVE_BALL) | (obs.situation == OUR_RESTART)
    i = nearest_player(obs.own_pos, ball, ~obs.own_fallen)
    aim = jnp.where(ball[0] < 0.0, jnp.array([ball[0] + 10.0, jnp.sign(ball[1] + 1e-3) * (HALF_WIDTH - 1.0)]), FAR_POST)
    target = jnp.where(may_take, with_player(target, i, behind_ball(ball, aim, 0.3)), target)
    kick = (jnp.arange(11) == i) & may_take
    return TeamAction(target=target, kick=kick, aim=jnp.broadcast_to(aim, (11, 2)))


WALL = Team(
    name="wall",
    description="a deep back four and a shadowing midfield; the nearest player clears or shoots",
    act=wall_act,
    speed=1.0,
    kick_noise=1.0,
    space=SPACE,  # its default parameters are the seed
)
