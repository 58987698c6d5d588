"""Kicks after the magmaFatProxy model (docs/design.md §3, docs/engine-parameters.md §3.4).

A standing player whose policy asks to kick may start one when the ball is within
``kick_margin`` of its body and within ``kick_cone`` of its heading. It then stands while
``kick_windup`` counts down by one decision step at a time (the ball leaves on the step in which
it runs out: 0.2 s after the start with 0.3 s and 0.1 s steps); if the ball is still in reach,
it leaves toward the aim with speed
``1.5 x distance`` (capped at 15 m/s), reduced by 25 % per 180 deg between heading and aim and
by up to 25 % for a ball at the edge of the margin, times ``kick_efficiency``, with Gaussian
direction and power noise. Kicks are ground kicks: the ball's vertical speed is zero.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from feaso_jax.engine.params import EngineParams
from feaso_jax.engine.players import wrap_angle
from feaso_jax.engine.vectors import norm


def reach(pos, ball, p: EngineParams, ball_radius: float):
    """Distance from each body's edge to the ball's edge (m); <= kick_margin is kickable."""
    return norm(ball - pos) - p.body_radius - ball_radius


def kickable(pos, heading, ball, p: EngineParams, ball_radius: float):
    to_ball = ball - pos
    off = wrap_angle(jnp.arctan2(to_ball[:, 1], to_ball[:, 0]) - heading)
    return (reach(pos, ball, p, ball_radius) <= p.kick_margin) & (jnp.abs(off) <= p.kick_cone)


def kick_velocity(key, pos, heading, ball, aim, p: EngineParams, ball_radius: float, noise=1.0):
    """Ball velocity (2,) for one player's kick from ``pos`` toward ``aim``; ``noise`` scales
    the direction and power errors (the kicking team's skill)."""
    k_dir, k_pow = jax.random.split(key)
    to_aim = aim - ball
    distance = norm(to_aim)
    aim_dir = jnp.arctan2(to_aim[1], to_aim[0])
    angle_loss = p.kick_angle_loss * jnp.abs(wrap_angle(aim_dir - heading)) / jnp.pi
    margin = jnp.clip(reach(pos, ball, p, ball_radius) / jnp.maximum(p.kick_margin, 1e-6), 0.0, 1.0)
    power = (1.0 - angle_loss) * (1.0 - p.kick_distance_loss * margin)
    speed = (
        jnp.minimum(p.kick_speed_per_metre * distance, p.kick_max_speed) * power * p.kick_efficiency
    )
    speed = speed * jnp.maximum(1.0 + noise * p.kick_power_noise * jax.random.normal(k_pow), 0.0)
    direction = aim_dir + noise * p.kick_dir_noise * jax.random.normal(k_dir)
    return speed * jnp.stack([jnp.cos(direction), jnp.sin(direction)])
