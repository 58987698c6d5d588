"""The opponent teams (docs/design.md §5): five styles of attack, each a pure JAX policy, each
calibrated (skills and decisions, never the referee) to score at least 0.5 goals per 300 s
match against KKBase and to punish a random defence (``feaso opponents --profile``).

Every team is written in its own frame, attacking the goal at x = +15. They share a goalkeeper
that tracks the ball on its goal line and a ball taker (the nearest standing outfield player,
or the keeper inside its own penalty area); they differ in where the other players stand and in
what the taker does with the ball:

``direct``   the training opponent (the paper's RoboCanes, section 5.1), with a 20 % faster
             walk and half the kick noise: clears 10 m balls out of its half, dribbles at the
             goal into the most open direction, shoots through the widest open lane from 12 m,
             and keeps a second player running ahead of the ball.
``swarm``    every outfield player chases the ball (the paper's team A); the taker shoots through
             the widest lane from anywhere; a 40 % faster walk and 60 % less kick noise.
``wings``    carries the ball 10 m at a time up the touchlines and crosses from the wide final
             third to a striker running to the far post (or one at the edge of the area), who
             shoots first time from 14 m; a 50 % faster walk and 70 % less kick noise.
``passing``  passes to the most open teammate ahead of the ball, and shoots through an open lane
             from 14 m; a 40 % faster walk and 70 % less kick noise.
``champion`` ``direct``'s plan with a 40 % faster walk, 70 % less kick noise, shots from 13 m,
             and its second player covering the way to goal when the opponent has the ball.
"""

from __future__ import annotations

import jax.numpy as jnp

from feaso_jax.engine.field import FIELD, clip_to_field, in_penalty_area
from feaso_jax.engine.policy import (
    LIVE_BALL,
    OUR_RESTART,
    THEIR_RESTART,
    Team,
    TeamAction,
    behind_ball,
    nearest_player,
    with_player,
)
from feaso_jax.engine.vectors import dot, norm

HL, HW = FIELD.half_length, FIELD.half_width
POST_Y = 0.5 * FIELD.goal_width
N = 11
KEEPER = 0


def _beyond(ball, point, extra):
    """A point ``extra`` metres past ``point`` on the line from the ball: a kick aimed there
    still has pace when it reaches ``point`` (the kick's speed grows with the aimed distance)."""
    u = point - ball
    return point + extra * u / jnp.maximum(norm(u), 1e-6)


def lane_clearance(ball, points, opp_pos):
    """For each of ``points`` (k, 2): how close (m) an opponent comes to the segment from the
    ball to that point, counting only opponents between the two (the pass or shot lane)."""
    u = points - ball
    length = jnp.maximum(norm(u), 1e-6)
    u = u / length[:, None]
    rel = opp_pos[None] - ball  # (1, 11, 2)
    along = dot(rel, u[:, None])  # (k, 11)
    across = jnp.abs(rel[..., 0] * u[:, None, 1] - rel[..., 1] * u[:, None, 0])
    between = (along > 0) & (along < length[:, None] + 0.5)
    return jnp.min(jnp.where(between, across, jnp.inf), axis=1)


SHOT_TARGETS = jnp.array([[HL, 0.65 * POST_Y], [HL, 0.0], [HL, -0.65 * POST_Y]])


def best_shot(ball, opp_pos):
    """The goal target (inside a post or the centre) with the widest lane, its aim point a
    little past the line (a shot keeps its pace), and that lane's clearance in metres."""
    clear = lane_clearance(ball, SHOT_TARGETS, opp_pos)
    j = jnp.argmax(clear)
    return _beyond(ball, SHOT_TARGETS[j], 3.0), clear[j]


def best_dribble(ball, opp_pos, length=3.5):
    """A short kick toward the goal, turned up to 60 deg to the side with the most room."""
    goal_dir = jnp.arctan2(-ball[1], HL - ball[0])
    angles = goal_dir + jnp.radians(jnp.array([0.0, 30.0, -30.0, 60.0, -60.0]))
    points = ball + length * jnp.stack([jnp.cos(angles), jnp.sin(angles)], axis=1)
    points = clip_to_field(points, margin=-0.5)
    room = jnp.minimum(lane_clearance(ball, points, opp_pos), 3.0)
    score = room - 0.01 * jnp.abs(angles - goal_dir) * 57.3 / 30.0  # prefer straight when equal
    return points[jnp.argmax(score)]


