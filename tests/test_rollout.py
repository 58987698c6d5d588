"""Whole matches through the batched rollout (real MJX): goals, determinism, a full 300 s match."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine import rollout
from feaso_jax.teams.scripted import CHASER, STATUE


@pytest.fixture(scope="module")
def attack_vs_statues(engine):
    """16 matches of 60 s: chaser (right) attacks a standing-still home team."""
    keys = rollout.match_keys(7, jnp.arange(16))
    stats, frames = rollout.play_matches(engine, STATUE, CHASER, (), (), keys, 60.0, record=True)
    return keys, jax.device_get(stats), jax.device_get(frames)


def test_goals_happen_and_are_counted_once(attack_vs_statues):
    _, stats, frames = attack_vs_statues
    assert stats.goals[:, 1].sum() >= 5  # the attackers score against statues
    assert stats.goals[:, 0].sum() == 0  # statues never kick
    modes = frames.mode  # (match, step)
    entered = (modes[:, 1:] == pm.GOAL_RIGHT) & (modes[:, :-1] != pm.GOAL_RIGHT)
    entered = entered.sum(1) + (modes[:, 0] == pm.GOAL_RIGHT)
    np.testing.assert_array_equal(entered, stats.goals[:, 1])
    np.testing.assert_array_equal(frames.goals[:, -1], stats.goals)
    has_goal = stats.goals[:, 1] > 0
    assert np.all(stats.first_goal_against_s[has_goal] > 0)
    assert np.all(stats.first_goal_against_s[~has_goal] == -1)


def test_statistics_add_up(attack_vs_statues, engine):
    _, stats, frames = attack_vs_statues
    np.testing.assert_array_equal(stats.region_cycles.sum(1), stats.cycles)
    stopped = np.isin(frames.mode, pm.STOPPED).sum(1)
    np.testing.assert_array_equal(stats.cycles + stopped, engine.steps_for(60.0))
    assert np.all(stats.possession_home <= stats.cycles)
    # attacked from the right, the ball spends most of its time in the home half
    assert stats.region_cycles[:, :2].sum() > stats.region_cycles[:, 2:].sum()


def test_players_keep_their_limits_in_play(attack_vs_statues, engine):
    _, _, frames = attack_vs_statues
    step = np.linalg.norm(np.diff(frames.pos, axis=1), axis=-1)  # (match, step, player)
    beamed = np.isin(frames.mode[:, 1:], [pm.KICK_OFF_LEFT, pm.KICK_OFF_RIGHT])[..., None]
    # walking speed limit (overlap pushes and referee clearances aside)
    assert np.quantile(step[~np.broadcast_to(beamed, step.shape)], 0.999) <= engine.params.max_forward_speed * engine.decision_dt + 1e-4
    d = np.linalg.norm(frames.pos[:, :, :, None] - frames.pos[:, :, None, :], axis=-1)
    d += np.eye(22) * 100
    assert d.min() > 1.5 * engine.params.body_radius  # no overlap beyond a few cm
    ball = frames.ball
    assert np.all(np.abs(ball[..., 0]) < 16.5) and np.all(np.abs(ball[..., 1]) < 11.0)
    assert np.all(ball[..., 2] > 0.0) and np.all(ball[..., 2] < 0.2)
    # fallen players lie still (only a walker bumping into them pushes them a few cm)
    fallen = frames.fallen[:, 1:] & frames.fallen[:, :-1] & ~np.broadcast_to(beamed, step.shape)
    assert fallen.sum() > 100
    assert np.median(step[fallen]) == 0.0 and step[fallen].max() < 0.08


def test_same_key_same_match_and_replicas_differ(engine, attack_vs_statues):
    keys, stats, _ = attack_vs_statues
    again = jax.device_get(rollout.play_matches(engine, STATUE, CHASER, (), (), keys[::-1], 60.0, record=True)[0])
    for a, b in zip(jax.tree.leaves(stats), jax.tree.leaves(again)):
        np.testing.assert_array_equal(a, b[::-1])  # bit-identical whatever the batch position
    signature = np.stack([stats.kicks[:, 1], stats.possession_home, stats.region_cycles[:, 0]], 1)
    assert len({tuple(r) for r in signature}) >= 12  # different replicas play different matches


def test_a_match_is_the_same_at_every_call_size(engine):
    """KKBase against ``direct``, 30 s: the first 16 matches, frame by frame (the ball, every
    player, every decision step), are bit-identical in calls of 16, 64 and 256 (whole
    ``batching.LANES``). With XLA's default CPU code (YNNPACK fusions and FMA, see
    ``feaso_jax.xla_cpu``) the call of 16 played them otherwise in the last bits."""
    import os
    import platform

    from feaso_jax import xla_cpu
    from feaso_jax.teams import get_team, home_side

    assert set(xla_cpu.flags_for(platform.machine())) <= set(os.environ["XLA_FLAGS"].split())
    keys = rollout.match_keys(5, jnp.arange(256))
    home, hp = home_side("base", keys)
    played = [jax.tree.leaves(jax.device_get(rollout.play_matches(engine, home, get_team("direct"), jax.tree.map(lambda a: a[:n], hp), (),
                                                                  keys[:n], 30.0, record=True)))
              for n in (16, 64, 256)]
    for other in played[1:]:
        for a, b in zip(played[0], other):
            np.testing.assert_array_equal(a[:16], b[:16])


@pytest.mark.filterwarnings("ignore:JAX's backends started")
def test_cpu_flags_respect_the_user_the_architecture_and_untested_versions(monkeypatch):
    from feaso_jax import xla_cpu

    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    assert xla_cpu.configure(env, "x86_64") == (xla_cpu.YNN_OFF, xla_cpu.NO_FMA)
    assert env["XLA_FLAGS"] == f"--xla_force_host_platform_device_count=2 {xla_cpu.YNN_OFF} {xla_cpu.NO_FMA}"
    assert xla_cpu.configure(env, "x86_64") == ()  # set once
    mine = {"XLA_FLAGS": "--xla_cpu_max_isa=AVX2"}
    assert xla_cpu.configure(mine, "x86_64") == (xla_cpu.YNN_OFF,) and "AVX2" in mine["XLA_FLAGS"] and "=AVX " not in mine["XLA_FLAGS"] + " "
    arm = {}
    assert xla_cpu.configure(arm, "aarch64") == (xla_cpu.YNN_OFF,) and arm["XLA_FLAGS"] == xla_cpu.YNN_OFF
    monkeypatch.setattr(xla_cpu, "TESTED_JAXLIB", ())
    other = {}
    assert xla_cpu.configure(other, "x86_64") == () and "XLA_FLAGS" not in other


def test_a_match_does_not_depend_on_the_other_matches_of_its_call(engine):
    """KKBase against ``direct``: the first 16 matches of a call of 32 are bit-identical whatever
    the other 16 are."""
    from feaso_jax.teams import get_team, home_side

    ours = rollout.match_keys(7, jnp.arange(16))
    played = []
    for other_seed in (8, 9):
        keys = jnp.concatenate([ours, rollout.match_keys(other_seed, jnp.arange(16))])
        home, hp = home_side("base", keys)
        played.append(jax.tree.leaves(jax.device_get(rollout.play_matches(engine, home, get_team("direct"), hp, (), keys, 30.0))))
    for a, b in zip(*played):
        np.testing.assert_array_equal(a[:16], b[:16])
    assert any(not np.array_equal(a[16:], b[16:]) for a, b in zip(*played))  # the other matches did differ


def test_match_keys_depend_only_on_the_indices():
    k = rollout.match_keys(3, jnp.arange(4)[:, None], jnp.arange(3)[None, :])
    assert k.shape[:2] == (4, 3)
    np.testing.assert_array_equal(k[2, 1], rollout.match_keys(3, 2, 1))
    assert not np.array_equal(k[2, 1], k[1, 2])
    assert not np.array_equal(rollout.match_keys(3, 0), rollout.match_keys(4, 0))


def test_full_300_second_match_has_nothing_nan(engine):
    keys = rollout.match_keys(11, jnp.arange(2))
    n = engine.steps_for(300.0)

    def one(k):
        final, _ = rollout.play(engine, CHASER, CHASER, (), (), rollout.init(engine, k), n)
        return rollout.finish(final)

    final = jax.device_get(jax.jit(jax.vmap(one))(keys))
    for leaf in jax.tree.leaves(final):
        if np.issubdtype(np.asarray(leaf).dtype, np.floating):
            assert np.isfinite(leaf).all()
    assert np.allclose(final.time, 300.0, atol=1e-2)
    assert np.all(final.mode == pm.GAME_OVER)
    assert np.all(final.stats.kicks.sum(1) > 20)


DRAWS = """
import jax
def draws():
    k = jax.random.PRNGKey(11)
    k1, k2 = jax.random.split(k)
    return jax.random.uniform(k1, (1000,)), jax.random.normal(k2, (1000,)), jax.random.key_data(jax.random.split(k, 5))
