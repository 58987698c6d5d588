"""The batched match: ``step`` on a ``MatchState`` pytree (``engine.match_state``), a whole
match in one scan.

One decision step (``EngineParams.decision_steps`` physics steps of 0.02 s) is the five phases
of ``engine.phases``, each a pure function of the ``MatchState``: the policies decide, kicks are
taken, players move and the ball's physics steps, falls and touches, the referee judges; then the
cycle's statistics are counted (``stats.count_cycle``).

``play_matches`` vmaps a whole match over a batch of (home params, opponent params, key) and
runs it in one ``lax.scan`` under ``jit`` (dispatching single steps from Python was seen to
hang MJX on the CPU).
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp

from feaso_jax.engine import phases
from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.match_state import Frame, MatchState, init
from feaso_jax.engine.model import N_PER_TEAM, Engine
from feaso_jax.engine.policy import (
    Team,
)
from feaso_jax.engine.stats import count_cycle


def step(
    engine: Engine, home: Team, away: Team, home_params, away_params, s: MatchState
) -> MatchState:
    """Advance one match by one decision step: decide, kick, move (with the physics), fall and
    touch, judge, then count the cycle's statistics (possession, the ball's region). Each phase
    is a ``jax.named_scope`` of that name (``physics`` within ``move``), so that a profile can
    say which phase a device kernel belongs to (``perf/step_latency.py --profile``)."""
    with jax.named_scope("decide"):
        key, k_home, k_away, k_kick, k_fall = jax.random.split(s.key, 5)
        (home_speed, home_noise), (away_speed, away_noise) = (
            home.skill(home_params),
            away.skill(away_params),
        )
        intent = phases.decide(home, away, home_params, away_params, s, k_home, k_away)
    with jax.named_scope("kick"):
        s, released = phases.kick(engine, s, intent, (home_noise, away_noise), k_kick)
    with jax.named_scope("move"):
        s, (event, event_pos) = phases.move(engine, s, intent, (home_speed, away_speed))
    with jax.named_scope("fall_and_touch"):
        s = phases.fall_and_touch(engine, s, released, k_fall)
    with jax.named_scope("judge"):
        s = phases.judge(engine, s, event, event_pos)
    with jax.named_scope("count"):
        counted = ~pm.mode_in(s.mode, pm.STOPPED)
        stats = count_cycle(
            s.stats,
            s.ball.pos[0:2],
            s.pos[:N_PER_TEAM],
            s.pos[N_PER_TEAM:],
            counted,
            engine.field.region_edges,
        )
        stats = dataclasses.replace(
            stats, invalid_decisions=stats.invalid_decisions + intent.invalid
        )
    return dataclasses.replace(s, key=key, stats=stats)


def play(
    engine: Engine,
    home: Team,
    away: Team,
    home_params,
    away_params,
    state: MatchState,
    n_steps: int,
    record=False,
):
    """Play ``n_steps`` decision steps of one match from ``state`` in one ``lax.scan``.

    Returns (state, frames) where frames is a ``Frame`` with a leading time axis when
    ``record`` is true, else None. The match can be continued from the returned state;
    ``finish`` ends it.
    """

    def body(s, _):
        s = step(engine, home, away, home_params, away_params, s)
        frame = None
        if record:
            frame = Frame(
                s.time, s.ball.pos, s.pos, s.heading, s.fallen_timer > 0, s.mode, s.stats.goals
            )
        return s, frame

    return jax.lax.scan(
        body, state, None, length=n_steps, unroll=min(engine.params.scan_unroll, max(n_steps, 1))
    )


def finish(state: MatchState) -> MatchState:
    """The referee's final whistle: play mode GameOver."""
    return dataclasses.replace(state, mode=jnp.int32(pm.GAME_OVER))


def match_keys(seed: int, *index_arrays) -> jax.Array:
    """One PRNG key per match from the run seed and integer indices (docs/design.md §3), e.g.
    ``match_keys(seed, generation, candidate, replica, opponent)`` with broadcastable arrays.
    The key depends only on these numbers, so any batch layout gives the same matches."""
    arrays = (
        jnp.broadcast_arrays(*[jnp.asarray(a, jnp.uint32) for a in index_arrays])
        if index_arrays
        else []
    )
    shape = arrays[0].shape if arrays else ()

    def one(*idx):
        k = jax.random.PRNGKey(seed)
        for i in idx:
            # a barrier between the hashes: XLA's simplifier otherwise circles for ~10 s over the
            # chain of straight-line threefry rounds (``xla_cpu.unroll_threefry``); same keys
            k = jax.lax.optimization_barrier(jax.random.fold_in(k, i))
        return k

    fn = one
    for _ in shape:
        fn = jax.vmap(fn)
    return fn(*arrays) if arrays else one()


@functools.lru_cache(maxsize=32)
def batched(engine: Engine, home: Team, away: Team, n_steps: int, record: bool):
    def one(hp, ap, key):
        s0 = init(engine, key)
        final, frames = play(engine, home, away, hp, ap, s0, n_steps, record)
        return (final.stats, frames) if record else final.stats

    return jax.jit(jax.vmap(one))


def play_matches(
    engine: Engine,
    home: Team,
    away: Team,
    home_params,
    away_params,
    keys,
    seconds: float,
    record=False,
):
    """Play ``len(keys)`` matches of ``seconds`` game time in one jitted, vmapped call.

    ``home_params`` and ``away_params`` carry a leading batch axis (same length as ``keys``).
    Returns the batched ``MatchStats`` (and the ``Frame`` history when ``record``).
    """
    return batched(engine, home, away, engine.steps_for(seconds), bool(record))(
        home_params, away_params, keys
    )
