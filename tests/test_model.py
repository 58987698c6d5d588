"""The pitch asset: what it holds and how the ball moves in it (real MJX steps)."""

import jax
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from feaso_jax.engine import rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.engine.params import PHYSICS, EngineParams


def test_asset_has_field_goals_ball_and_22_players(engine):
    m = engine.mj_model
    assert m.nmocap == 22 and m.nq == 7 and m.opt.timestep == pytest.approx(0.02)
    ball = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ball")
    assert m.geom_size[ball][0] == pytest.approx(0.042)
    assert m.body_mass[m.geom_bodyid[ball]] == pytest.approx(0.026)
    for side, x in (("left", -15.0), ("right", 15.0)):
        for post, y in (("left", 1.1), ("right", -1.1)):
            g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"post_{side}_{post}")
            assert g >= 0 and m.geom_pos[g][0] == pytest.approx(x) and m.geom_pos[g][1] == pytest.approx(y)
            # inner edge of the posts 1.05 m from the centre: goal 2.1 m wide
            assert abs(y) - m.geom_size[g][0] == pytest.approx(1.05)


def test_only_ball_contacts_are_built(engine):
    """Player-player and player-ground pairs cost time and are filtered out (docs/design.md §3)."""
    model = mjx.put_model(engine.mj_model)
    d = jax.jit(mjx.forward)(model, mjx.make_data(model))
    ball = mujoco.mj_name2id(engine.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "ball")
    geoms = np.asarray(d._impl.contact.geom)
    assert len(geoms) > 22
    assert np.all(np.any(geoms == ball, axis=1))


def _rolled(physics: str, steps: int, **init):
    """The ball after ``steps`` physics steps of the backend ``physics`` among the kick-off formation."""
    engine = load_engine(EngineParams(physics=physics))
    s = rollout.init(engine, jax.random.PRNGKey(0), **init)

    def roll(b, _):
        return engine.physics.step(b, s.pos), None

    b, _ = jax.jit(lambda b: jax.lax.scan(roll, b, None, length=steps))(s.ball)
    return np.asarray(b.pos)


@pytest.mark.parametrize("physics", PHYSICS)
def test_ball_rolls_about_its_speed_in_metres(physics):
    """Linear drag of 1/s: a ball rolled at v stops after ~v metres (docs/engine-parameters.md §3.2)."""
    pos = _rolled(physics, 500, ball_xy=(0.0, -6.0), ball_vel=(4.0, 0.0))
    assert pos[0] == pytest.approx(4.0, rel=0.05)
    assert pos[2] == pytest.approx(0.042, abs=0.01)


@pytest.mark.parametrize("physics", PHYSICS)
def test_ball_bounces_off_the_post(physics):
    pos = _rolled(physics, 100, ball_xy=(-13.0, 1.1), ball_vel=(-6.0, 0.0))
    assert pos[0] > -15.0  # stopped by the post, never in the goal
    assert np.isfinite(pos).all()


def test_missing_asset_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="pitch model not found"):
        load_engine(path=str(tmp_path / "nope.xml"))
