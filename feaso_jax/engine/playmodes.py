"""SimSpark play modes (docs/formats.md §1.4, ``TPlayMode`` in soccertypes.h).

The integer of each mode is its index in the ``play_modes`` list of a monitor log, so the engine,
the log reader and the log writer share one table. ``_LEFT`` modes belong to the left (home)
team: ``GOAL_LEFT`` is a goal *scored by* the left team, ``KICK_IN_LEFT`` a kick-in taken by it.
"""

import functools
import operator

PLAY_MODE_NAMES = (
    "BeforeKickOff",
    "KickOff_Left",
    "KickOff_Right",
    "PlayOn",
    "KickIn_Left",
    "KickIn_Right",
    "corner_kick_left",
    "corner_kick_right",
    "goal_kick_left",
    "goal_kick_right",
    "offside_left",
    "offside_right",
    "GameOver",
    "Goal_Left",
    "Goal_Right",
    "free_kick_left",
    "free_kick_right",
    "direct_free_kick_left",
    "direct_free_kick_right",
    "pass_left",
    "pass_right",
)

BEFORE_KICK_OFF = 0
KICK_OFF_LEFT = 1
KICK_OFF_RIGHT = 2
PLAY_ON = 3
KICK_IN_LEFT = 4
KICK_IN_RIGHT = 5
CORNER_KICK_LEFT = 6
CORNER_KICK_RIGHT = 7
GOAL_KICK_LEFT = 8
GOAL_KICK_RIGHT = 9
GAME_OVER = 12
GOAL_LEFT = 13
GOAL_RIGHT = 14

RESTARTS_LEFT = (KICK_OFF_LEFT, KICK_IN_LEFT, CORNER_KICK_LEFT, GOAL_KICK_LEFT)
RESTARTS_RIGHT = (KICK_OFF_RIGHT, KICK_IN_RIGHT, CORNER_KICK_RIGHT, GOAL_KICK_RIGHT)
STOPPED = (BEFORE_KICK_OFF, GAME_OVER, GOAL_LEFT, GOAL_RIGHT)
"""Modes in which the ball is dead and nobody may touch it; statistics are not counted."""


def mode_in(mode, modes):
    """Whether the play mode ``mode`` (an integer array) is one of ``modes``: an OR of
    equalities, element-wise code that fuses into whatever uses it (``jnp.any`` over an array of
    the modes was a reduction, a kernel of its own on every decision step)."""
    return functools.reduce(operator.or_, [mode == m for m in modes])
