"""What a team policy sees and does, in its own frame.

Every policy is written as if it played on the left, attacking toward +x: the engine rotates
the world by 180 deg for the right-hand team. A policy is a pure function

    act(params, obs: TeamObservation, key) -> TeamAction

of a parameter pytree (e.g. the home team's strategy vector, docs/design.md §4), so a batch of
matches with different parameters is one ``vmap``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

import jax
import jax.numpy as jnp

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.vectors import norm

# The restart situation from the team's point of view.
LIVE_BALL = 0
OUR_RESTART = 1  # our kick-off, kick-in, corner or goal kick: we must take it
THEIR_RESTART = 2  # theirs: the referee keeps us 2 m from the ball
DEAD_BALL = 3  # before kick-off, after a goal, game over: nobody may touch the ball

KICKOFF_FORMATION = jnp.array(
    [
        [-14.0, 0.0],  # G
        [-1.0, 0.0],  # MA
        [-3.0, 3.0],  # LF
        [-3.0, -3.0],  # RF
        [-7.0, 3.0],  # LS
        [-7.0, -3.0],  # RS
        [-6.0, 5.5],  # LM
        [-6.0, -5.5],  # RM
        [-11.0, 3.0],  # LD
        [-11.0, -3.0],  # RD
        [-11.5, 0.0],  # CD
    ]
)
"""Where a team stands at kick-off, in its own frame (roles in the order of docs/design.md §4)."""

ROLE_NAMES = ("G", "MA", "LF", "RF", "LS", "RS", "LM", "RM", "LD", "RD", "CD")


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class TeamObservation:
    own_pos: jax.Array  # (11, 2) m
    own_heading: jax.Array  # (11,) rad
    own_fallen: jax.Array  # (11,) bool
    opp_pos: jax.Array  # (11, 2) m
    opp_fallen: jax.Array  # (11,) bool
    ball_pos: jax.Array  # (2,) m
    ball_vel: jax.Array  # (2,) m/s
    situation: jax.Array  # int: LIVE_BALL, OUR_RESTART, THEIR_RESTART or DEAD_BALL
    time: jax.Array  # s since kick-off of the match

    @staticmethod
    def example() -> "TeamObservation":
        """An observation with the engine's shapes and dtypes (the kick-off, ball at the centre):
        what a policy is traced with to check it before any match."""
        return TeamObservation(
            own_pos=KICKOFF_FORMATION,
            own_heading=jnp.zeros(11),
            own_fallen=jnp.zeros(11, bool),
            opp_pos=KICKOFF_FORMATION * jnp.array([-1.0, -1.0]),
            opp_fallen=jnp.zeros(11, bool),
            ball_pos=jnp.zeros(2),
            ball_vel=jnp.zeros(2),
            situation=jnp.int32(DEAD_BALL),
            time=jnp.float32(0.0),
        )


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class TeamAction:
    target: jax.Array  # (11, 2) where each player walks to
    kick: jax.Array  # (11,) bool: kick as soon as the ball is kickable
    aim: jax.Array  # (11, 2) where a kick should send the ball


@dataclasses.dataclass(frozen=True)
class StrategySpace:
    """The parameters a team lets the optimizers evolve: a box of named real numbers and the
    hand-made vector that seeds the EA (X_seed, the paper's KKBase for the FEASO team).

    The team's ``act`` receives one vector of ``len(names)`` numbers in this order; the EA's
    operators clip every genome to [lower, upper] (docs/design.md §4, §7)."""

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    seed: tuple[float, ...]
    units: tuple[str, ...] = ()  # one per name; empty: every parameter in metres

    def __post_init__(self) -> None:
        as_floats = lambda v: tuple(
            float(a) for a in jnp.asarray(v, jnp.float32).reshape(-1).tolist()
        )
        for field in ("lower", "upper", "seed"):
            object.__setattr__(self, field, as_floats(getattr(self, field)))
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "units", tuple(self.units) or ("m",) * len(self.names))
        n = len(self.names)
        if n == 0 or any(len(getattr(self, f)) != n for f in ("lower", "upper", "seed", "units")):
            raise ValueError(
                f"a strategy space needs as many lower, upper, seed and units as names ({n})"
            )
        if len(set(self.names)) != n or not all(
            isinstance(a, str) and a.isidentifier() for a in self.names
        ):
            raise ValueError(
                f"strategy parameter names must be distinct identifiers, got {self.names}"
            )
        for name, lo, hi, x in zip(self.names, self.lower, self.upper, self.seed):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and lo <= x <= hi):
                raise ValueError(
                    f"strategy parameter {name!r}: needs finite lower < upper and the seed within "
                    f"them, got [{lo:g}, {hi:g}] and {x:g}"
                )

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def lo(self) -> jax.Array:
        return jnp.array(self.lower, jnp.float32)

    @property
    def hi(self) -> jax.Array:
        return jnp.array(self.upper, jnp.float32)

    @property
    def x_seed(self) -> jax.Array:
        """X_seed, the hand-made strategy the EA starts from."""
        return jnp.array(self.seed, jnp.float32)

    def clip(self, x):
        """``x`` (..., dim) clipped to the box (applied after every mutation)."""
        return jnp.clip(x, self.lo, self.hi)

    def random(self, key, n: int):
        """``n`` strategies drawn uniformly in the box (KKRandom: a new one per match)."""
        return jax.random.uniform(key, (n, self.dim), minval=self.lo, maxval=self.hi)


@dataclasses.dataclass(frozen=True, eq=False)
class Team:
    """A named policy with its default parameters (a pytree with no batch axis).

    A team with a ``space`` can be the home team of ``feaso evolve``: its ``act`` takes a
    strategy vector of that space as ``params``, and plays its seed by default.

    ``speed`` scales the engine's walking limits (speed and acceleration) and ``kick_noise``
    the direction and power errors of its kicks: a "champion" is a policy with better motor
    skills, not only better decisions (docs/design.md §5). Compared and hashed by identity: it keys
    the cache of compiled match kernels."""

    name: str
    description: str
    act: Callable[[Any, TeamObservation, jax.Array], TeamAction]
    default_params: Any = ()
    speed: float = 1.0
    kick_noise: float = 1.0
    space: StrategySpace | None = None  # the parameters an EA may evolve (a home team's)

    def __post_init__(self) -> None:
        if not (0.0 < self.speed <= 2.0 and 0.0 <= self.kick_noise <= 2.0):
            raise ValueError(
                f"team {self.name!r}: speed must be in (0, 2] and kick_noise in [0, 2]"
            )
        if (
            self.space is not None
            and isinstance(self.default_params, tuple)
            and not self.default_params
        ):
            # plays X_seed unless told otherwise
            object.__setattr__(self, "default_params", self.space.x_seed)

    def decide(self, params, obs: TeamObservation, key) -> TeamAction:
        """``act`` with ``params``, or with the team's ``default_params`` where its side of the
        match was given none (``()``: an opponent, a scripted team)."""
        return self.act(
            self.default_params if isinstance(params, tuple) and not params else params, obs, key
        )

    def skill(self, params):
        """(speed factor, kick-noise factor) for a match played with ``params``."""
        del params
        return jnp.float32(self.speed), jnp.float32(self.kick_noise)


@dataclasses.dataclass(frozen=True, eq=False)
class Mixture(Team):
    """Several teams behind one policy: the parameter is the index of the team to play.

    A batch of matches against different opponents is then one ``vmap`` (each match switches
    to its own opponent's policy and skill), so a generation evaluated against a list of
    opponents is still one batched rollout (paper section 5.1, generalisation).

    A mixture may end with a team that plays the strategy vector each match carries (the
    attack-style space ``styles``): the parameter is then (index, vector of ``vector_dim``),
    and the other members, which play their own default parameters, ignore the vector."""

    members: tuple = ()
    # the last member's strategy dimension when it plays each match's vector, else 0
    vector_dim: int = 0

    def skill(self, params):
        index, vector = params if self.vector_dim else (params, None)
        fixed = self.members[:-1] if self.vector_dim else self.members
        skills = [t.skill(()) for t in fixed] + (
            [self.members[-1].skill(vector)] if self.vector_dim else []
        )
        return jnp.stack([s[0] for s in skills])[index], jnp.stack([s[1] for s in skills])[index]


def mixture(teams, vector_team: Team | None = None) -> Mixture:
    """One ``Mixture`` of ``teams``, each playing its own default parameters, and last
    ``vector_team`` (one with a strategy space) playing the vector of each match."""
    teams = tuple(teams)
    if not teams and vector_team is None:
        raise ValueError("a mixture needs at least one team")
    dim = 0 if vector_team is None else vector_team.space.dim

    def act(params, obs, key):
        index, vector = params if dim else (params, None)
        branches = [lambda o, k, t=t: t.act(t.default_params, o, k) for t in teams]
        if dim:
            branches.append(lambda o, k: vector_team.act(vector, o, k))
        return jax.lax.switch(index, branches, obs, key)

    members = teams + ((vector_team,) if dim else ())
    names = "+".join(t.name for t in members)
    default = (jnp.int32(0), jnp.zeros(dim, jnp.float32)) if dim else jnp.int32(0)
    return Mixture(
        names,
        f"one of {', '.join(t.name for t in members)} per match",
        act,
        default,
        members=members,
        vector_dim=dim,
    )


def formation_targets(team: Team, params, ball):
    """Where ``team`` playing ``params`` sends its eleven players (11, 2) for a ball at ``ball``
    (2,) in its own frame while the other side restarts play, so that nobody goes for the ball:
    its formation (for the FEASO team, the role targets of paper Fig. 3)."""
    obs = dataclasses.replace(
        TeamObservation.example(),
        ball_pos=jnp.asarray(ball, jnp.float32),
        situation=jnp.int32(THEIR_RESTART),
    )
    return team.act(params, obs, jax.random.PRNGKey(0)).target


def situation_for(mode, left: bool):
    """Map a SimSpark play mode to LIVE_BALL / OUR_RESTART / THEIR_RESTART / DEAD_BALL."""
    ours, theirs = (
        (pm.RESTARTS_LEFT, pm.RESTARTS_RIGHT) if left else (pm.RESTARTS_RIGHT, pm.RESTARTS_LEFT)
    )
    return jnp.where(
        mode == pm.PLAY_ON,
        LIVE_BALL,
        jnp.where(
            pm.mode_in(mode, ours),
            OUR_RESTART,
            jnp.where(pm.mode_in(mode, theirs), THEIR_RESTART, DEAD_BALL),
        ),
    )


def nearest_player(pos, point, available):
    """Index of the available player nearest to ``point`` (the first player if none is)."""
    d = norm(pos - point)
    return jnp.argmin(jnp.where(available, d, jnp.inf))


def with_player(target, i, point):
    """``target`` (11, 2) with player ``i``'s row set to ``point`` (2,), for an ``i`` computed
    in the policy (``nearest_player``): a select, which fuses with the code around it, where
    ``target.at[i].set(point)`` with such an ``i`` is a scatter over a batch of matches, a kernel
    of its own. (The engine uses it for any row of a small table, e.g. a team's kick position.)"""
    return jnp.where((jnp.arange(target.shape[0]) == i)[:, None], point, target)


def behind_ball(ball, aim, distance):
    """The point ``distance`` behind the ball on the line from ``aim`` through the ball."""
    u = aim - ball
    return ball - distance * u / jnp.maximum(norm(u), 1e-6)
