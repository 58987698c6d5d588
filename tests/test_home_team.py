"""The home team's role targets follow docs/design.md §4 for a grid of ball positions."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax.engine.field import FIELD
from feaso_jax.teams import home
from feaso_jax.teams.home import CD, KKBASE, LD, LM, LS, RD, RM, RS, role_targets
from feaso_jax.teams.strategy import StrategyFileError, load_strategy, save_strategy, strategy_dict

BALLS = [(bx, by) for bx in np.linspace(-13, 13, 9) for by in np.linspace(-9, 9, 7)]
GOAL = np.array([-15.0, 0.0])
X = np.array([8.0, 10.0, 3.0, 5.0, 2.5, 3.5, 4.0, 2.0, 2.5], np.float32)


@pytest.fixture(scope="module")
def targets():
    return np.asarray(jax.vmap(lambda b: role_targets(jnp.asarray(X), b))(jnp.array(BALLS)))


def test_centre_defender_on_the_ball_goal_segment(targets):
    for ball, t in zip(np.array(BALLS), targets):
        u = (GOAL - ball) / np.linalg.norm(GOAL - ball)
        expect = ball + min(X[6], np.linalg.norm(GOAL - ball)) * u
        np.testing.assert_allclose(t[CD], np.clip(expect, [-15, -10], [15, 10]), atol=1e-4)


def test_side_defenders_x_and_offsets_from_cd(targets):
    inside = np.abs(targets[:, CD, 1] + X[4]) < 10 - 1e-3
    np.testing.assert_allclose(targets[:, LD, 0], -15 + X[2], atol=1e-5)
    np.testing.assert_allclose(targets[:, RD, 0], -15 + X[3], atol=1e-5)
    np.testing.assert_allclose(targets[inside, LD, 1], targets[inside, CD, 1] + X[4], atol=1e-4)
    inside = np.abs(targets[:, CD, 1] - X[5]) < 10 - 1e-3
    np.testing.assert_allclose(targets[inside, RD, 1], targets[inside, CD, 1] - X[5], atol=1e-4)


def test_midfielders_x_and_y_follow_the_ball(targets):
    by = np.array(BALLS)[:, 1]
    np.testing.assert_allclose(targets[:, LM, 0], -15 + X[0], atol=1e-5)
    np.testing.assert_allclose(targets[:, RM, 0], -15 + X[1], atol=1e-5)
    np.testing.assert_allclose(targets[:, LM, 1], np.clip(0.5 * by + 5, -10, 10), atol=1e-5)
    np.testing.assert_allclose(targets[:, RM, 1], np.clip(0.5 * by - 5, -10, 10), atol=1e-5)


def test_supporters_at_their_distance_45_degrees_each_side(targets):
    checked = 0
    for ball, t in zip(np.array(BALLS), targets):
        if np.any(np.abs(t[[LS, RS]]) >= [15 - 1e-3, 10 - 1e-3]):
            continue  # clipped to the field
        u = (GOAL - ball) / np.linalg.norm(GOAL - ball)
        for role, d, side in ((LS, X[7], 1.0), (RS, X[8], -1.0)):
            v = t[role] - ball
            assert np.linalg.norm(v) == pytest.approx(d, abs=1e-4)
            assert np.dot(v, u) / d == pytest.approx(np.cos(np.pi / 4), abs=1e-4)  # goal side, 45 deg
            assert np.sign(u[0] * v[1] - u[1] * v[0]) == -side  # LS to the team's left (+y side)
        checked += 1
    assert checked > 40


def test_every_target_is_on_the_field(targets):
    assert np.all(np.abs(targets[..., 0]) <= FIELD.half_length) and np.all(np.abs(targets[..., 1]) <= FIELD.half_width)


def test_random_strategies_fill_the_bounds():
    x = np.asarray(home.SPACE.random(jax.random.PRNGKey(0), 2000))
    assert np.all(x >= np.asarray(home.LOWER)) and np.all(x <= np.asarray(home.UPPER))
    np.testing.assert_allclose(x.mean(0), (np.asarray(home.LOWER) + np.asarray(home.UPPER)) / 2, rtol=0.05)
    np.testing.assert_allclose(home.SPACE.clip(jnp.full(9, 100.0)), home.UPPER)


def test_strategy_file_round_trip(tmp_path):
    p = tmp_path / "s.json"
    save_strategy(p, KKBASE)
    s = load_strategy(p)
    np.testing.assert_allclose(s.x, KKBASE)
    assert s.team is home.HOME
    assert json.loads(p.read_text()) == strategy_dict(KKBASE) and json.loads(p.read_text())["team"] == "koalas"


def test_a_strategy_file_without_a_team_is_the_feaso_teams(tmp_path):
    """The files of earlier runs (docs/results/*/best.json) name no team: they are KKBase-space."""
    p = tmp_path / "old.json"
    p.write_text(json.dumps({k: v for k, v in strategy_dict(KKBASE).items() if k != "team"}))
    assert load_strategy(p).team is home.HOME


@pytest.mark.parametrize(
    "content, message",
    [
        ({**strategy_dict(KKBASE), "cd_bal": 3.0}, "field 'cd_bal': unknown"),
        ({k: v for k, v in strategy_dict(KKBASE).items() if k != "ld_dy"}, "field 'ld_dy': missing"),
        ({**strategy_dict(KKBASE), "rm_x": "far"}, "field 'rm_x': expected a number"),
        ({**strategy_dict(KKBASE), "rm_x": True}, "field 'rm_x': expected a number"),
        ({**strategy_dict(KKBASE), "cd_ball": 40.0}, "field 'cd_ball': 40.0 is outside the bounds"),
        ([1, 2, 3], "expected a JSON object"),
        ({**strategy_dict(KKBASE), "team": "nobody"}, "field 'team': unknown team 'nobody'"),
        ({**strategy_dict(KKBASE), "team": "direct"}, "team 'direct' declares no strategy space"),
        ({**strategy_dict(KKBASE), "team": 3}, "field 'team': expected a team name"),
    ],
)
def test_bad_strategy_files_name_the_file_and_field(tmp_path, content, message):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(content))
    with pytest.raises(StrategyFileError) as e:
        load_strategy(p)
    assert str(e.value).startswith(str(p)) and message in str(e.value)
    assert "\n" not in str(e.value)


def test_not_json_gives_the_line(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{\n "lm_x": 9,\n oops\n}')
    with pytest.raises(StrategyFileError, match=r"line 3: not valid JSON"):
        load_strategy(p)
