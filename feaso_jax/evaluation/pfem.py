"""PFEM, the parallel fitness evaluation (paper section 4.2, Table 4) on the batched engine.

A generation's candidates are laid out as one batch of candidates x opponents x replicas matches
(``match_inputs``) and played by one jitted, vmapped rollout (``play``): the home team is the
configured home team (``evaluation.home``, the FEASO defence by default) with each candidate's
strategy, the opponent is a ``Mixture`` of the configured teams (each match plays its own). Match
keys are ``match_keys(seed, generation, slot, replica, opponent)`` (docs/design.md §3), so a
candidate's matches do not depend on the batch: not on its size, not on the other candidates, not on
other runs packed into it (``feaso sweep`` plays many EA runs' generations as one batch).

The optimizers receive each match's fitness (``match_fitness``, candidates x opponents x
replicas), never the match statistics; ``feaso_jax.ea.estimates`` turns them into the PFEM
aggregate (mean - variance of the p replicas against each opponent, averaged over the
opponents) or the plain mean.

Over several devices (all of this process's, or all of several processes' after
``jax.distributed.initialize``) the match axis is sharded on a 1-D mesh ``"matches"``: the batch is
padded with copies of its last match to a multiple of ``batching.LANES`` per device, each device
plays its slice, and every process gets every result (``batching.play_batches``, the one batching
routine, also used by the benchmark, the landscape and ``feaso match``). A match's result does not
depend on the device that plays it, on the other matches of its call or on the call's size
(``batching.LANES``, ``feaso_jax.xla_cpu``), so the EA's history is the same on one device or many.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from feaso_jax.config import EvaluationConfig
from feaso_jax.engine import rollout
from feaso_jax.engine.measures import objective_values, split_objective
from feaso_jax.engine.model import Engine, load_engine
from feaso_jax.engine.params import EngineParams
from feaso_jax.engine.policy import Team, mixture
from feaso_jax.engine.stats import FitnessParams, fitness
from feaso_jax.evaluation import batching
from feaso_jax.teams import get_team, home_team
from feaso_jax.teams.styles import STYLES


@dataclasses.dataclass(frozen=True, eq=False)
class Arena:
    """Where matches are played: the engine, the home team whose strategies are scored, the
    opponents (one ``Mixture``, built once: it keys compiled kernels), the match length, the
    matches per device call and the device mesh.

    Hashed by identity (it is a static argument of the jitted ``play``)."""

    engine: Engine
    home: Team
    opponent_names: tuple[str, ...]
    opponents_team: Team
    seconds: float
    batch_size: int = 0  # matches per device call, 0 for all at once
    mesh: Mesh | None = None  # the devices the matches are sharded over (None: one device)
    styles: int = 0  # columns of attack styles after the named opponents (evaluation.styles)
    # columns of the adversary's hall of fame after the styles (adversary.archive)
    archive_slots: int = 0
    # (archive_slots, style dim) its attacks, where a race plays them; else each generation's
    archive: Any = None
    # (named,) X_seed's fitness per match against each named opponent (tail_reference = "seed")
    reference: Any = None

    @property
    def columns(self) -> int:
        """The opponent columns a candidate plays: the named opponents, the styles, the archive."""
        return len(self.opponent_names) + self.styles + self.archive_slots

    def away(self, column, style_keys, archive=None):
        """``away_params`` of matches against ``column`` (M,) of this arena (``archive``: the hall
        of fame they play, by default the arena's, none for matches against the named opponents
        and the styles only)."""
        return away_params(
            len(self.opponent_names),
            self.styles,
            column,
            style_keys,
            self.archive if archive is None else archive,
            vector=self.styles > 0 or self.archive_slots > 0,
        )

    @property
    def devices(self) -> int:
        return 1 if self.mesh is None else self.mesh.size

    @property
    def device_list(self) -> list:
        """The devices that play: the mesh's, or this process's first."""
        return jax.devices()[:1] if self.mesh is None else list(self.mesh.devices.flat)


def match_mesh(devices=None) -> Mesh | None:
    """A 1-D mesh ``"matches"`` over ``devices`` (default: every device of every process), or
    None for a single device."""
    devices = jax.devices() if devices is None else list(devices)
    return Mesh(np.array(devices), ("matches",)) if len(devices) > 1 else None


def engine_for(cfg: EvaluationConfig) -> Engine:
    """The engine ``cfg``'s matches are played on: the pitch with its ``physics`` backend."""
    return load_engine(EngineParams(physics=cfg.physics))


