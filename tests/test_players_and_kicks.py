"""NAO motion limits, overlap, falls and the fat-proxy kick model, on the pure functions."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax.engine import kicks, players
from feaso_jax.engine.params import EngineParams

P = EngineParams()
DT = 0.1


@pytest.mark.parametrize(
    "v, expect", [((1.0, 0.0), (0.7, 0.0)), ((-1.0, 0.0), (-0.5, 0.0)), ((0.0, 1.0), (0.0, 0.4)), ((0.3, 0.1), (0.3, 0.1))]
)
def test_body_frame_speed_limits(v, expect):
    np.testing.assert_allclose(players.limit_body_velocity(jnp.array(v), P), expect, atol=1e-6)


def _walk(target, heading=0.0, steps=60):
    pos, h, vel = jnp.zeros((1, 2)), jnp.array([heading]), jnp.zeros((1, 2))
    tgt = jnp.array([target])
    out = []
    for _ in range(steps):
        h, vel = players.move(pos, h, vel, tgt, tgt, jnp.array([False]), DT, P)
        pos = pos + vel * DT
        out.append((float(h[0]), np.asarray(vel[0])))
    return out


def test_walk_respects_speed_acceleration_and_turn_limits():
    trace = _walk((0.0, 20.0))  # the target is 90 deg to the left: the player must turn first
    speeds = np.array([np.linalg.norm(v) for _, v in trace])
    headings = np.array([h for h, _ in trace])
    assert speeds.max() <= P.max_forward_speed + 1e-6
    assert np.all(np.diff(np.concatenate([[0.0], speeds])) <= P.max_accel * DT + 1e-6)
    assert np.all(np.abs(np.diff(np.concatenate([[0.0], headings]))) <= P.max_turn_rate * DT + 1e-6)
    assert headings[-1] == pytest.approx(math.pi / 2, abs=1e-3)  # ends facing its way
    assert speeds[-1] == pytest.approx(P.max_forward_speed, rel=1e-3)
    assert speeds[0] <= P.max_side_speed + 1e-6  # before turning it can only side-step


def test_frozen_players_stand_still():
    h, vel = players.move(jnp.zeros((1, 2)), jnp.zeros(1), jnp.ones((1, 2)), jnp.ones((1, 2)) * 5, jnp.ones((1, 2)), jnp.array([True]), DT, P)
    assert float(jnp.abs(vel).max()) == 0.0 and float(h[0]) == 0.0


def test_separate_pushes_overlapping_players_apart():
    pos = jnp.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.0, 5.0]])
    out = np.asarray(players.separate(pos, P.body_radius))
    assert np.linalg.norm(out[0] - out[1]) == pytest.approx(2 * P.body_radius, abs=1e-6)
    assert np.linalg.norm(out[2] - out[3]) == pytest.approx(2 * P.body_radius, abs=1e-6)


def test_fall_rates_and_get_up_times():
    n, trials = 22, 400
    pos = jnp.concatenate([jnp.stack([jnp.arange(11.0) * 3, jnp.zeros(11)], 1), jnp.stack([jnp.arange(11.0) * 3, jnp.full(11, 0.3)], 1)])
    pos = pos.at[10].set(jnp.array([100.0, 100.0]))  # one player far from everybody, standing still
    keys = jax.random.split(jax.random.PRNGKey(0), trials)
    timer, fell = jax.vmap(lambda k: players.update_falls(k, jnp.zeros(n), pos, jnp.zeros((n, 2)), DT, P))(keys)
    rate = float(fell[:, :10].mean())
    assert rate == pytest.approx(1 - math.exp(-P.fall_rate_contact * DT), abs=0.01)
    assert not bool(fell[:, 10].any())
    t = np.asarray(timer)[np.asarray(fell)]
    assert t.min() >= P.get_up_min and t.max() <= P.get_up_max


def test_kickable_needs_reach_and_the_cone():
    pos, heading = jnp.zeros((3, 2)), jnp.zeros(3)
    ahead = jnp.array([0.3, 0.0])
    assert bool(kicks.kickable(pos, heading, ahead, P, 0.042).all())
    assert not bool(kicks.kickable(pos, heading, jnp.array([-0.3, 0.0]), P, 0.042).any())  # behind
    assert not bool(kicks.kickable(pos, heading, jnp.array([0.6, 0.0]), P, 0.042).any())  # too far
    assert not bool(kicks.kickable(pos, heading, jnp.array([0.2, 0.25]), P, 0.042).any())  # 51 deg off


NOISELESS = dataclasses.replace(P, kick_dir_noise=0.0, kick_power_noise=0.0)


def _kick(aim, heading=0.0, params=NOISELESS, key=jax.random.PRNGKey(0)):
    ball = jnp.array([0.242, 0.0])  # touching the body: no margin loss
    return np.asarray(kicks.kick_velocity(key, jnp.zeros(2), jnp.float32(heading), ball, jnp.array(aim), params, 0.042))


def test_kick_speed_follows_the_fat_proxy_rule():
    v = _kick((4.242, 0.0))
    assert np.linalg.norm(v) == pytest.approx(1.5 * 4.0 * P.kick_efficiency, rel=1e-5)
    assert v[1] == pytest.approx(0.0, abs=1e-6)
    assert np.linalg.norm(_kick((40.0, 0.0))) == pytest.approx(P.kick_max_speed * P.kick_efficiency, rel=1e-5)
    side = _kick((0.242, 4.0))  # aim 90 deg off the heading: -12.5 % power
    assert np.linalg.norm(side) == pytest.approx(1.5 * 4.0 * P.kick_efficiency * (1 - 0.125), rel=1e-5)


def test_kick_noise_has_the_configured_spread():
    keys = jax.random.split(jax.random.PRNGKey(3), 4000)
    v = jax.vmap(lambda k: kicks.kick_velocity(k, jnp.zeros(2), jnp.float32(0.0), jnp.array([0.242, 0.0]), jnp.array([4.242, 0.0]), P, 0.042))(keys)
    v = np.asarray(v)
    angle = np.arctan2(v[:, 1], v[:, 0])
    speed = np.linalg.norm(v, axis=1) / (1.5 * 4.0 * P.kick_efficiency)
    assert angle.std() == pytest.approx(P.kick_dir_noise, rel=0.05)
    assert speed.std() == pytest.approx(P.kick_power_noise, rel=0.05)
    assert speed.mean() == pytest.approx(1.0, abs=0.01)


def test_bad_engine_parameters_are_refused():
    with pytest.raises(ValueError, match="decision_steps"):
        EngineParams(decision_steps=0)
    with pytest.raises(ValueError, match="max_forward_speed"):
        EngineParams(max_forward_speed=-1.0)


@pytest.mark.parametrize("n", [2, 3])
def test_small_vector_sums_are_jax_numbers_without_a_reduction(n):
    """vectors.dot and norm give jnp's numbers bit for bit on the CPU (no FMA there), for the
    pitch's (2,) and the ball's (3,) vectors, broadcast over a batch, as element-wise code."""
    from feaso_jax.engine import vectors

    a, b = jax.random.normal(jax.random.PRNGKey(n), (2, 64, 22, n))
    np.testing.assert_array_equal(jax.jit(vectors.norm)(a), jax.jit(lambda v: jnp.linalg.norm(v, axis=-1))(a))
    np.testing.assert_array_equal(jax.jit(vectors.dot)(a, b[0]), jax.jit(lambda x, y: jnp.sum(x * y, -1))(a, b[0]))
    hlo = jax.jit(vectors.norm).lower(a).compile().as_text()
    assert " reduce(" not in hlo and "dot(" not in hlo
    assert " reduce(" in jax.jit(lambda v: jnp.linalg.norm(v, axis=-1)).lower(a).compile().as_text()


def test_with_player_sets_one_players_target_without_a_scatter():
    """policy.with_player is target.at[i].set(point) for every player i; over a batch of matches
    (the engine's vmap, where the taker differs per match) it compiles to a select, not a scatter."""
    from feaso_jax.engine.policy import with_player

    target, point = jax.random.normal(jax.random.PRNGKey(0), (11, 2)), jnp.array([1.5, -2.0])
    for i in range(11):
        np.testing.assert_array_equal(jax.jit(with_player)(target, jnp.int32(i), point), target.at[i].set(point))
    batch = (jnp.broadcast_to(target, (24, 11, 2)), jnp.arange(24) % 11, jnp.broadcast_to(point, (24, 2)))
    at_set = jax.vmap(lambda t, i, p: t.at[i].set(p))
    np.testing.assert_array_equal(jax.vmap(with_player)(*batch), at_set(*batch))
    assert " scatter(" not in jax.jit(jax.vmap(with_player)).lower(*batch).compile().as_text()
    assert " scatter(" in jax.jit(at_set).lower(*batch).compile().as_text()
