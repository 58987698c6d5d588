"""``koalas-full``: the FEASO team with its attack evolved too (the paper's future work, section 6;
docs/multi-objective.md).

The strategy vector is the nine distances of Table 1 (``teams.home``, the same defence), then
eleven numbers of how the koalas attack. The player who takes the ball decides in this order:
a ball in the danger zone is cleared; else the taker shoots when near enough the goal and the
lane is open; else it passes when a teammate is free enough; else it carries the ball.

=============== ===== ==========================================================================
name            unit  what it sets (KKBase's value)
=============== ===== ==========================================================================
ma_ahead        m     the main attacker stands this far ahead of the ball (1.5)
forward_ahead   m     the two forwards stand this far ahead of the ball (3) ...
forward_wide    m     ... and this far to either side of it (4, plus 0.3 x the ball's y)
shoot_range     m     the taker shoots when nearer the goal centre than this (34: from anywhere)
shot_lane       m     ... and the widest shot lane is at least this open (always from 4 m) (0)
shot_placement  0-1   0 shoots at the goal centre, 1 at the post or centre with the widest lane (0)
passing         0-1   how readily the taker passes to a free teammate instead of carrying (0:
                      never; ``teams.styles.PASS_SCALE``'s rule, to ``opponents.pass_target``)
carry           m     length of a carry toward goal, turned toward open space (6)
clear_ahead     m     a clearance goes this far forward (10) ...
clear_wide      m     ... to this width on the ball's side (8)
danger_x        m     the taker clears while the ball is behind this x (-7.5: LeftRegion1)
=============== ===== ==========================================================================

At its seed the team is KKBase, the ``koalas`` team playing Table 1's seed: every match of
the two is the same (``tests/test_full_team.py``). Its first nine numbers are a ``koalas``
strategy (``defence``), and a ``koalas`` strategy is a full one with KKBase's attack
(``with_attack``).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from feaso_jax.engine.policy import StrategySpace, Team
from feaso_jax.teams import home
from feaso_jax.teams.opponents import best_dribble, best_shot, distance_to_goal, pass_target, taker
from feaso_jax.teams.scripted import SHOT_AIM
from feaso_jax.teams.styles import PASS_SCALE

ATTACK = StrategySpace(
    names=(
        "ma_ahead",
        "forward_ahead",
        "forward_wide",
        "shoot_range",
        "shot_lane",
        "shot_placement",
        "passing",
        "carry",
        "clear_ahead",
        "clear_wide",
        "danger_x",
    ),
    lower=(-4.0, -2.0, 1.0, 4.0, 0.0, 0.0, 0.0, 2.0, 2.0, 0.0, -15.0),
    upper=(8.0, 12.0, 9.0, 34.0, 2.0, 1.0, 1.0, 12.0, 20.0, 10.0, 0.0),
    seed=(*home.SUPPORT, 34.0, 0.0, 0.0, 0.0, 6.0, *home.CLEARANCE),
    units=("m", "m", "m", "m", "m", "0-1", "0-1", "m", "m", "m", "m"),
)
"""The eleven attacking numbers (module doc); the seed is KKBase's attack."""
A = {name: 9 + i for i, name in enumerate(ATTACK.names)}

SPACE = StrategySpace(
    names=home.SPACE.names + ATTACK.names,
    lower=home.SPACE.lower + ATTACK.lower,
    upper=home.SPACE.upper + ATTACK.upper,
    seed=home.SPACE.seed + ATTACK.seed,
    units=home.SPACE.units + ATTACK.units,
)
"""Table 1's nine distances, then ``ATTACK``: twenty numbers whose seed is KKBase."""


def attack_aim(x, obs):
    """Where the taker sends the ball under the full strategy ``x`` (20,): a clearance, a shot, a
    pass or a carry (module doc)."""
    ball, opp = obs.ball_pos, obs.opp_pos
    shot, clear = best_shot(ball, opp)
    shot = SHOT_AIM + x[A["shot_placement"]] * (shot - SHOT_AIM)
    dist = distance_to_goal(ball)
    shoots = (dist < x[A["shoot_range"]]) & ((clear >= x[A["shot_lane"]]) | (dist < 4.0))
    j, score = pass_target(obs, taker(obs))
    passes = score > PASS_SCALE * (1.0 - x[A["passing"]])
    aim = jnp.where(
        passes, obs.own_pos[j] + jnp.array([0.7, 0.0]), best_dribble(ball, opp, x[A["carry"]])
    )
    aim = jnp.where(shoots, shot, aim)
    return home.clearance_aim(
        ball, aim, (x[A["clear_ahead"]], x[A["clear_wide"]], x[A["danger_x"]])
    )


def full_act(x, obs, key):
    """The koalas' defence of ``x[:9]``, its attacking support and ball play of ``x[9:]``."""
    del key
    support = (x[A["ma_ahead"]], x[A["forward_ahead"]], x[A["forward_wide"]])
    return home.take_ball(obs, home.role_targets(x[:9], obs.ball_pos, support), attack_aim(x, obs))


def defence(x):
    """The ``koalas`` strategy (9,) of a full strategy ``x`` (20,): its Table 1 distances."""
    return x[..., :9]


def with_attack(x, attack=None):
    """The full strategy (20,) of the ``koalas`` strategy ``x`` (9,) attacking with ``attack``
    (11,; KKBase's by default): a defence evolved alone, as a member of the full space."""
    attack = ATTACK.seed if attack is None else attack
    return np.concatenate([np.asarray(x, np.float32), np.asarray(attack, np.float32)])


FULL = Team(
    "koalas-full",
    "the FEASO team with its attack evolved too: Table 1's nine distances and eleven attacking "
    "numbers (KKBase by default)",
    full_act,
    space=SPACE,
)