def distance_to_goal(ball):
    return norm(jnp.array([HL, 0.0]) - ball)


def formation(base, ball, shift):
    """Targets ``base`` (11, 2) moved by ``shift`` (2,) x the ball position, keeper on its line."""
    keeper = jnp.stack([-HL + 0.5, jnp.clip(0.3 * ball[1], -0.9, 0.9)])
    return clip_to_field(base + shift * ball, margin=-0.3).at[KEEPER].set(keeper)


def taker(obs):
    """The player who plays the ball: the nearest standing one, the keeper only inside its area."""
    keeper_may = in_penalty_area(obs.ball_pos)
    available = ~obs.own_fallen & ((jnp.arange(N) != KEEPER) | keeper_may)
    return nearest_player(obs.own_pos, obs.ball_pos, available)


def take_ball(obs, target, aim, runners=None):
    """The common ball-taking rule: when the team may play the ball, the taker walks behind it
    (on the far side from ``aim``) and kicks; ``runners`` (player, point) pairs override targets."""
    i = taker(obs)
    takes = (obs.situation == LIVE_BALL) | (obs.situation == OUR_RESTART)
    for j, point in runners or ():
        target = with_player(target, j, point)
    target = jnp.where(takes, with_player(target, i, behind_ball(obs.ball_pos, aim, 0.3)), target)
    kick = (jnp.arange(N) == i) & takes
    return TeamAction(target=clip_to_field(target), kick=kick, aim=jnp.broadcast_to(aim, (N, 2)))


def _second(obs, first):
    """The standing outfield player nearest the ball other than ``first``."""
    available = ~obs.own_fallen & (jnp.arange(N) != KEEPER) & (jnp.arange(N) != first)
    return nearest_player(obs.own_pos, obs.ball_pos, available)


# ---------------------------------------------------------------------------------------------
# direct attack (the training opponent) and the champion

DIRECT_BASE = jnp.array(
    [
        [-14.5, 0.0],  # keeper
        [-10.0, 3.0],
        [-10.0, -3.0],
        [-8.0, 0.0],  # three defenders
        [-3.0, 5.0],
        [-3.0, -5.0],
        [-2.0, 0.0],  # three midfielders
        [2.0, 6.0],
        [2.0, -6.0],
        [4.0, 2.0],
        [4.0, -2.0],  # four attackers
    ]
)


def cover_point(ball, distance):
    """A point ``distance`` from the ball on the way to our own goal (where a defender blocks)."""
    own_goal = jnp.array([-HL, 0.0])
    return ball + distance * (own_goal - ball) / jnp.maximum(norm(own_goal - ball), 1e-6)


def shot_or(ball, opp_pos, shoot_from, lane, otherwise):
    """The widest shot when within ``shoot_from`` metres of the goal with a lane wider than
    ``lane`` m (or from point-blank range, 4 m); otherwise the aim ``otherwise``."""
    aim, clear = best_shot(ball, opp_pos)
    dist = distance_to_goal(ball)
    return jnp.where((dist < shoot_from) & ((clear > lane) | (dist < 4.0)), aim, otherwise)


def shoot_or_dribble(ball, opp_pos, shoot_from):
    """Shoot through the widest lane when within ``shoot_from`` metres and the lane is open (or
    from point-blank range); otherwise play into space toward the goal: a 10 m ball out of our
    own half; in theirs a 6 m ball, or a 3.5 m dribble when an opponent is within 2 m."""
    pressed = jnp.min(norm(opp_pos - ball)) < 2.0
    length = jnp.where(ball[0] < 0, 10.0, jnp.where(pressed, 3.5, 6.0))
    return shot_or(ball, opp_pos, shoot_from, 0.3, best_dribble(ball, opp_pos, length))


