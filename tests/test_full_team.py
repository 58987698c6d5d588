"""``koalas-full`` (``teams.full``): the FEASO team with its attack evolved too. At its seed it is
KKBase, match for match; its attacking numbers change how it plays. Real matches."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.teams import get_team, home_side
from feaso_jax.teams.full import ATTACK, FULL, SPACE, defence
from feaso_jax.teams.home import HOME, KKBASE


def _play(engine, team, x, opponent="wings", n=24, seconds=60.0):
    keys = rollout.match_keys(11, jnp.arange(n))
    _, params = home_side("file", keys, x, team)
    return jax.device_get(play_batches(engine, team, get_team(opponent), params, (), keys, seconds)[0])


def test_the_space_is_table_1_then_the_attack_and_its_seed_is_kkbase():
    assert SPACE.names[:9] == HOME.space.names and SPACE.names[9:] == ATTACK.names and SPACE.dim == 20
    np.testing.assert_array_equal(np.asarray(defence(SPACE.x_seed)), np.asarray(KKBASE))
    assert get_team("koalas-full") is FULL


def test_at_its_seed_every_match_is_kkbases(engine):
    for opponent in ("wings", "passing"):
        full = _play(engine, FULL, SPACE.x_seed, opponent)
        base = _play(engine, HOME, KKBASE, opponent)
        for field in dataclasses.fields(full):
            np.testing.assert_array_equal(getattr(full, field.name), getattr(base, field.name), err_msg=field.name)


def test_its_attacking_numbers_change_how_it_plays(engine):
    base = _play(engine, FULL, SPACE.x_seed)
    x = np.asarray(SPACE.x_seed).copy()
    i = {n: j for j, n in enumerate(SPACE.names)}
    x[i["shoot_range"]], x[i["passing"]], x[i["forward_ahead"]] = 10.0, 1.0, 8.0  # shoot late, pass, push the forwards up
    other = _play(engine, FULL, x)
    assert other.passes[:, 0].sum() > 1.3 * max(base.passes[:, 0].sum(), 1)  # 83 against 54 when written
    assert not np.array_equal(other.goals, base.goals)
    np.testing.assert_array_equal(np.asarray(defence(jnp.asarray(x))), np.asarray(KKBASE))  # the defence unchanged
