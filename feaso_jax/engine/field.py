"""Pitch geometry and the four ball regions (docs/design.md §2 and §6, paper Fig. 8).

SimSpark conventions: x runs toward the right goal, y to the left of the home team, origin at
the centre spot. The home team plays on the left and defends the goal at x = -15. Every figure
is SimSpark's default from ``naosoccersim.rb`` (docs/formats.md §2.1).
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

REGION_NAMES = ("LeftRegion1", "LeftRegion2", "RightRegion2", "RightRegion1")
"""Paper Fig. 8, from the home goal outwards: LeftRegion1 is the home team's danger zone."""


@dataclasses.dataclass(frozen=True)
class Field:
    """Field dimensions in metres (SimSpark defaults)."""

    length: float = 30.0
    width: float = 20.0
    goal_width: float = 2.1
    goal_height: float = 0.8
    goal_depth: float = 0.6
    penalty_depth: float = 1.8
    penalty_width: float = 3.9
    free_kick_distance: float = 2.0  # FreeKickDistance: also the centre-circle radius
    free_kick_move_dist: float = 2.2  # FreeKickMoveDist: where the referee puts intruders
    goal_kick_dist: float = 1.0  # GoalKickDist: goal-kick spot in front of the goal line
    ball_radius: float = 0.042
    region_edges: tuple[float, float, float] = (-7.5, 0.0, 7.5)  # docs/design.md §6, configurable

    @property
    def half_length(self) -> float:
        return self.length / 2

    @property
    def half_width(self) -> float:
        return self.width / 2

    def __post_init__(self) -> None:
        e = self.region_edges
        if not (len(e) == 3 and -self.half_length < e[0] < e[1] < e[2] < self.half_length):
            raise ValueError(
                f"region_edges must be 3 increasing x values inside the field, got {e}"
            )


FIELD = Field()


def region_index(x, edges=FIELD.region_edges):
    """Index into ``REGION_NAMES`` of the strip that holds the ball's x (0 = danger zone).

    Works on scalars and arrays; the left edge of a strip belongs to it (docs/design.md §6:
    LeftRegion2 is -7.5 <= x < 0).
    """
    x = jnp.asarray(x)
    return (x >= edges[0]).astype(jnp.int32) + (x >= edges[1]) + (x >= edges[2])


def in_penalty_area(p, field: Field = FIELD):
    """True where the point ``p[..., :2]`` is inside the penalty area in front of x = -15."""
    p = jnp.asarray(p)
    return (p[..., 0] <= -field.half_length + field.penalty_depth) & (
        jnp.abs(p[..., 1]) <= field.penalty_width / 2
    )


def clip_to_field(p, margin: float = 0.0, field: Field = FIELD):
    """Clip points ``p[..., :2]`` to the pitch grown by ``margin`` metres on every side."""
    lim = jnp.array([field.half_length + margin, field.half_width + margin])
    return jnp.clip(p, -lim, lim)
