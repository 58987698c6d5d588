"""The batched match: ``init`` / ``step`` on a ``MatchState`` pytree, a whole match in one scan.

One decision step (``EngineParams.decision_steps`` physics steps of 0.02 s) is:

1. both policies act on their view (the right team's view is rotated by 180 deg);
2. kicks start and wind up; of the kicks released this step, the kicker nearest the ball sets
   the ball's velocity;
3. players walk (speed, turn, acceleration limits), and MJX steps the ball against the goals,
   nets and players' bodies, with the referee's event check after every physics step;
4. overlaps are pushed apart, falls are drawn, the referee judges, statistics are counted.

``play_matches`` vmaps a whole match over a batch of (home params, opponent params, key) and
runs it in one ``lax.scan`` under ``jit`` (docs/design.md §10: dispatching single steps from Python
was seen to hang MJX on the CPU).
"""

from __future__ import annotations

import dataclasses
import functools
import time

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from feaso_jax.engine import kicks, players, referee
from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import clip_to_field
from feaso_jax.engine.model import N_PER_TEAM, N_PLAYERS, Engine
from feaso_jax.engine.policy import KICKOFF_FORMATION, LIVE_BALL, OUR_RESTART, Team, TeamObservation, situation_for
from feaso_jax.engine.stats import PASS_METRES, MatchStats, count_cycle

TEAM_OF = jnp.arange(N_PLAYERS) >= N_PER_TEAM  # False: left (home), True: right


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class MatchState:
    data: mjx.Data  # MJX state: the ball's free joint (qpos[:7], qvel[:6]) and mocap players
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


def _kickoff_positions():
    pos = jnp.concatenate([KICKOFF_FORMATION, -KICKOFF_FORMATION])
    heading = jnp.where(TEAM_OF, jnp.pi, 0.0)
    return pos, heading


def _place_ball(data: mjx.Data, xy, z) -> mjx.Data:
    qpos = data.qpos.at[0:2].set(xy).at[2].set(z).at[3:7].set(jnp.array([1.0, 0, 0, 0]))
    return data.replace(qpos=qpos, qvel=jnp.zeros_like(data.qvel))


