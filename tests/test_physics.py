"""The ball's physics backends (engine.physics): the ``ball`` backend is MuJoCo's contact model
for the one free body, so it must follow MuJoCo's own trajectories, and a match under it must be
the same football as under MJX's pipeline (issue 21)."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from feaso_jax.engine import physics as ph
from feaso_jax.engine import rollout
from feaso_jax.engine.model import ASSET_PATH, load_engine
from feaso_jax.engine.params import PHYSICS, EngineParams, with_overrides
from feaso_jax.studies import equivalence

AWAY = np.stack([100.0 + np.arange(22), np.full(22, 50.0)], 1)  # players far off the pitch


def _with(player: int, xy) -> np.ndarray:
    spots = AWAY.copy()
    spots[player] = xy
    return spots


def _walking(player: int, speed: float) -> np.ndarray:
    v = np.zeros((22, 2))
    v[player] = (speed, 0.0)
    return v


SHOTS = {
    # name: (ball start, ball velocity, player spots, player velocities (22, 2) or None, physics steps)
    "free roll": ((0.0, 0.0), (5.0, 0.0), AWAY, None, 100),
    "into a player at 1 m/s": ((2.0, 0.0), (1.0, 0.0), _with(0, (3.0, 0.0)), None, 100),
    "into a player at 6 m/s": ((2.0, 0.0), (6.0, 0.0), _with(0, (3.0, 0.0)), None, 100),
    "through a player at 10 m/s": ((2.0, 0.0), (10.0, 0.0), _with(0, (3.0, 0.0)), None, 100),
    "into a player at 15 m/s": ((2.0, 0.0), (15.0, 0.0), _with(0, (3.0, 0.0)), None, 100),
    "off a player's side": ((2.0, 0.1), (5.0, 0.0), _with(0, (3.0, 0.0)), None, 60),
    "onto the post": ((-14.0, 1.1), (-10.0, 0.0), AWAY, None, 60),
    "into the net": ((-14.0, 0.0), (-10.0, 0.0), AWAY, None, 60),
    "along the side net": ((-14.0, 0.5), (-8.0, 3.0), AWAY, None, 80),
    "pushed by a walking player": ((2.0, 0.0), (0.0, 0.0), _with(3, (1.7, 0.0)), _walking(3, 0.7), 100),
}


@pytest.fixture(scope="module")
def model():
    return load_engine().mj_model


def _trajectories(m, start, vel, spots, walk, steps):
    """The ball's centre per physics step in MuJoCo's C engine (float64) and in the ``ball``
    backend (float32), the players moved as the engine moves them (mocap spots)."""
    d = mujoco.MjData(m)
    d.mocap_pos[:, :2], d.mocap_pos[:, 2] = spots, 0.0
    d.qpos[:3], d.qpos[3:7], d.qvel[:3] = (*start, 0.042), (1, 0, 0, 0), (*vel, 0.0)
    step = jax.jit(ph.BallPhysics(m).step)
    b = ph.Ball(jnp.array([*start, 0.042], jnp.float32), jnp.array([*vel, 0.0], jnp.float32))
    xy = np.asarray(spots, np.float32)
    ours, theirs = [], []
    for _ in range(steps):
        if walk is not None:
            xy = xy + np.asarray(walk, np.float32) * np.float32(m.opt.timestep)
            d.mocap_pos[:, :2] = xy
        mujoco.mj_step(m, d)
        b = step(b, jnp.asarray(xy))
        theirs.append(d.qpos[:3].copy())
        ours.append(np.asarray(b.pos))
    return np.array(ours), np.array(theirs)


@pytest.mark.parametrize("shot", list(SHOTS))
def test_ball_backend_follows_mujoco(model, shot):
    """Rolling, stopped by a body, tunnelling half through a body at 10 m/s (MuJoCo's soft
    capsule contact does that), off a post, into the net, pushed along by a walking player: the
    same trajectory as MuJoCo's C engine to a tenth of a millimetre (measured: <= 3e-5 m)."""
    ours, theirs = _trajectories(model, *SHOTS[shot])
    assert np.abs(ours - theirs).max() < 1e-4
    assert np.abs(ours[:, :2] - ours[0, :2]).max() > 0.01  # the shot went somewhere


def test_the_shots_do_what_their_names_say(model):
    stop, _ = _trajectories(model, *SHOTS["into a player at 6 m/s"])
    assert stop[-1, 0] < 3.0 - 0.18  # stopped in front of the body (contact at 0.183 m)
    through, _ = _trajectories(model, *SHOTS["through a player at 10 m/s"])
    assert through[-1, 0] > 3.5
    pushed, _ = _trajectories(model, *SHOTS["pushed by a walking player"])
    assert pushed[-1, 0] > 3.0  # walked along 1.4 m in 2 s


