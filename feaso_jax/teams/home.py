"""The FEASO home team (Karachi Koalas' defence, paper section 4.1, Fig. 3, Table 1).

The strategy vector holds the nine distances of Table 1 (docs/design.md §4), in metres, with
G = (-15, 0) the own goal centre and B the ball, in the team's own frame:

======== ===== ==============================================================================
name     paper meaning
======== ===== ==============================================================================
lm_x     d1    LM = (-15 + d1, clip(0.5 B_y + 5))
rm_x     d2    RM = (-15 + d2, clip(0.5 B_y - 5))
ld_x     d3    LD's x = -15 + d3
rd_x     d4    RD's x = -15 + d4
ld_dy    d5    LD's y = y_CD + d5
rd_dy    d6    RD's y = y_CD - d6
cd_ball  d7    CD on the segment from B to G, d7 from the ball (at G when the ball is closer)
ls_ball  d8    LS d8 from the ball toward the goal side, 45 deg to the home team's left of B->G
rs_ball  d9    RS d9 from the ball toward the goal side, 45 deg to the home team's right of B->G
======== ===== ==============================================================================

Forwards, the main attacker and the goalkeeper are not optimised. The player nearest the ball
(the goalkeeper only while the ball is in its penalty area) takes it: from the danger zone
(LeftRegion1) it clears wide and forward, elsewhere it shoots at the goal.
"""

from __future__ import annotations

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD, clip_to_field
from feaso_jax.engine.policy import (
    LIVE_BALL,
    OUR_RESTART,
    StrategySpace,
    Team,
    TeamAction,
    behind_ball,
    with_player,
)
from feaso_jax.engine.vectors import norm
from feaso_jax.teams.opponents import taker
from feaso_jax.teams.scripted import SHOT_AIM

STRATEGY_NAMES = ("lm_x", "rm_x", "ld_x", "rd_x", "ld_dy", "rd_dy", "cd_ball", "ls_ball", "rs_ball")
SPACE = StrategySpace(
    names=STRATEGY_NAMES,
    lower=(2.0, 2.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5),
    upper=(15.0, 15.0, 10.0, 10.0, 6.0, 6.0, 10.0, 8.0, 8.0),
    seed=(9.0, 9.0, 4.0, 4.0, 3.0, 3.0, 3.0, 3.0, 3.0),
)
"""The nine distances of Table 1 in metres. Bounds: midfielders up to the halfway line,
defenders within 10 m of their goal line, lateral offsets within the penalty-area-to-touchline
band. The seed is KKBase, the hand-coded strategy (docs/design.md §4)."""
KKBASE, LOWER, UPPER = SPACE.x_seed, SPACE.lo, SPACE.hi

OWN_GOAL = jnp.array([-FIELD.half_length, 0.0])
G, MA, LF, RF, LS, RS, LM, RM, LD, RD, CD = range(11)


def _rotate(v, angle):
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


SUPPORT = (1.5, 3.0, 4.0)
"""KKBase's attacking support, in metres: the main attacker this far ahead of the ball, the
forwards this far ahead of it and this far to either side (``koalas-full`` evolves them)."""


def role_targets(x, ball, support=SUPPORT):
    """Where each of the eleven roles stands for strategy ``x`` (9,) and ball ``ball`` (2,), the
    main attacker and forwards placed by ``support`` (ahead, forwards ahead, forwards wide)."""
    d1, d2, d3, d4, d5, d6, d7, d8, d9 = (x[i] for i in range(9))
    ma_ahead, forward_ahead, forward_wide = support
    hl, hw = FIELD.half_length, FIELD.half_width
    bx, by = ball[0], ball[1]
    to_goal = OWN_GOAL - ball
    dist_goal = norm(to_goal)
    u = to_goal / jnp.maximum(dist_goal, 1e-6)
    cd = ball + jnp.minimum(d7, dist_goal) * u
    # facing from B toward G (toward -x), the home team's left (+y) is a clockwise turn
    ls = ball + d8 * _rotate(u, -jnp.pi / 4)
    rs = ball + d9 * _rotate(u, jnp.pi / 4)
    # between the posts, toward the ball
    keeper = jnp.stack([-hl + 0.5, jnp.clip(0.3 * by, -0.9, 0.9)])
    forward_x = jnp.clip(bx + forward_ahead, -2.0, hl - 3.0)
    targets = jnp.stack(
        [
            keeper,
            jnp.stack([jnp.clip(bx + ma_ahead, -3.0, hl - 2.0), jnp.clip(by, -6.0, 6.0)]),
            jnp.stack([forward_x, jnp.clip(forward_wide + 0.3 * by, -hw, hw)]),
            jnp.stack([forward_x, jnp.clip(-forward_wide + 0.3 * by, -hw, hw)]),
            ls,
            rs,
            jnp.stack([-hl + d1, jnp.clip(0.5 * by + 5.0, -hw, hw)]),
            jnp.stack([-hl + d2, jnp.clip(0.5 * by - 5.0, -hw, hw)]),
            jnp.stack([-hl + d3, cd[1] + d5]),
            jnp.stack([-hl + d4, cd[1] - d6]),
            cd,
        ]
    )
    return clip_to_field(targets)


CLEARANCE = (10.0, 8.0, FIELD.region_edges[0])
"""KKBase's clearance, in metres: from a ball behind x = the third number (the danger zone,
LeftRegion1) the taker sends it the first number forward and to the second number's width on
its own side."""


def clearance_aim(ball, otherwise=SHOT_AIM, clearance=CLEARANCE):
    """Where the ball taker sends the ball: wide and forward from the danger zone, else
    ``otherwise`` (KKBase: at goal)."""
    ahead, wide, edge = clearance
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    clear = jnp.stack([ball[0] + ahead, side * wide])
    return jnp.where(ball[0] < edge, clear, otherwise)


def home_act(x, obs, key):
    del key
    return take_ball(obs, role_targets(x, obs.ball_pos), clearance_aim(obs.ball_pos))


def take_ball(obs, target, aim):
    """The koalas' ball taking: the player nearest the ball (the goalkeeper only while the ball is
    in its penalty area) walks behind it and kicks it to ``aim``; the others go to ``target``."""
    i = taker(obs)
    takes = (obs.situation == LIVE_BALL) | (obs.situation == OUR_RESTART)
    target = jnp.where(takes, with_player(target, i, behind_ball(obs.ball_pos, aim, 0.3)), target)
    kick = (jnp.arange(11) == i) & takes
    return TeamAction(target=target, kick=kick, aim=jnp.broadcast_to(aim, (11, 2)))


HOME = Team(
    "koalas",
    "Karachi Koalas-style defence of the nine Table 1 distances (KKBase by default)",
    home_act,
    space=SPACE,
)
"""The FEASO home team, the default ``evaluation.home``."""