DIRECT_COVER = 3  # the defender who stands between the ball and our goal


def _direct_plan(obs, shoot_from, press):
    ball = obs.ball_pos
    target = formation(DIRECT_BASE, ball, jnp.array([0.8, 0.4]))
    target = target.at[DIRECT_COVER].set(
        jnp.where(ball[0] < 0, cover_point(ball, 3.0), target[DIRECT_COVER])
    )
    aim = shoot_or_dribble(ball, obs.opp_pos, shoot_from)
    # the second player runs ahead of the ball to collect the dribble
    run = ball + jnp.array([3.5, -1.5 * jnp.sign(ball[1])])
    if press:
        # ... or, while the opponent is nearer the ball, covers the way to our goal
        ours = jnp.min(norm(obs.own_pos - ball))
        theirs = jnp.min(norm(obs.opp_pos - ball))
        pressing = (theirs < ours) | (obs.situation == THEIR_RESTART)
        run = jnp.where(pressing, cover_point(ball, 1.5), run)
    return take_ball(obs, target, aim, [(_second(obs, taker(obs)), run)])


def direct_act(params, obs, key):
    del params, key
    return _direct_plan(obs, shoot_from=12.0, press=False)


def champion_act(params, obs, key):
    del params, key
    return _direct_plan(obs, shoot_from=13.0, press=True)


# ---------------------------------------------------------------------------------------------
# swarm


def swarm_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    # everyone heads for the ball from its own side, a little spread so they do not stack
    spread = jnp.stack([-0.8 * jnp.ones(N), jnp.linspace(-2.0, 2.0, N)], axis=1)
    target = formation(jnp.broadcast_to(ball, (N, 2)) + spread, ball, jnp.zeros(2))
    # the taker shoots from wherever it is, through the widest lane to goal
    return take_ball(obs, target, best_shot(ball, obs.opp_pos)[0])


# ---------------------------------------------------------------------------------------------
# wing play with crosses

WINGS_BASE = jnp.array(
    [
        [-14.5, 0.0],  # keeper
        [-10.0, 2.5],
        [-10.0, -2.5],  # two centre backs
        [-6.0, 6.0],
        [-6.0, -6.0],  # full backs
        [-2.0, 0.0],  # holding midfielder
        [0.0, 7.5],
        [0.0, -7.5],  # wingers on the touchlines
        [3.0, 0.0],  # playmaker
        [6.0, 1.5],
        [6.0, -1.5],  # strikers
    ]
)
STRIKERS = (9, 10)
FAR_POST_RUN = jnp.array([HL - 3.0, -2.0])  # m, for a cross from the +y wing (mirrored for -y)
NEAR_RUN = jnp.array([HL - 6.5, 1.0])  # m, the second striker, at the edge of the area
WINGS_SHOOT_FROM = 14.0  # m: strikers shoot first time inside this range of the goal centre
WINGS_CARRY = 10.0  # m: how far up the wing each kick carries the ball


def wings_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    target = formation(WINGS_BASE, ball, jnp.array([0.6, 0.2]))
    side = jnp.where(ball[1] >= 0, 1.0, -1.0)
    attacking = ball[0] > 0
    # while the ball is in the opponent half, one striker runs to the far post (away from the
    # ball's wing, where a defence that shifts to the ball leaves room), one to the edge of the area
    mirror = jnp.stack([1.0, side])
    for j, spot in zip(STRIKERS, (FAR_POST_RUN * mirror, NEAR_RUN * mirror)):
        target = target.at[j].set(jnp.where(attacking, spot, target[j]))
    wide = jnp.abs(ball[1]) > 4.0
    final_third = ball[0] > HL / 3
    close = (distance_to_goal(ball) < WINGS_SHOOT_FROM) & (jnp.abs(ball[1]) < 5.0)
    to_wing = jnp.stack([jnp.minimum(ball[0] + WINGS_CARRY, HL - 1.0), side * 7.5])
    # the cross goes to the far-post runner, or the edge of the area when its lane is blocked
    runners = obs.own_pos[jnp.array(STRIKERS)]
    open_lane = lane_clearance(ball, runners, obs.opp_pos)
    # the far post unless 1 m less open
    cross = runners[jnp.argmax(open_lane + jnp.array([1.0, 0.0]))]
    aim = jnp.where(
        close, best_shot(ball, obs.opp_pos)[0], jnp.where(wide & final_third, cross, to_wing)
    )
    return take_ball(obs, target, aim)


