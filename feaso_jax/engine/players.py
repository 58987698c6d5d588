"""Player kinematics: NAO speed, turn and acceleration limits, no overlap, falls.

Players are points with a heading on the pitch (mocap bodies in MJX). A player walks toward
the target its policy gives: fastest forward, slower sideways and backwards (the limits form
an ellipse in its own frame), turns at most ``max_turn_rate`` and changes speed at most
``max_accel``. Far from its target it faces the way it walks; near it, it turns to the ball
(a kicker turns to its aim). A fallen player lies still for its get-up time.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from feaso_jax.engine.params import EngineParams
from feaso_jax.engine.vectors import norm


def wrap_angle(a):
    return (a + jnp.pi) % (2 * jnp.pi) - jnp.pi


def _rotate(v, angle):
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def limit_body_velocity(v_body, p: EngineParams, skill=1.0):
    """Scale a body-frame velocity (forward, left) into the NAO's elliptical speed limits,
    times ``skill`` (per player: the team's speed factor)."""
    fwd_lim = jnp.where(v_body[..., 0] >= 0, p.max_forward_speed, p.max_back_speed) * skill
    r = jnp.sqrt(
        (v_body[..., 0] / fwd_lim) ** 2 + (v_body[..., 1] / (p.max_side_speed * skill)) ** 2
    )
    return v_body / jnp.maximum(r, 1.0)[..., None]


def move(pos, heading, vel, target, face_point, frozen, dt, p: EngineParams, skill=None):
    """One decision step of walking. Returns (new heading, new world velocity).

    ``pos``, ``target``, ``face_point``: (n, 2) world points; ``heading``: (n,) rad;
    ``vel``: (n, 2) current world velocity; ``frozen``: (n,) players that must stand still
    (fallen, or winding up a kick); ``skill``: (n,) speed factors (default 1). The returned
    velocity is held for the whole decision step.
    """
    skill = jnp.ones(pos.shape[0]) if skill is None else skill
    to_target = target - pos
    dist = norm(to_target)
    to_face = face_point - pos
    walk_dir = jnp.arctan2(to_target[:, 1], to_target[:, 0])
    face_dir = jnp.arctan2(to_face[:, 1], to_face[:, 0])
    want = jnp.where(dist > p.face_target_within, walk_dir, face_dir)
    turn = jnp.clip(wrap_angle(want - heading), -p.max_turn_rate * dt, p.max_turn_rate * dt)
    heading = wrap_angle(heading + jnp.where(frozen, 0.0, turn))

    speed = jnp.minimum(dist / p.arrive_time, p.max_forward_speed * skill)
    desired = to_target / jnp.maximum(dist, 1e-6)[:, None] * speed[:, None]
    v_body = limit_body_velocity(_rotate(desired, -heading), p, skill)
    desired = _rotate(v_body, heading)
    dv = desired - vel
    dv_norm = norm(dv)[..., None]
    vel = vel + dv * jnp.minimum(
        1.0, p.max_accel * skill[:, None] * dt / jnp.maximum(dv_norm, 1e-9)
    )
    vel = jnp.where(frozen[:, None], 0.0, vel)
    return heading, vel


def pair_distances(pos):
    """The (n, n) distances between every two of ``pos`` (n, 2), and their offsets (n, n, 2)."""
    d = pos[:, None, :] - pos[None, :, :]
    return norm(d), d


def separate(pos, radius):
    """Push apart every pair of players closer than two body radii (one symmetric pass)."""
    dist, d = pair_distances(pos)
    n = pos.shape[0]
    overlap = jnp.where(jnp.eye(n, dtype=bool), 0.0, jnp.maximum(2 * radius - dist, 0.0))
    # Coincident players are split along a fixed, antisymmetric per-pair direction.
    i, j = jnp.arange(n)[:, None], jnp.arange(n)[None, :]
    angle, sign = (i + j).astype(pos.dtype), jnp.sign(i - j).astype(pos.dtype)
    fallback = sign[..., None] * jnp.stack([jnp.cos(angle), jnp.sin(angle)], -1)
    unit = jnp.where((dist > 1e-6)[..., None], d / jnp.maximum(dist, 1e-6)[..., None], fallback)
    return pos + 0.5 * jnp.einsum("ij,ijk->ik", overlap, unit)


def update_falls(key, fallen_timer, pos, vel, dt, p: EngineParams):
    """Draw new falls and count down get-up times. Returns (new timer, newly fallen mask).

    A standing player falls with rate ``fall_rate_moving`` x (speed / max speed), plus
    ``fall_rate_contact`` while an opponent is within ``contact_distance`` (charging contact).
    """
    n = pos.shape[0]
    k_fall, k_time = jax.random.split(key)
    team = jnp.arange(n) >= n // 2
    dist, _ = pair_distances(pos)
    opponents = team[:, None] != team[None, :]
    contact = jnp.any(opponents & (dist < p.contact_distance), axis=1)
    speed = norm(vel) / p.max_forward_speed
    rate = p.fall_rate_moving * speed + p.fall_rate_contact * contact
    standing = fallen_timer <= 0
    falls = standing & (jax.random.uniform(k_fall, (n,)) < 1.0 - jnp.exp(-rate * dt))
    get_up = jax.random.uniform(k_time, (n,), minval=p.get_up_min, maxval=p.get_up_max)
    timer = jnp.where(falls, get_up, jnp.maximum(fallen_timer - dt, 0.0))
    return timer, falls