def make_arena(
    engine: Engine,
    cfg: EvaluationConfig,
    mesh: Mesh | None = None,
    batch_size: int | None = None,
    archive: int = 0,
) -> Arena:
    """The arena of ``cfg``'s opponents and match length (``batch_size`` defaults to the
    config's), with ``archive`` columns of an adversary's hall of fame and, under
    ``tail_reference = "seed"``, X_seed's fitness against each named opponent
    (``seed_reference``, played here)."""
    arena = Arena(
        engine=engine,
        home=home_team(cfg.home),
        opponent_names=tuple(cfg.opponents),
        opponents_team=_opponents_team(tuple(cfg.opponents), cfg.styles > 0 or archive > 0),
        seconds=cfg.match_seconds,
        batch_size=cfg.batch_size if batch_size is None else batch_size,
        mesh=mesh,
        styles=cfg.styles,
        archive_slots=archive,
    )
    if cfg.tail_reference == "seed":
        arena = dataclasses.replace(
            arena, reference=seed_reference(arena, cfg.reference_matches, cfg.penalty_fraction)
        )
    return arena


REFERENCE_STREAM = 0x5EED_0000
"""First index of the keys of X_seed's reference matches, (0, REFERENCE_STREAM, 0, opponent,
i): the same for every run seed, above any generation number (at most 100 000)."""


def seed_reference(arena: Arena, matches: int, penalty_fraction: float) -> np.ndarray:
    """(named opponents,) X_seed's mean fitness per match (Eq. 4) against each named opponent of
    ``arena`` over ``matches`` matches of its own keys: what ``tail_reference = "seed"`` counts a
    candidate's fitness from, so that the tail is where it gains least over KKBase. The fitness
    of one match has a standard deviation near 1, so 256 matches fix each within about 0.06."""
    named = len(arena.opponent_names)
    opp, i = np.meshgrid(np.arange(named), np.arange(matches), indexing="ij")
    keys = rollout.match_keys(0, REFERENCE_STREAM, 0, opp.reshape(-1), i.reshape(-1))
    home = jnp.broadcast_to(arena.home.space.x_seed, (keys.shape[0], arena.home.space.dim))
    stats = play(arena, home, arena.away(opp.reshape(-1), keys), keys)
    return (
        np.asarray(fitness(stats, FitnessParams(penalty_fraction)), np.float64)
        .reshape(named, matches)
        .mean(-1)
    )


@functools.lru_cache(maxsize=64)
def _opponents_team(names: tuple[str, ...], styles: bool) -> Team:
    """One ``Mixture`` of the named opponents, and the attack-style space last when ``styles``
    (the same object for the same list: it keys compiled kernels)."""
    return mixture([get_team(n) for n in names], STYLES if styles else None)


STYLE_DRAW = 0x57E1
"""The fold-in of a match key that draws a style from it (``style_of``)."""


def style_of(keys):
    """A style of the attack-style space per key (M, 2), drawn uniformly in its box."""
    return jax.vmap(lambda k: STYLES.space.random(jax.random.fold_in(k, STYLE_DRAW), 1)[0])(keys)


def away_params(named: int, styles: int, column, style_keys, archive=None, vector: bool = False):
    """The opponents' ``Mixture`` parameter of matches against ``column`` (M,): ``named``
    opponents, then ``styles`` style columns, then the attacks of ``archive`` (K, style dim).
    The column itself for a mixture without the style space; for one with it (``styles``, an
    ``archive`` or ``vector``: ``make_arena``'s condition) (the member's index, the style vector:
    for a style column the draw of its ``style_keys`` (M, 2), for an archive column its attack,
    zeros for the named ones)."""
    column = jnp.asarray(column, jnp.int32)
    if not (styles or archive is not None or vector):
        return column
    is_style = column >= named
    vector = (
        style_of(style_keys)
        if styles
        else jnp.zeros((column.shape[0], STYLES.space.dim), jnp.float32)
    )
    if archive is not None:
        slot = column - named - styles
        vector = jnp.where(
            (slot >= 0)[:, None], jnp.asarray(archive, jnp.float32)[jnp.clip(slot, 0)], vector
        )
    return jnp.where(is_style, named, column), jnp.where(is_style[:, None], vector, 0.0)


def matches_per_candidate(cfg: EvaluationConfig, archive: int = 0) -> int:
    """Matches of one candidate in a generation: p against every opponent column."""
    return (len(cfg.opponents) + cfg.styles + archive) * cfg.replicas


def _constrain(mesh: Mesh | None, tree, spec):
    if mesh is None:
        return tree
    return jax.lax.with_sharding_constraint(tree, NamedSharding(mesh, spec))