def test_backends_share_one_interface():
    for name in PHYSICS:
        engine = load_engine(EngineParams(physics=name))
        s = rollout.init(engine, jax.random.PRNGKey(0), ball_xy=(1.0, 2.0), ball_vel=(3.0, 0.0))
        p = engine.physics
        np.testing.assert_allclose(np.asarray(s.ball.pos), [1.0, 2.0, 0.042], atol=1e-6)
        np.testing.assert_allclose(np.asarray(s.ball.vel), [3.0, 0.0, 0.0])
        moved = jax.jit(p.step)(s.ball, s.pos)
        assert float(moved.pos[0]) > 1.0 and float(moved.vel[0]) < 3.0
        kicked = p.set_velocity(moved, jnp.array([0.0, -4.0, 0.0]))
        np.testing.assert_allclose(np.asarray(kicked.vel), [0.0, -4.0, 0.0])
        assert float(jnp.abs(p.halt(kicked, jnp.bool_(True)).vel).max()) == 0.0
        assert float(jnp.abs(p.halt(kicked, jnp.bool_(False)).vel).max()) == 4.0
        placed = p.place(kicked, jnp.array([-5.0, 0.5]), 0.042)
        np.testing.assert_allclose(np.asarray(placed.pos), [-5.0, 0.5, 0.042], atol=1e-6)
        assert float(jnp.abs(placed.vel).max()) == 0.0


def test_unknown_physics_is_a_clear_error():
    with pytest.raises(ValueError, match="physics must be 'mjx' or 'ball'"):
        EngineParams(physics="bullet")


def test_engine_variants_are_spelled_as_field_overrides():
    p = with_overrides(EngineParams(), "physics=mjx,scan_unroll=4,physics_unroll=true")
    assert (p.physics, p.scan_unroll, p.physics_unroll) == ("mjx", 4, True)
    assert with_overrides(EngineParams(), "") == EngineParams()
    with pytest.raises(ValueError, match="unknown engine parameter 'warp'"):
        with_overrides(EngineParams(), "warp=1")
    with pytest.raises(ValueError, match="physics must be"):
        with_overrides(EngineParams(), "physics=bullet")
    with pytest.raises(ValueError, match="physics_unroll must be true or false, got 'yes'"):
        with_overrides(EngineParams(), "physics_unroll=yes")
    with pytest.raises(ValueError, match="scan_unroll must be of type int, got 'four'"):
        with_overrides(EngineParams(), "scan_unroll=four")


def test_unrolled_physics_steps_play_the_same_matches():
    """``physics_unroll`` (the decision step's 5 physics steps as straight-line code, a GPU
    latency knob) changes nothing on the CPU: 16 matches of 20 s, every frame, bit for bit."""
    from feaso_jax.teams import get_team, home_side

    keys = rollout.match_keys(3, jnp.arange(16))
    home, hp = home_side("base", keys)
    played = [jax.tree.leaves(jax.device_get(rollout.play_matches(load_engine(with_overrides(EngineParams(), spec)), home,
                                                                  get_team("direct"), hp, (), keys, 20.0, record=True)))
              for spec in ("", "physics_unroll=true")]
    for a, b in zip(*played):
        np.testing.assert_array_equal(a, b)


def test_ball_backend_refuses_a_model_it_cannot_play():
    """A pitch with an obstacle the backend has no contact for (an ellipsoid) is refused."""
    spec = mujoco.MjSpec.from_file(str(ASSET_PATH))
    rock = spec.worldbody.add_body(name="rock", pos=[0, 5, 0])
    rock.add_geom(type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.3, 0.2, 0.1], conaffinity=1, contype=0)
    with pytest.raises(ValueError, match="planes, capsules and boxes"):
        ph.BallPhysics(spec.compile())


@pytest.mark.slow
def test_same_football_as_mjx_on_1024_matches():
    """KKBase against direct on 1 024 matches of 20 s under both backends, the same keys: no
    statistic (goals, kicks, passes, falls, restarts each way, possession, fitness) differs
    (paired t-tests, Holm over the 16 statistics, alpha 0.01). docs/engine.md has the 300 s
    comparison. Slow (about 70 s on the 2-core CPU): the default suite keeps the trajectory
    tests above, which hold the backend to MuJoCo's own steps to 1e-4 m."""
    mjx_stats, _ = equivalence.play(load_engine(EngineParams(physics="mjx")), "direct", 1024, 20.0, seed=1)
    ball_stats, _ = equivalence.play(load_engine(EngineParams(physics="ball")), "direct", 1024, 20.0, seed=1)
    result = equivalence.compare(mjx_stats, ball_stats)
    assert result["same"], {k: (r["a"], r["b"], r["p_holm"]) for k, r in result["statistics"].items() if r["p_holm"] < 0.05}
    assert np.mean(mjx_stats["kicks_opponent"]) > 2  # the matches had football in them (2.8 kicks in 20 s)
    assert abs(result["statistics"]["kicks_opponent"]["difference"]) < 0.1 * np.mean(mjx_stats["kicks_opponent"])


def test_both_backends_have_the_physics_interface():
    """``engine.physics.Physics`` is the interface the engine plays through: both backends have its
    methods with its parameters."""
    import inspect

    from feaso_jax.engine import physics

    wanted = {n: inspect.signature(f) for n, f in vars(physics.Physics).items() if inspect.isfunction(f) and not n.startswith("_")}
    assert set(wanted) == {"init", "place", "set_velocity", "halt", "step"}
    for backend in (physics.BallPhysics, physics.MjxPhysics):
        for name, sig in wanted.items():
            assert list(inspect.signature(getattr(backend, name)).parameters) == list(sig.parameters), (backend, name)
