"""The five phases of one decision step, each a pure function of the ``MatchState``:

1. ``decide``: both policies act on their view (the right team's view is rotated by 180 deg);
2. ``kick``: kicks start and wind up; of the kicks released this step, the kicker nearest the
   ball sets the ball's velocity;
3. ``move``: players walk (speed, turn, acceleration limits), and the physics backend
   (``engine.physics``: MuJoCo's contact model for the ball, or MJX's full pipeline) steps the ball
   against the goals, nets and players' bodies, with the referee's event check after every physics
   step; overlaps are pushed apart;
4. ``fall_and_touch``: falls are drawn, the nearest player touches a live ball;
5. ``judge``: the referee decides restarts, goals and kick-offs (``stats.count_events``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from feaso_jax.engine import kicks, players, referee
from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import clip_to_field
from feaso_jax.engine.match_state import TEAM_OF, MatchState, kickoff_positions
from feaso_jax.engine.model import N_PER_TEAM, Engine
from feaso_jax.engine.policy import (
    LIVE_BALL,
    OUR_RESTART,
    Team,
    TeamObservation,
    situation_for,
    with_player,
)
from feaso_jax.engine.stats import count_events, count_pass, count_team
from feaso_jax.engine.vectors import norm


def observe(s: MatchState, left: bool) -> TeamObservation:
    sign = 1.0 if left else -1.0
    own, opp = (
        (slice(0, N_PER_TEAM), slice(N_PER_TEAM, None))
        if left
        else (slice(N_PER_TEAM, None), slice(0, N_PER_TEAM))
    )
    fallen = s.fallen_timer > 0
    return TeamObservation(
        own_pos=sign * s.pos[own],
        own_heading=players.wrap_angle(s.heading[own] + (0.0 if left else jnp.pi)),
        own_fallen=fallen[own],
        opp_pos=sign * s.pos[opp],
        opp_fallen=fallen[opp],
        ball_pos=sign * s.ball.pos[0:2],
        ball_vel=sign * s.ball.vel[0:2],
        situation=situation_for(s.mode, left),
        time=s.time,
    )


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Intent:
    """What the two teams asked for this decision step, in the world frame (22 players)."""

    target: jax.Array  # (22, 2) where each player walks to, m
    kick: jax.Array  # (22,) bool: kick when the ball is kickable
    aim: jax.Array  # (22, 2) where a kick should send the ball
    invalid: jax.Array  # (2,) int: 1 where a team gave a non-finite target or aim for any player


def decide(
    home: Team, away: Team, home_params, away_params, s: MatchState, k_home, k_away
) -> Intent:
    """Phase 1: both policies act on their own view (the right team's rotated by 180 deg). A
    player whose target or aim is not a number (a team file's NaN) stands where it is and does
    not kick, and the step is counted against its team (``MatchStats.invalid_decisions``)."""
    a_home = home.decide(home_params, observe(s, True), k_home)
    a_away = away.decide(away_params, observe(s, False), k_away)
    target, aim = (
        jnp.concatenate([a_home.target, -a_away.target]),
        jnp.concatenate([a_home.aim, -a_away.aim]),
    )
    ok = jnp.isfinite(target).all(-1) & jnp.isfinite(aim).all(-1)
    return Intent(
        target=clip_to_field(jnp.where(ok[:, None], target, s.pos), margin=0.5),
        kick=jnp.concatenate([a_home.kick, a_away.kick]) & ok,
        aim=jnp.where(ok[:, None], aim, 0.0),
        invalid=jnp.stack([~ok[:N_PER_TEAM].all(), ~ok[N_PER_TEAM:].all()]).astype(jnp.int32),
    )


def kick(engine: Engine, s: MatchState, intent: Intent, kick_noise, key):
    """Phase 2: kicks start their wind-up and count down; of those released this step the
    kicker nearest the ball sets the ball's velocity (a restart's kick puts the ball in play),
    with its team's ``kick_noise`` (home, away). The ball is held on its spot during a restart
    and dead while play is stopped. Returns (state, which players released a kick)."""
    p, field, dt, physics = engine.params, engine.field, engine.decision_dt, engine.physics
    ball = s.ball.pos[0:2]
    situation = jnp.where(TEAM_OF, situation_for(s.mode, False), situation_for(s.mode, True))
    may_touch = (situation == LIVE_BALL) | (situation == OUR_RESTART)
    standing = s.fallen_timer <= 0
    start = (
        intent.kick
        & standing
        & may_touch
        & (s.kick_timer <= 0)
        & kicks.kickable(s.pos, s.heading, ball, p, field.ball_radius)
    )
    timer = jnp.where(start, p.kick_windup, s.kick_timer)
    kick_aim = jnp.where(start[:, None], intent.aim, s.kick_aim)
    timer_left = jnp.maximum(timer - dt, 0.0)
    release = (
        (timer > 0)
        & (timer_left <= 1e-6)
        & standing
        & may_touch
        & (kicks.reach(s.pos, ball, p, field.ball_radius) <= p.kick_margin)
    )
    kicker = jnp.argmin(jnp.where(release, norm(s.pos - ball), jnp.inf))
    kicked = jnp.any(release)
    kicker_right = TEAM_OF[kicker]
    noise = jnp.where(kicker_right, kick_noise[1], kick_noise[0])
    kick_v = kicks.kick_velocity(
        key, s.pos[kicker], s.heading[kicker], ball, kick_aim[kicker], p, field.ball_radius, noise
    )
    mode = jnp.where(kicked & pm.mode_in(s.mode, referee.RESTART_MODES), pm.PLAY_ON, s.mode)
    last_player, last_player_pos, passes = count_pass(
        s.last_player, s.last_player_pos, s.stats.passes, kicked, kicker, ball, TEAM_OF
    )

    b = jax.lax.cond(
        pm.mode_in(mode, referee.RESTART_MODES),
        lambda b: physics.place(b, s.restart_pos, field.ball_radius),
        lambda b: b,
        s.ball,
    )
    b = physics.set_velocity(b, jnp.where(kicked, jnp.append(kick_v, 0.0), b.vel))
    b = physics.halt(b, pm.mode_in(mode, pm.STOPPED))
    return dataclasses.replace(
        s,
        ball=b,
        kick_timer=timer_left,
        kick_aim=kick_aim,
        mode=mode,
        mode_time=jnp.where(mode != s.mode, 0.0, s.mode_time),
        last_touch=jnp.where(kicked, kicker_right.astype(jnp.int32), s.last_touch),
        last_player=last_player,
        last_player_pos=last_player_pos,
        # the kicking team's row
        kick_pos=jnp.where(
            kicked, with_player(s.kick_pos, kicker_right.astype(jnp.int32), ball), s.kick_pos
        ),
        stats=dataclasses.replace(
            s.stats, kicks=count_team(s.stats.kicks, kicker_right, kicked), passes=passes
        ),
    ), release


def move(engine: Engine, s: MatchState, intent: Intent, speed):
    """Phase 3: players walk toward their targets (speed, turn and acceleration limits times
    their team's ``speed`` (home, away); a player winding up a kick or lying down stands still),
    and the physics steps the ball against goals, nets and bodies ``decision_steps`` times, the
    referee's event check after each physics step while the ball is live. Returns (state,
    the first event of the step and the ball's spot then)."""
    p, dt, dt_phys = engine.params, engine.decision_dt, engine.physics_dt
    ball = s.ball.pos[0:2]
    winding = s.kick_timer > 0
    frozen = (s.fallen_timer > 0) | winding
    face = jnp.where(
        (intent.kick | winding)[:, None], jnp.where(winding[:, None], s.kick_aim, intent.aim), ball
    )
    heading, vel = players.move(
        s.pos,
        s.heading,
        s.vel,
        intent.target,
        face,
        frozen,
        dt,
        p,
        jnp.where(TEAM_OF, speed[1], speed[0]),
    )
    play_on = s.mode == pm.PLAY_ON

    @jax.named_scope("physics")
    def physics(carry, j):
        b, event, event_pos = carry
        b = engine.physics.step(b, s.pos + vel * (dt_phys * (j + 1)))
        e = jnp.where(play_on, referee.detect(b.pos, engine.field), referee.NO_EVENT)
        first = (event == referee.NO_EVENT) & (e != referee.NO_EVENT)
        return (b, jnp.where(first, e, event), jnp.where(first, b.pos[0:2], event_pos)), None

    (b, event, event_pos), _ = jax.lax.scan(
        physics,
        (s.ball, jnp.int32(referee.NO_EVENT), jnp.zeros(2)),
        jnp.arange(p.decision_steps),
        unroll=p.physics_unroll,
    )
    pos = clip_to_field(players.separate(s.pos + vel * dt, p.body_radius), margin=0.5)
    return dataclasses.replace(s, ball=b, pos=pos, heading=heading, vel=vel), (event, event_pos)


def fall_and_touch(engine: Engine, s: MatchState, released, key) -> MatchState:
    """Phase 4: falls are drawn (a fall or a released kick ends the wind-up), and the player
    nearest a live ball within touch distance touches it (the last touch decides restarts; a
    touch from a teammate far enough away is a pass)."""
    p = engine.params
    fallen_timer, fell = players.update_falls(
        key, s.fallen_timer, s.pos, s.vel, engine.decision_dt, p
    )
    falls = s.stats.falls + jnp.stack([jnp.sum(fell & ~TEAM_OF), jnp.sum(fell & TEAM_OF)]).astype(
        jnp.int32
    )
    ball = s.ball.pos[0:2]
    touch_d = norm(s.pos - ball)
    toucher = jnp.argmin(touch_d)
    touched = (s.mode == pm.PLAY_ON) & (touch_d[toucher] < p.touch_distance)
    last_player, last_player_pos, passes = count_pass(
        s.last_player, s.last_player_pos, s.stats.passes, touched, toucher, ball, TEAM_OF
    )
    return dataclasses.replace(
        s,
        fallen_timer=fallen_timer,
        kick_timer=jnp.where(fell | released, 0.0, s.kick_timer),
        last_touch=jnp.where(touched, TEAM_OF[toucher].astype(jnp.int32), s.last_touch),
        last_player=last_player,
        last_player_pos=last_player_pos,
        stats=dataclasses.replace(s.stats, falls=falls, passes=passes),
    )


def judge(engine: Engine, s: MatchState, event, event_pos) -> MatchState:
    """Phase 5: the clock runs and the referee judges: the step's first event while the ball
    was live (goal, kick-in, corner, goal kick), the end of a goal's pause (kick-off for the
    team that conceded, both teams beamed to their kick-off formation), a restart not taken in
    time (play on). A new restart puts the ball on its spot and clears the players from it.
    Goals, the first goal against, the scoring distance and the restarts awarded are counted."""
    p, field, dt = engine.params, engine.field, engine.decision_dt
    mode = s.mode
    time = s.time + dt
    mode_time = s.mode_time + dt
    judged, spot = referee.judge(event, event_pos, s.last_touch, field)
    new_mode = jnp.where(mode == pm.PLAY_ON, judged, mode)
    goal_over = pm.mode_in(mode, (pm.GOAL_LEFT, pm.GOAL_RIGHT)) & (
        mode_time >= p.goal_pause - 0.5 * dt
    )
    new_mode = jnp.where(
        goal_over, jnp.where(mode == pm.GOAL_LEFT, pm.KICK_OFF_RIGHT, pm.KICK_OFF_LEFT), new_mode
    )
    timeout = pm.mode_in(mode, referee.RESTART_MODES) & (
        mode_time >= p.set_piece_timeout - 0.5 * dt
    )
    new_mode = jnp.where(timeout, pm.PLAY_ON, new_mode)
    changed = new_mode != mode
    spot = jnp.where(goal_over, jnp.zeros(2), spot)
    new_restart = changed & pm.mode_in(new_mode, referee.RESTART_MODES)
    restart_pos = jnp.where(new_restart, spot, s.restart_pos)
    stats = count_events(s.stats, mode, new_mode, time, s.kick_pos, field)
    b = jax.lax.cond(
        new_restart,
        lambda b: engine.physics.place(b, restart_pos, field.ball_radius),
        lambda b: b,
        s.ball,
    )
    beam_pos, beam_heading = kickoff_positions()
    pos = jnp.where(goal_over, beam_pos, s.pos)
    return dataclasses.replace(
        s,
        ball=b,
        pos=referee.clear_players(pos, new_mode, restart_pos, field, p.body_radius),
        heading=jnp.where(goal_over, beam_heading, s.heading),
        vel=jnp.where(goal_over, 0.0, s.vel),
        mode=new_mode,
        mode_time=jnp.where(changed, 0.0, mode_time),
        restart_pos=restart_pos,
        last_touch=jnp.where(goal_over, -1, s.last_touch),
        last_player=jnp.where(goal_over, -1, s.last_player),
        time=time,
        stats=stats,
    )