def loops():
    return "while" in jax.jit(lambda k: jax.random.uniform(k, (5,))).lower(jax.random.PRNGKey(0)).compile().as_text()
"""
"""The uniforms, normals and key splits a decision step draws, and whether a draw compiles to a loop."""


def test_random_draws_are_straight_line_code_with_plain_jaxs_bits(tmp_path):
    """``xla_cpu.unroll_threefry`` (run on importing the engine): a draw compiles for the CPU
    without a loop, and its bits are those plain JAX draws with its CPU loop (and feaso's XLA
    flags) in a process that never imported feaso_jax."""
    import os
    import subprocess
    import sys

    save = "\nimport numpy as np, sys\nnp.savez(sys.argv[1], *draws(), loop=loops())\n"
    subprocess.run([sys.executable, "-c", DRAWS + save, str(tmp_path / "plain.npz")], check=True,
                   env={"JAX_PLATFORMS": "cpu", "XLA_FLAGS": os.environ["XLA_FLAGS"]})  # the same XLA code for the normals' erf_inv
    plain = np.load(tmp_path / "plain.npz")
    assert plain["loop"]  # plain JAX loops on the CPU, so the check below can fail
    here = {}
    exec(DRAWS, here)
    assert not here["loops"]()
    for i, mine in enumerate(here["draws"]()):
        np.testing.assert_array_equal(np.asarray(mine), plain[f"arr_{i}"])


def test_importing_feaso_jax_changes_nothing_until_the_set_up_call():
    """A process that imports the whole package (the engine, the studies, the command line)
    keeps its ``XLA_FLAGS`` and JAX's own threefry lowering (a draw compiles to a loop); after
    ``feaso_jax.configure_cpu()`` a draw is straight-line code and the flags name feaso's. The
    CLI applies the same set-up itself (every CLI test plays under it)."""
    import os
    import subprocess
    import sys

    code = DRAWS + """
import os, json
env_before = os.environ.get("XLA_FLAGS")
import feaso_jax, feaso_jax.engine.rollout, feaso_jax.studies.evolve, feaso_jax.cli
from feaso_jax import xla_cpu
out = {"flags_kept": os.environ.get("XLA_FLAGS") == env_before, "loops_after_import": loops(), "exports": feaso_jax.__all__}
added = feaso_jax.configure_cpu()
out["loops_after_setup"] = loops()
out["flags_after_setup"] = all(f in os.environ.get("XLA_FLAGS", "") for f in added)
print(json.dumps(out))
"""
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    r = subprocess.run([sys.executable, "-W", "ignore", "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["flags_kept"] and out["loops_after_import"] is True
    assert out["loops_after_setup"] is False and out["flags_after_setup"] and "configure_cpu" in out["exports"]
