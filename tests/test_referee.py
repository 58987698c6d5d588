"""The referee in real MJX play: goals, kick-ins, corners, goal kicks, kick-offs, clearances."""

import jax
import numpy as np
import pytest

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine import rollout
from feaso_jax.engine.policy import KICKOFF_FORMATION
from feaso_jax.teams.scripted import CHASER, STATUE


def _modes(frames):
    return [int(m) for fr in frames for m in fr.mode]


def _start(engine, **kw):
    return rollout.init(engine, jax.random.PRNGKey(1), **kw)


@pytest.mark.parametrize("speed", [6.0, 14.0])
def test_goal_counted_once_then_conceding_side_kicks_off(engine, play_statues, speed):
    s = _start(engine, ball_xy=(-12.0, 0.6), ball_vel=(-speed, 0.0), mode=pm.PLAY_ON, last_touch=1)
    s, frames = play_statues(s, blocks=3)
    modes = _modes(frames)
    goals = np.concatenate([fr.goals for fr in frames])
    assert modes.count(pm.GOAL_RIGHT) == 30  # the 3 s pause at 0.1 s per decision step
    assert np.all(goals[-1] == [0, 1]) and np.all(goals[:, 1] <= 1)
    first = modes.index(pm.GOAL_RIGHT)
    assert modes[first + 30] == pm.KICK_OFF_LEFT  # the conceding (left) team kicks off
    assert float(s.stats.first_goal_against_s) == pytest.approx(float(frames[0].time[first]), abs=1e-4)
    # both teams were beamed to their kick-off formation and the ball to the centre spot
    np.testing.assert_allclose(np.asarray(s.pos[:11]), np.asarray(KICKOFF_FORMATION), atol=1e-5)
    np.testing.assert_allclose(np.asarray(s.ball.pos[:2]), [0.0, 0.0], atol=1e-3)


def test_goal_for_the_home_team(engine, play_statues):
    s = _start(engine, ball_xy=(12.0, -0.6), ball_vel=(8.0, 0.0), mode=pm.PLAY_ON, last_touch=0)
    s, frames = play_statues(s, blocks=2)
    assert pm.GOAL_LEFT in _modes(frames)
    assert s.stats.goals.tolist() == [1, 0]
    assert float(s.stats.first_goal_against_s) == -1.0


def test_ball_wide_of_the_post_is_not_a_goal(engine, play_statues):
    s = _start(engine, ball_xy=(-12.0, 1.6), ball_vel=(-8.0, 0.0), mode=pm.PLAY_ON, last_touch=1)
    s, frames = play_statues(s)
    assert s.stats.goals.tolist() == [0, 0]
    assert pm.GOAL_KICK_LEFT in _modes(frames)


@pytest.mark.parametrize("last_touch, mode", [(0, pm.KICK_IN_RIGHT), (1, pm.KICK_IN_LEFT)])
def test_side_line_gives_kick_in_to_the_other_team(engine, play_statues, last_touch, mode):
    s = _start(engine, ball_xy=(3.0, 9.7), ball_vel=(0.5, 3.0), mode=pm.PLAY_ON, last_touch=last_touch)
    s, frames = play_statues(s)
    assert int(s.mode) == mode
    spot = np.asarray(s.restart_pos)
    assert spot[1] == pytest.approx(10.0) and 3.0 < spot[0] < 4.0
    np.testing.assert_allclose(np.asarray(s.ball.pos[:2]), spot, atol=1e-5)  # held on the line
    side = 1 if mode == pm.KICK_IN_RIGHT else 0
    assert int(s.stats.kick_ins[side]) == 1 and int(s.stats.kick_ins[1 - side]) == 0


@pytest.mark.parametrize(
    "last_touch, mode, spot", [(0, pm.CORNER_KICK_RIGHT, (-15.0, 10.0)), (1, pm.GOAL_KICK_LEFT, (-14.0, 0.0))]
)
def test_goal_line_gives_corner_or_goal_kick(engine, play_statues, last_touch, mode, spot):
    s = _start(engine, ball_xy=(-13.5, 4.0), ball_vel=(-5.0, 0.0), mode=pm.PLAY_ON, last_touch=last_touch)
    s, _ = play_statues(s)
    assert int(s.mode) == mode
    np.testing.assert_allclose(np.asarray(s.restart_pos), spot, atol=1e-5)


def test_opponents_are_moved_out_of_the_free_kick_circle(engine, play_statues):
    # the left team's LM stands on the spot of a right-team kick-in
    lm = np.asarray(KICKOFF_FORMATION[6])
    s = _start(engine, ball_xy=tuple(lm), mode=pm.KICK_IN_RIGHT)
    s, _ = play_statues(s)
    d = np.linalg.norm(np.asarray(s.pos[:11]) - lm, axis=1)
    assert d.min() >= engine.field.free_kick_distance


def test_untaken_restart_becomes_play_on(engine, play_statues):
    s = _start(engine, ball_xy=(2.0, 10.0), mode=pm.KICK_IN_LEFT)
    s, frames = play_statues(s, blocks=8)
    modes = _modes(frames)
    assert modes[0] == pm.KICK_IN_LEFT and modes[-1] == pm.PLAY_ON
    assert modes.index(pm.PLAY_ON) == pytest.approx(engine.params.set_piece_timeout / engine.decision_dt, abs=1)


def test_restart_taken_by_a_kick_becomes_play_on(engine, play_statues):
    s = _start(engine, ball_xy=(5.0, 10.0), mode=pm.KICK_IN_RIGHT)
    s, frames = play_statues(s, blocks=8, home=STATUE, away=CHASER)
    modes = _modes(frames)
    switch = modes.index(pm.PLAY_ON)
    assert switch < engine.params.set_piece_timeout / engine.decision_dt - 5
    assert int(s.stats.kicks[1]) >= 1 and int(s.stats.kicks[0]) == 0


def test_match_starts_with_the_opponents_kick_off(engine):
    assert int(rollout.init(engine, jax.random.PRNGKey(0)).mode) == pm.KICK_OFF_RIGHT