def replicated(mesh: Mesh | None, tree):
    """``tree`` as a full copy on every device of ``mesh`` (an EA state after a step: every
    process holds all of it)."""
    return _constrain(mesh, tree, PartitionSpec())


COMMON_SLOT = 0xC0DE_0000
"""The candidate index of every match key under ``evaluation.common_keys``: all candidates of a
generation play the keys of this one slot (above any slot a generation can have)."""
STYLE_SLOT = 0x57E1_0000
"""The candidate index of the keys that draw a generation's styles (one per style column, the
same for every candidate and replica: ``match_inputs``)."""


@functools.partial(jax.jit, static_argnums=0)
def match_inputs(cfg: EvaluationConfig, seed, generation, candidates, archive=None):
    """The matches that score ``candidates`` (n, d) in ``generation`` of the run ``seed``,
    candidate-major: (home strategies (M, d), the opponents' parameters (``away_params``: their
    indices, with the styles' vectors under ``evaluation.styles``), keys (M, 2)) with
    M = n x columns x replicas. The candidate in row i is slot i of the generation; under
    ``common_keys`` every slot plays the same keys (common random numbers). Style column j
    plays the style drawn from the key (seed, generation, STYLE_SLOT, 0, j): fresh every
    generation, common to every candidate and replica; then come the ``archive``'s attacks
    (K, style dim), an adversary's hall of fame (``evolution.adversary``)."""
    n_archive = 0 if archive is None else archive.shape[0]
    n, n_opp, p = candidates.shape[0], len(cfg.opponents) + cfg.styles + n_archive, cfg.replicas
    cand, opp, rep = jnp.meshgrid(jnp.arange(n), jnp.arange(n_opp), jnp.arange(p), indexing="ij")
    slot = jnp.full_like(cand, COMMON_SLOT) if cfg.common_keys else cand
    keys = rollout.match_keys(seed, generation, slot, rep, opp).reshape(-1, 2)
    opp = opp.reshape(-1)
    style_keys = rollout.match_keys(seed, generation, STYLE_SLOT, 0, opp) if cfg.styles else None
    return (
        candidates[cand.reshape(-1)],
        away_params(len(cfg.opponents), cfg.styles, opp, style_keys, archive),
        keys,
    )


def play(arena: Arena, home_params, away_params, keys, batch_size: int | None = None):
    """Play the matches (home strategies, opponent indices into ``arena.opponent_names``,
    keys) in ``arena``: ``batching.play_batches`` with its home team, opponents, match length, call
    size (``batch_size``, else the arena's) and mesh. Returns their ``MatchStats`` on the host."""
    return batching.play_batches(
        arena.engine,
        arena.home,
        arena.opponents_team,
        home_params,
        away_params,
        keys,
        arena.seconds,
        arena.batch_size if batch_size is None else batch_size,
        arena.mesh,
    )[0]


def match_fitness(cfg: EvaluationConfig, stats, n: int, reference=None):
    """The fitness of every match (Eq. 4) of n candidates laid out by ``match_inputs``, shaped
    (n, opponent columns, replicas): what the optimizers receive (``ea.estimates`` pools them).
    Given the ``reference`` (named,) (``Arena.reference``), each named opponent's column counts
    from X_seed's fitness against it: a constant per column, so a mean over the columns moves by
    the same amount for every candidate and only the tail's choice of the worst changes."""
    f = fitness(stats, FitnessParams(cfg.penalty_fraction)).reshape(n, -1, cfg.replicas)
    if reference is None:
        return f
    return f.at[:, : len(cfg.opponents)].add(-jnp.asarray(reference, f.dtype)[None, :, None])


def match_objectives(cfg: EvaluationConfig, names: tuple[str, ...], stats, n: int):
    """Each match's ``names`` objectives (``engine.measures.objective_values``, every one maximised)
    of n candidates laid out by ``match_inputs``, shaped (n, opponent columns, replicas,
    objectives): what a multi-objective optimizer receives.

    An objective restricted to one named opponent ("goals_against@wings") is its measure times
    the number of columns in that opponent's column and 0 in every other: the optimizer's
    estimate of an objective, the mean over all of a candidate's matches, is then exactly the
    mean over its matches against that opponent."""
    v = objective_values(stats, names, FitnessParams(cfg.penalty_fraction))
    v = v.reshape(n, -1, cfg.replicas, len(names))
    columns = v.shape[1]
    for j, name in enumerate(names):
        opponent = split_objective(name)[1]
        if opponent:
            keep = (jnp.arange(columns) == cfg.opponents.index(opponent))[None, :, None]
            v = v.at[..., j].set(jnp.where(keep, v[..., j] * columns, 0.0))
    return v