# ---------------------------------------------------------------------------------------------
# passing

PASSING_BASE = jnp.array(
    [
        [-14.5, 0.0],  # keeper
        [-10.0, 4.0],
        [-10.0, -4.0],
        [-11.0, 0.0],  # back three
        [-5.0, 6.5],
        [-5.0, -6.5],
        [-4.0, 0.0],  # midfield triangle
        [1.0, 4.0],
        [1.0, -4.0],  # inside forwards
        [5.0, 7.0],
        [5.0, -7.0],  # wide forwards
    ]
)


PASSING_SHOOT_FROM = 14.0  # m: a shot through an open lane from inside this range


def pass_target(obs, passer):
    """The teammate the passer should find: 3-12 m away, ahead of the ball if possible, far from
    every opponent and from the pass line. Returns (index, score)."""
    ball = obs.ball_pos
    mates = obs.own_pos
    d = norm(mates - ball)
    # how free each teammate is: distance from its nearest opponent, and an open pass lane
    free = jnp.min(norm(mates[:, None] - obs.opp_pos[None]), axis=1)
    blocked = lane_clearance(ball, mates, obs.opp_pos) < 1.0
    progress = mates[:, 0] - ball[0]
    score = progress + 1.5 * jnp.minimum(free, 4.0) - 6.0 * blocked
    ok = (
        (d > 3.0)
        & (d < 12.0)
        & ~obs.own_fallen
        & (jnp.arange(N) != passer)
        & (jnp.arange(N) != KEEPER)
    )
    score = jnp.where(ok, score, -jnp.inf)
    j = jnp.argmax(score)
    return j, score[j]


def passing_act(params, obs, key):
    del params, key
    ball = obs.ball_pos
    target = formation(PASSING_BASE, ball, jnp.array([0.7, 0.3]))
    i = taker(obs)
    j, score = pass_target(obs, i)
    # shoot through an open lane from 9 m; else lead the best receiver toward the goal, or
    # carry the ball into space when nobody is free
    lead = obs.own_pos[j] + jnp.array([0.7, 0.0])
    aim = jnp.where(score > 0, lead, best_dribble(ball, obs.opp_pos, 3.0))
    shot, clear = best_shot(ball, obs.opp_pos)
    shoot = (distance_to_goal(ball) < PASSING_SHOOT_FROM) & (
        (clear > 0.3) | (distance_to_goal(ball) < 4.0)
    )
    aim = jnp.where(shoot, shot, aim)
    return take_ball(obs, target, aim)


DIRECT = Team(
    "direct",
    "dribbles at goal into open space, shoots through an open lane from 12 m, a runner ahead",
    direct_act,
    speed=1.2,
    kick_noise=0.5,
)
SWARM = Team(
    "swarm",
    "every outfield player chases the ball; shoots through the widest lane from anywhere",
    swarm_act,
    speed=1.4,
    kick_noise=0.4,
)
WINGS = Team(
    "wings",
    "carries the ball up the touchlines and crosses to a far-post runner; shoots from 14 m",
    wings_act,
    speed=1.5,
    kick_noise=0.3,
)
PASSING = Team(
    "passing",
    "passes to the most open teammate ahead of the ball; shoots through an open lane from 14 m",
    passing_act,
    speed=1.4,
    kick_noise=0.3,
)
CHAMPION = Team(
    "champion",
    "direct attack, shoots from 13 m, a second player covers the way to goal when defending",
    champion_act,
    speed=1.4,
    kick_noise=0.3,
)
OPPONENTS = (DIRECT, SWARM, WINGS, PASSING, CHAMPION)
TRAINING_OPPONENT = DIRECT