def init(engine: Engine, key, ball_xy=None, ball_vel=None, mode=None, last_touch=-1) -> MatchState:
    """A match at kick-off (the side of ``EngineParams.kickoff_left``), or from a given
    ball spot, ball velocity (2,) and play mode (for tests and set-piece studies)."""
    p = engine.params
    if mode is None:
        mode = pm.KICK_OFF_LEFT if p.kickoff_left else pm.KICK_OFF_RIGHT
    ball_xy = jnp.zeros(2) if ball_xy is None else jnp.asarray(ball_xy, jnp.float32)
    pos, heading = _kickoff_positions()
    data = mjx.make_data(engine.model)
    data = _place_ball(data, ball_xy, engine.field.ball_radius)
    if ball_vel is not None:
        data = data.replace(qvel=data.qvel.at[0:2].set(jnp.asarray(ball_vel, jnp.float32)))
    data = data.replace(mocap_pos=jnp.concatenate([pos, jnp.zeros((N_PLAYERS, 1))], axis=1))
    zeros = jnp.zeros(N_PLAYERS)
    return MatchState(
        data=data,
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


def _observe(s: MatchState, left: bool) -> TeamObservation:
    sign = 1.0 if left else -1.0
    own, opp = (slice(0, N_PER_TEAM), slice(N_PER_TEAM, None)) if left else (slice(N_PER_TEAM, None), slice(0, N_PER_TEAM))
    fallen = s.fallen_timer > 0
    return TeamObservation(
        own_pos=sign * s.pos[own],
        own_heading=players.wrap_angle(s.heading[own] + (0.0 if left else jnp.pi)),
        own_fallen=fallen[own],
        opp_pos=sign * s.pos[opp],
        opp_fallen=fallen[opp],
        ball_pos=sign * s.data.qpos[0:2],
        ball_vel=sign * s.data.qvel[0:2],
        situation=situation_for(s.mode, left),
        time=s.time,
    )


def _count(counts, team_mask, flag):
    """Add 1 to the team's entry of a (2,) counter where ``flag``."""
    return counts + jnp.stack([flag & ~team_mask, flag & team_mask]).astype(jnp.int32)


def _on_ball(last_player, last_pos, passes, happened, player, where):
    """A player had the ball at ``where``: count a pass when it took it over from a teammate
    at least ``PASS_METRES`` away (stats.PASS_METRES). Returns (last player, spot, passes)."""
    is_pass = (
        happened
        & (last_player >= 0)
        & (player != last_player)
        & (TEAM_OF[player] == TEAM_OF[jnp.maximum(last_player, 0)])
        & (jnp.linalg.norm(where - last_pos) >= PASS_METRES)
    )
    passes = _count(passes, TEAM_OF[player], is_pass)
    return jnp.where(happened, player, last_player), jnp.where(happened, where, last_pos), passes


def step(engine: Engine, home: Team, away: Team, home_params, away_params, s: MatchState) -> MatchState:
    """Advance one match by one decision step (see the module docstring for the order)."""
    p, field = engine.params, engine.field
    dt, dt_phys = engine.decision_dt, engine.physics_dt
    key, k_home, k_away, k_kick, k_fall = jax.random.split(s.key, 5)
    ball = s.data.qpos[0:2]

    # 1. policies, in their own frames
    a_home = home.decide(home_params, _observe(s, True), k_home)
    a_away = away.decide(away_params, _observe(s, False), k_away)
    target = clip_to_field(jnp.concatenate([a_home.target, -a_away.target]), margin=0.5)
    want_kick = jnp.concatenate([a_home.kick, a_away.kick])
    aim = jnp.concatenate([a_home.aim, -a_away.aim])

    # 2. kicks: start a wind-up, count it down, release the first that finishes
    situation = jnp.where(TEAM_OF, situation_for(s.mode, False), situation_for(s.mode, True))
    may_touch = (situation == LIVE_BALL) | (situation == OUR_RESTART)
    standing = s.fallen_timer <= 0
    start = (
        want_kick
        & standing
        & may_touch
        & (s.kick_timer <= 0)
        & kicks.kickable(s.pos, s.heading, ball, p, field.ball_radius)
    )
    timer = jnp.where(start, p.kick_windup, s.kick_timer)
    kick_aim = jnp.where(start[:, None], aim, s.kick_aim)
    timer_left = jnp.maximum(timer - dt, 0.0)
    release = (
        (timer > 0)
        & (timer_left <= 1e-6)
        & standing
        & may_touch
        & (kicks.reach(s.pos, ball, p, field.ball_radius) <= p.kick_margin)
    )
    dist_ball = jnp.linalg.norm(s.pos - ball, axis=-1)
    kicker = jnp.argmin(jnp.where(release, dist_ball, jnp.inf))
    kicked = jnp.any(release)
    kicker_right = TEAM_OF[kicker]
    (home_speed, home_noise), (away_speed, away_noise) = home.skill(home_params), away.skill(away_params)
    noise = jnp.where(kicker_right, away_noise, home_noise)
    kick_v = kicks.kick_velocity(k_kick, s.pos[kicker], s.heading[kicker], ball, kick_aim[kicker], p, field.ball_radius, noise)
    mode = jnp.where(kicked & referee.mode_in(s.mode, referee.RESTART_MODES), pm.PLAY_ON, s.mode)
    mode_time = jnp.where(mode != s.mode, 0.0, s.mode_time)
    last_touch = jnp.where(kicked, kicker_right.astype(jnp.int32), s.last_touch)
    last_player, last_player_pos, passes = _on_ball(s.last_player, s.last_player_pos, s.stats.passes, kicked, kicker, ball)
    kick_pos = jnp.where(kicked, s.kick_pos.at[kicker_right.astype(jnp.int32)].set(ball), s.kick_pos)
    stats = dataclasses.replace(s.stats, kicks=_count(s.stats.kicks, kicker_right, kicked), passes=passes)

    # the ball: held on its spot during a restart, dead after a goal, kicked otherwise
    data = s.data
    restart = referee.mode_in(mode, referee.RESTART_MODES)
    stopped = referee.mode_in(mode, pm.STOPPED)
    data = jax.lax.cond(restart, lambda d: _place_ball(d, s.restart_pos, field.ball_radius), lambda d: d, data)
    qvel = data.qvel.at[0:3].set(jnp.where(kicked, jnp.append(kick_v, 0.0), data.qvel[0:3]))
    data = data.replace(qvel=jnp.where(stopped, 0.0, qvel))

    # 3. walking, then physics with the referee's event check after every physics step
    frozen = ~standing | (timer_left > 0)
    face = jnp.where((want_kick | (timer_left > 0))[:, None], jnp.where((timer_left > 0)[:, None], kick_aim, aim), ball)
    skill = jnp.where(TEAM_OF, away_speed, home_speed)
    heading, vel = players.move(s.pos, s.heading, s.vel, target, face, frozen, dt, p, skill)
    play_on = mode == pm.PLAY_ON
    z = jnp.zeros((N_PLAYERS, 1))

    def physics(carry, j):
        d, event, event_pos = carry
        mocap = jnp.concatenate([s.pos + vel * (dt_phys * (j + 1)), z], axis=1)
        d = mjx.step(engine.model, d.replace(mocap_pos=mocap))
        e = jnp.where(play_on, referee.detect(d.qpos[0:3], field), referee.NO_EVENT)
        first = (event == referee.NO_EVENT) & (e != referee.NO_EVENT)
        return (d, jnp.where(first, e, event), jnp.where(first, d.qpos[0:2], event_pos)), None

    (data, event, event_pos), _ = jax.lax.scan(
        physics, (data, jnp.int32(referee.NO_EVENT), jnp.zeros(2)), jnp.arange(p.decision_steps)
    )
    pos = clip_to_field(players.separate(s.pos + vel * dt, p.body_radius), margin=0.5)

    # 4. falls, touches, referee, statistics
    fallen_timer, fell = players.update_falls(k_fall, s.fallen_timer, pos, vel, dt, p)
    timer_left = jnp.where(fell | release, 0.0, timer_left)
    stats = dataclasses.replace(
        stats, falls=stats.falls + jnp.stack([jnp.sum(fell & ~TEAM_OF), jnp.sum(fell & TEAM_OF)]).astype(jnp.int32)
    )
    ball = data.qpos[0:2]
    touch_d = jnp.linalg.norm(pos - ball, axis=-1)
    toucher = jnp.argmin(touch_d)
    touched = play_on & (touch_d[toucher] < p.touch_distance)
    last_touch = jnp.where(touched, TEAM_OF[toucher].astype(jnp.int32), last_touch)
    last_player, last_player_pos, passes = _on_ball(last_player, last_player_pos, stats.passes, touched, toucher, ball)
    stats = dataclasses.replace(stats, passes=passes)

    time = s.time + dt
    mode_time = mode_time + dt
    judged, spot = referee.judge(event, event_pos, last_touch, field)
    new_mode = jnp.where(play_on, judged, mode)
    goal_over = referee.mode_in(mode, (pm.GOAL_LEFT, pm.GOAL_RIGHT)) & (mode_time >= p.goal_pause - 0.5 * dt)
    new_mode = jnp.where(goal_over, jnp.where(mode == pm.GOAL_LEFT, pm.KICK_OFF_RIGHT, pm.KICK_OFF_LEFT), new_mode)
    timeout = restart & (mode_time >= p.set_piece_timeout - 0.5 * dt)
    new_mode = jnp.where(timeout, pm.PLAY_ON, new_mode)
    changed = new_mode != mode
    spot = jnp.where(goal_over, jnp.zeros(2), spot)
    restart_pos = jnp.where(changed & referee.mode_in(new_mode, referee.RESTART_MODES), spot, s.restart_pos)

    scored_right = changed & (new_mode == pm.GOAL_RIGHT)
    scored_left = changed & (new_mode == pm.GOAL_LEFT)
    stats = dataclasses.replace(
        stats,
        goals=stats.goals + jnp.stack([scored_left, scored_right]).astype(jnp.int32),
        first_goal_against_s=jnp.where(scored_right & (stats.goals[1] == 0), time, stats.first_goal_against_s),
        scoring_distance=stats.scoring_distance
        + jnp.stack(
            [
                jnp.where(scored_left, jnp.linalg.norm(kick_pos[0] - jnp.array([field.half_length, 0.0])), 0.0),
                jnp.where(scored_right, jnp.linalg.norm(kick_pos[1] + jnp.array([field.half_length, 0.0])), 0.0),
            ]
        ),
        kick_ins=_count(stats.kick_ins, new_mode == pm.KICK_IN_RIGHT, changed & referee.mode_in(new_mode, (pm.KICK_IN_LEFT, pm.KICK_IN_RIGHT))),
        corners=_count(stats.corners, new_mode == pm.CORNER_KICK_RIGHT, changed & referee.mode_in(new_mode, (pm.CORNER_KICK_LEFT, pm.CORNER_KICK_RIGHT))),
        goal_kicks=_count(stats.goal_kicks, new_mode == pm.GOAL_KICK_RIGHT, changed & referee.mode_in(new_mode, (pm.GOAL_KICK_LEFT, pm.GOAL_KICK_RIGHT))),
    )
    # a restart puts the ball on its spot at once; after the goal pause both teams are beamed
    data = jax.lax.cond(
        changed & referee.mode_in(new_mode, referee.RESTART_MODES),
        lambda d: _place_ball(d, restart_pos, field.ball_radius),
        lambda d: d,
        data,
    )
    beam_pos, beam_heading = _kickoff_positions()
    pos = jnp.where(goal_over, beam_pos, pos)
    heading = jnp.where(goal_over, beam_heading, heading)
    vel = jnp.where(goal_over, 0.0, vel)
    pos = referee.clear_players(pos, new_mode, restart_pos, field, p.body_radius)
    last_touch = jnp.where(goal_over, -1, last_touch)
    last_player = jnp.where(goal_over, -1, last_player)
    mode_time = jnp.where(changed, 0.0, mode_time)

    counted = ~referee.mode_in(new_mode, pm.STOPPED)
    stats = count_cycle(stats, data.qpos[0:2], pos[:N_PER_TEAM], pos[N_PER_TEAM:], counted, field.region_edges)
    return MatchState(
        data=data,
        pos=pos,
        heading=heading,
        vel=vel,
        fallen_timer=fallen_timer,
        kick_timer=timer_left,
        kick_aim=kick_aim,
        mode=new_mode,
        mode_time=mode_time,
        restart_pos=restart_pos,
        last_touch=last_touch,
        last_player=last_player,
        last_player_pos=last_player_pos,
        kick_pos=kick_pos,
        time=time,
        key=key,
        stats=stats,
    )


def play(engine: Engine, home: Team, away: Team, home_params, away_params, state: MatchState, n_steps: int, record=False):
    """Play ``n_steps`` decision steps of one match from ``state`` in one ``lax.scan``.

    Returns (state, frames) where frames is a ``Frame`` with a leading time axis when
    ``record`` is true, else None. The match can be continued from the returned state;
    ``finish`` ends it.
    """

    def body(s, _):
        s = step(engine, home, away, home_params, away_params, s)
        frame = None
        if record:
            frame = Frame(s.time, s.data.qpos[0:3], s.pos, s.heading, s.fallen_timer > 0, s.mode, s.stats.goals)
        return s, frame

    return jax.lax.scan(body, state, None, length=n_steps)


def finish(state: MatchState) -> MatchState:
    """The referee's final whistle: play mode GameOver."""
    return dataclasses.replace(state, mode=jnp.int32(pm.GAME_OVER))


def match_keys(seed: int, *index_arrays) -> jax.Array:
    """One PRNG key per match from the run seed and integer indices (docs/design.md §3), e.g.
    ``match_keys(seed, generation, candidate, replica, opponent)`` with broadcastable arrays.
    The key depends only on these numbers, so any batch layout gives the same matches."""
    arrays = jnp.broadcast_arrays(*[jnp.asarray(a, jnp.uint32) for a in index_arrays]) if index_arrays else []
    shape = arrays[0].shape if arrays else ()

    def one(*idx):
        k = jax.random.PRNGKey(seed)
        for i in idx:
            k = jax.random.fold_in(k, i)
        return k

    fn = one
    for _ in shape:
        fn = jax.vmap(fn)
    return fn(*arrays) if arrays else one()


@functools.lru_cache(maxsize=32)
def _batched(engine: Engine, home: Team, away: Team, n_steps: int, record: bool):
    def one(hp, ap, key):
        s0 = init(engine, key)
        final, frames = play(engine, home, away, hp, ap, s0, n_steps, record)
        return (final.stats, frames) if record else final.stats

    return jax.jit(jax.vmap(one))


def play_matches(engine: Engine, home: Team, away: Team, home_params, away_params, keys, seconds: float, record=False):
    """Play ``len(keys)`` matches of ``seconds`` game time in one jitted, vmapped call.

    ``home_params`` and ``away_params`` carry a leading batch axis (same length as ``keys``).
    Returns the batched ``MatchStats`` (and the ``Frame`` history when ``record``).
    """
    return _batched(engine, home, away, engine.steps_for(seconds), bool(record))(home_params, away_params, keys)


def compile_matches(engine: Engine, home: Team, away: Team, home_params, away_params, keys, seconds: float):
    """Compile the batched match ahead of time for these shapes.

    Returns (compiled function of (home_params, away_params, keys), seconds spent compiling);
    with the persistent cache on (``feaso_jax.compile_cache``) a second process loads it.
    """
    t0 = time.perf_counter()
    fn = _batched(engine, home, away, engine.steps_for(seconds), False)
    compiled = fn.lower(home_params, away_params, keys).compile()
    return compiled, time.perf_counter() - t0


LANES = 16
"""Every device's share of a call is padded to a multiple of this many matches. XLA's CPU code
runs an elementwise loop in SIMD vectors (up to 16 float32 lanes with AVX-512) and the last
(size mod width) elements in scalar code, whose transcendental functions round differently in
the last bit; a match in that scalar tail of a batch of 6 and in a vector of a batch of 24 can
then end one possession count apart (seen in tests/test_sweep.py before this padding). With
whole vectors only, a match's result is the same in any batch: alone, packed with other runs,
or on any number of devices."""


CPU_CALL_LIMIT = 1024
"""The most matches one device call plays on a CPU. With jax 0.10.2's XLA on the 2-core CPU a
single call of ~3 000 short matches never returns (every Eigen worker idle, the host waiting in
``block_until_ready``), while 2 600 finish; throughput is already at its best near 1 024 (the
throughput table), so every CPU call is cut to this size, which costs nothing."""


def call_size(batch_size: int, total: int, devices=None) -> int:
    """The matches per device call for ``total`` matches asked in calls of ``batch_size`` (0: all
    at once), at most ``CPU_CALL_LIMIT`` per CPU device."""
    size = min(batch_size or total, total)
    devices = jax.devices() if devices is None else devices
    limit = CPU_CALL_LIMIT * len(devices)
    if devices[0].platform == "cpu" and size > limit:
        calls = -(-total // limit)  # as few calls as the limit allows, of equal size (little padding)
        size = -(-total // calls)
    return max(size, 1)


def padded(n: int) -> int:
    """``n`` matches rounded up to whole SIMD vectors (``LANES``)."""
    return n + -n % LANES


def play_in_batches(engine: Engine, home: Team, away: Team, home_params, away_params, keys, seconds: float,
                    batch_size: int = 0, on_batch=None):
    """``play_matches`` over ``len(keys)`` matches in device calls of at most ``batch_size``
    (0: all at once; on a CPU at most ``CPU_CALL_LIMIT``), compiled once: every call is padded to
    whole ``LANES`` and the last to the call size with copies of the last match, so a match's
    result does not depend on how many were asked for.

    ``on_batch(done, total)`` is called after each device call (a progress display). Returns
    (``MatchStats`` on the host with a leading axis of ``len(keys)``, compile seconds, play
    seconds after the compile).
    """
    total = int(keys.shape[0])
    batch = padded(call_size(batch_size, total, jax.devices()[:1]))
    compiled, compile_s, parts = None, 0.0, []
    t0 = time.perf_counter()
    for start in range(0, total, batch):
        idx = jnp.minimum(jnp.arange(start, start + batch), total - 1)
        hp, ap = jax.tree.map(lambda a: a[idx], home_params), jax.tree.map(lambda a: a[idx], away_params)
        if compiled is None:
            compiled, compile_s = compile_matches(engine, home, away, hp, ap, keys[idx], seconds)
            t0 = time.perf_counter()
        n = min(batch, total - start)
        parts.append(jax.tree.map(lambda a: np.asarray(a)[:n], jax.device_get(compiled(hp, ap, keys[idx]))))
        if on_batch is not None:
            on_batch(start + n, total)
    stats = jax.tree.map(lambda *a: np.concatenate(a), *parts)
    return stats, compile_s, time.perf_counter() - t0
