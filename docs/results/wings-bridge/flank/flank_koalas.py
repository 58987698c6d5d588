"""The koalas defence with a tenth distance: the centre defender's distance from the ball while
the ball is wide (|y| > WIDE metres), `cd_ball_wide`, beside Table 1's `cd_ball` for a central
ball. A team file (docs/teams.md): `--home docs/results/wings-bridge/flank/flank_koalas.py:FLANK`.

Its seed is KKBase with `cd_ball_wide` = `cd_ball` = 3 m, where it plays KKBase's very
positions, so `feaso benchmark`'s KKBase for this team is KKBase. It tests the wings-bridge
study's reading: a deep centre defender holds `wings`' crosses and a close one presses `direct`
and `champion`, so one depth for both costs one of them."""

import jax.numpy as jnp

from feaso_jax.engine.policy import StrategySpace, Team
from feaso_jax.teams.home import SPACE, clearance_aim, role_targets, take_ball

WIDE = 4.0  # m: a ball farther than this from the pitch's long axis is on a wing

FLANK_SPACE = StrategySpace(
    names=(*SPACE.names, "cd_ball_wide"),
    lower=(*SPACE.lower, 0.5),
    upper=(*SPACE.upper, 10.0),
    seed=(*SPACE.seed, 3.0),
)


def flank_act(x, obs, key):
    del key
    ball = obs.ball_pos
    nine = x[:9].at[6].set(jnp.where(jnp.abs(ball[1]) > WIDE, x[9], x[6]))
    return take_ball(obs, role_targets(nine, ball), clearance_aim(ball))


FLANK = Team(
    "koalas-flank",
    "the koalas defence with a second centre-defender depth for a ball on the wing",
    flank_act,
    space=FLANK_SPACE,
)
