"""The attack-style space: ``styles``, one attacking team whose strategy vector says how it
attacks and defends (docs/teams.md#the-attack-style-space).

The five opponents are five fixed points; a defence evolved against them can find the holes
between them. ``styles`` spans the ways they differ, so that a defence can be scored against a
distribution of attacks (``evaluation.styles``: fresh draws every generation) and benchmarked
against styles that no run trained on (``feaso benchmark --styles N``). A style is a strategy
file of this team, ``{"team": "styles", "depth": ..., ...}``, and such a file names a team
wherever one is named (``teams.get_team``).

Thirteen continuous dimensions, in the team's own frame (it attacks the goal at x = +15):

============ ========== =====================================================================
name         unit       what it sets
============ ========== =====================================================================
depth        m          x shift of the whole block (negative: it sits deeper)
compactness  factor     x distances between its lines (small: one compact block)
width        factor     y spread of its formation
pressers     players    outfield players, besides the ball taker, who press the ball while
                        the opponent is nearer it (10: the whole team swarms)
press_height m          they press only while the ball is beyond this x (-15: everywhere)
passing      0-1        how readily the taker passes to an open teammate instead of carrying
carry        m          length of a carry in the opponent half (+4 m out of its own half;
                        3.5 m when an opponent is within 2 m)
flank        0-1        a carry aims from the most open way to goal (0) up the nearest
                        touchline (1); from 0.5, runners go to the far post and the edge of
                        the area and the taker crosses to them from the wide final third
shoot_range  m          the taker shoots when nearer the goal centre than this
lane         m          ... and the widest shot lane is at least this open (always from 4 m)
runners      players    outfield players nearest the ball after the taker who run ahead of
                        it (a presser presses instead while the opponent is nearer the ball)
speed        factor     walking speed and acceleration (the built-ins: 1.2-1.5)
kick_noise   factor     kick direction and power errors (the built-ins: 0.3-0.5)
============ ========== =====================================================================

The counts (``pressers``, ``runners``) are continuous: a player of rank r (0 the nearest after
the taker) takes the role while r < the count, so the count acts as a step function of the
number. The built-ins are near points of the space (``IMITATIONS``); their profiles are
compared in docs/teams.md.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD, clip_to_field
from feaso_jax.engine.policy import THEIR_RESTART, StrategySpace, Team
from feaso_jax.engine.vectors import norm
from feaso_jax.teams.opponents import (
    DIRECT_BASE,
    KEEPER,
    N,
    best_dribble,
    best_shot,
    cover_point,
    distance_to_goal,
    lane_clearance,
    pass_target,
    take_ball,
    taker,
)

HL, HW = FIELD.half_length, FIELD.half_width

SPACE = StrategySpace(
    names=(
        "depth",
        "compactness",
        "width",
        "pressers",
        "press_height",
        "passing",
        "carry",
        "flank",
        "shoot_range",
        "lane",
        "runners",
        "speed",
        "kick_noise",
    ),
    lower=(-5.0, 0.5, 0.5, 0.0, -15.0, 0.0, 3.0, 0.0, 6.0, 0.0, 0.0, 1.0, 0.3),
    upper=(4.0, 1.3, 1.4, 10.0, 15.0, 1.0, 12.0, 1.0, 34.0, 1.5, 5.0, 1.5, 1.0),
    seed=(0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 6.0, 0.0, 12.0, 0.3, 1.0, 1.2, 0.5),
    units=(
        "m",
        "factor",
        "factor",
        "players",
        "m",
        "0-1",
        "m",
        "0-1",
        "m",
        "m",
        "players",
        "factor",
        "factor",
    ),
)
"""The style box. The seed is ``direct``'s imitation; bounds span the built-ins and beyond
(skills within the built-ins' range: speed 1.2-1.5, kick noise 0.3-0.5, widened a little)."""
DIM = dict(zip(SPACE.names, range(SPACE.dim)))

BASE = DIRECT_BASE
"""The neutral formation (``direct``'s 3-3-4) that depth, compactness and width reshape; the
block follows the ball by ``FOLLOW`` x its position."""
BLOCK_CENTRE_X = -4.0  # m: the line that compactness scales distances from
FOLLOW = jnp.array([0.8, 0.4])
RUNS = jnp.array([[3.5, -1.5], [5.5, 2.5], [7.5, -4.5], [5.0, 5.5], [9.0, 0.0]])
"""Where runner r goes, relative to the ball (y mirrored to the ball's side: the first runs
ahead and across, as ``direct``'s second player)."""
BOX_RUNS = jnp.array(
    [[HL - 3.0, -2.0], [HL - 6.5, 1.0], [HL - 5.0, -4.0], [HL - 8.0, 3.0], [HL - 4.0, 0.0]]
)
"""Runner r's spot for a cross from the +y wing (mirrored for -y): the far post first, then the
edge of the area (``wings``' strikers)."""
PASS_SCALE = 24.0
"""The taker passes when ``opponents.pass_target``'s score (metres of progress plus freedom)
exceeds PASS_SCALE x (1 - passing): never at 0, whenever a teammate is free at 1."""


def _rank(d, eligible):
    """Each player's rank (0 = nearest) by ``d`` among the ``eligible`` ones (ties by index);
    N for the others. Pairwise comparisons: no sort."""
    i = jnp.arange(N)
    before = (d[None, :] < d[:, None]) | ((d[None, :] == d[:, None]) & (i[None, :] < i[:, None]))
    return jnp.where(eligible, jnp.sum(before & eligible[None, :], axis=1), N)


def _row(table, r):
    """``table``'s row ``r`` (clipped) for every player: a select per row, no gather."""
    onehot = (
        jnp.clip(r, 0, table.shape[0] - 1)[:, None] == jnp.arange(table.shape[0])[None, :]
    ).astype(table.dtype)
    return onehot @ table


def block(s, ball):
    """The formation's targets (11, 2) for style ``s`` and ball ``ball``: the 4-3-3 reshaped by
    depth, compactness and width, following the ball; the keeper on its line."""
    x = BLOCK_CENTRE_X + s[DIM["compactness"]] * (BASE[:, 0] - BLOCK_CENTRE_X) + s[DIM["depth"]]
    y = s[DIM["width"]] * BASE[:, 1]
    target = clip_to_field(jnp.stack([x, y], axis=1) + FOLLOW * ball, margin=-0.3)
    keeper = jnp.stack([-HL + 0.5, jnp.clip(0.3 * ball[1], -0.9, 0.9)])
    return target.at[KEEPER].set(keeper)


def taker_aim(s, obs, i):
    """Where the taker ``i`` sends the ball: a shot, a cross, a pass or a carry (module doc)."""
    ball, opp = obs.ball_pos, obs.opp_pos
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    shot, clear = best_shot(ball, opp)
    dist = distance_to_goal(ball)
    shoot = (dist < s[DIM["shoot_range"]]) & ((clear >= s[DIM["lane"]]) | (dist < 4.0))
    # a cross from the wide final third to the most open teammate in front of goal
    in_box = (
        (obs.own_pos[:, 0] > HL - 9.0)
        & (jnp.abs(obs.own_pos[:, 1]) < 4.5)
        & ~obs.own_fallen
        & (jnp.arange(N) != i)
    )
    open_lane = jnp.where(in_box, lane_clearance(ball, obs.own_pos, opp), -jnp.inf)
    receiver = jnp.argmax(open_lane)
    crosses = (
        (s[DIM["flank"]] >= 0.5) & (jnp.abs(ball[1]) > 4.0) & (ball[0] > HL / 3) & jnp.any(in_box)
    )
    j, score = pass_target(obs, i)
    passes = score > PASS_SCALE * (1.0 - s[DIM["passing"]])
    pressed = jnp.min(norm(opp - ball)) < 2.0
    length = jnp.where(ball[0] < 0, jnp.minimum(s[DIM["carry"]] + 4.0, 14.0), s[DIM["carry"]])
    length = jnp.where(pressed, jnp.minimum(length, 3.5), length)
    dribble = best_dribble(ball, opp, length)
    up_the_wing = jnp.stack([jnp.minimum(ball[0] + length, HL - 1.0), side * (HW - 2.5)])
    carry = dribble + s[DIM["flank"]] * (up_the_wing - dribble)
    aim = jnp.where(passes, obs.own_pos[j] + jnp.array([0.7, 0.0]), carry)
    aim = jnp.where(crosses, obs.own_pos[receiver], aim)
    return jnp.where(shoot, shot, aim)


def styles_act(s, obs, key):
    """The style ``s`` (13,) playing: the block, then the pressers or the runners by their rank in
    distance to the ball, then the taker behind the ball and kicking (``opponents.take_ball``)."""
    del key
    ball = obs.ball_pos
    target = block(s, ball)
    i = taker(obs)
    d = norm(obs.own_pos - ball)
    rank = _rank(d, ~obs.own_fallen & (jnp.arange(N) != KEEPER) & (jnp.arange(N) != i))
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    mirror = jnp.stack([1.0, side])
    theirs = jnp.min(norm(obs.opp_pos - ball))
    defending = (theirs < jnp.min(d)) | (obs.situation == THEIR_RESTART)
    # pressers close the ball down from the side of their own goal, spread across it
    spread = jnp.stack([jnp.zeros(N), 1.2 * (rank % 2 * 2 - 1) * (rank // 2 + 1)], axis=1)
    press = cover_point(ball, 1.5) + jnp.where((rank == 0)[:, None], 0.0, spread)
    presses = defending & (ball[0] > s[DIM["press_height"]]) & (rank < s[DIM["pressers"]])
    # runners go ahead of the ball (pressers press instead while defending), or into the box
    # for a cross once the ball is in the opponent half
    box = s[DIM["flank"]] >= 0.5
    run = jnp.where(
        box & (ball[0] > 0), _row(BOX_RUNS, rank) * mirror, ball + _row(RUNS, rank) * mirror
    )
    run = jnp.minimum(run, jnp.array([HL - 1.0, jnp.inf]))
    runs = rank < s[DIM["runners"]]
    target = jnp.where(presses[:, None], press, jnp.where(runs[:, None], run, target))
    return take_ball(obs, target, taker_aim(s, obs, i))


@dataclasses.dataclass(frozen=True, eq=False)
class StyleTeam(Team):
    """A team whose skills are dimensions of its strategy vector (``speed``, ``kick_noise``)."""

    def skill(self, params):
        x = self.default_params if isinstance(params, tuple) and not params else params
        return jnp.asarray(x[DIM["speed"]], jnp.float32), jnp.asarray(
            x[DIM["kick_noise"]], jnp.float32
        )


STYLES = StyleTeam(
    "styles",
    "the attack-style space: 13 dimensions of how a team attacks and defends (a style file plays "
    "one point)",
    styles_act,
    space=SPACE,
)

IMITATIONS = {
    "direct": dict(
        depth=0.0,
        compactness=1.0,
        width=1.0,
        pressers=0.0,
        press_height=0.0,
        passing=0.0,
        carry=6.0,
        flank=0.0,
        shoot_range=12.0,
        lane=0.3,
        runners=1.0,
        speed=1.2,
        kick_noise=0.5,
    ),
    "swarm": dict(
        depth=1.0,
        compactness=0.5,
        width=0.5,
        pressers=10.0,
        press_height=-15.0,
        passing=0.0,
        carry=3.0,
        flank=0.0,
        shoot_range=34.0,
        lane=0.0,
        runners=0.0,
        speed=1.4,
        kick_noise=0.4,
    ),
    "wings": dict(
        depth=0.0,
        compactness=1.0,
        width=1.3,
        pressers=0.0,
        press_height=0.0,
        passing=0.0,
        carry=10.0,
        flank=1.0,
        shoot_range=14.0,
        lane=0.0,
        runners=2.0,
        speed=1.5,
        kick_noise=0.3,
    ),
    "passing": dict(
        depth=-1.0,
        compactness=1.0,
        width=1.2,
        pressers=0.0,
        press_height=0.0,
        passing=1.0,
        carry=3.0,
        flank=0.0,
        shoot_range=14.0,
        lane=0.3,
        runners=0.0,
        speed=1.4,
        kick_noise=0.3,
    ),
    "champion": dict(
        depth=0.0,
        compactness=1.0,
        width=1.0,
        pressers=1.0,
        press_height=-15.0,
        passing=0.0,
        carry=6.0,
        flank=0.0,
        shoot_range=13.0,
        lane=0.3,
        runners=1.0,
        speed=1.5,
        kick_noise=0.3,
    ),
}
"""The style point that imitates each built-in opponent (docs/teams.md compares their profiles):
its skills, shooting and passing, with the block moved until the goals against KKBase agree
(``champion``'s walk raised to 1.5 stands in for the covering defender the space lacks)."""


def imitation(name: str):
    """The style vector (13,) of ``IMITATIONS[name]``."""
    return jnp.array([IMITATIONS[name][n] for n in SPACE.names], jnp.float32)
