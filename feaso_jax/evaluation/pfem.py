"""PFEM, the parallel fitness evaluation (paper section 4.2, Table 4) on the batched engine.

A generation's candidates are laid out as one batch of candidates x opponents x replicas
matches (``match_inputs``) and played by one jitted, vmapped rollout (``play``): the home team
is the configured home team (``evaluation.home``, the FEASO defence by default) with each
candidate's strategy, the opponent is a ``Mixture`` of the
configured teams (each match plays its own). Match keys are ``match_keys(seed, generation,
slot, replica, opponent)`` (docs/design.md §3), so a candidate's matches do not depend on the batch:
not on its size, not on the other candidates, not on other runs packed into it (``feaso
sweep`` plays many EA runs' generations as one batch).

The optimizers receive each match's fitness (``match_fitness``, candidates x opponents x
replicas), never the match statistics; ``feaso_jax.ea.estimates`` turns them into the PFEM
aggregate (mean - variance of the p replicas against each opponent, averaged over the
opponents) or the plain mean.

Over several devices (all of this process's, or all of several processes' after
``jax.distributed.initialize``) the match axis is sharded on a 1-D mesh ``"matches"``: the batch
is padded with copies of its last match to a multiple of ``rollout.LANES`` per device, each device plays
its slice, and the results come back replicated on every device. A match's result does not
depend on the device that plays it, so the EA's history is the same on one device or many.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from feaso_jax.config import EvaluationConfig
from feaso_jax.engine import rollout
from feaso_jax.engine.model import Engine
from feaso_jax.engine.policy import StrategySpace, Team, mixture
from feaso_jax.engine.stats import FitnessParams, fitness
from feaso_jax.teams import get_team, home_team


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


def make_arena(engine: Engine, cfg: EvaluationConfig, mesh: Mesh | None = None, batch_size: int | None = None) -> Arena:
    """The arena of ``cfg``'s opponents and match length (``batch_size`` defaults to the
    config's)."""
    return Arena(
        engine=engine,
        home=home_team(cfg.home),
        opponent_names=tuple(cfg.opponents),
        opponents_team=mixture([get_team(n) for n in cfg.opponents]),
        seconds=cfg.match_seconds,
        batch_size=cfg.batch_size if batch_size is None else batch_size,
        mesh=mesh,
    )


def home_space(cfg: EvaluationConfig) -> StrategySpace:
    """The strategy space the optimizers search: the home team's (docs/teams.md)."""
    return home_team(cfg.home).space


def matches_per_candidate(cfg: EvaluationConfig) -> int:
    return len(cfg.opponents) * cfg.replicas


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


@functools.partial(jax.jit, static_argnums=0)
def match_inputs(cfg: EvaluationConfig, seed, generation, candidates):
    """The matches that score ``candidates`` (n, d) in ``generation`` of the run ``seed``,
    candidate-major: (home strategies (M, d), opponent indices (M,), keys (M, 2)) with
    M = n x opponents x replicas. The candidate in row i is slot i of the generation; under
    ``common_keys`` every slot plays the same keys (common random numbers)."""
    n, n_opp, p = candidates.shape[0], len(cfg.opponents), cfg.replicas
    cand, opp, rep = jnp.meshgrid(jnp.arange(n), jnp.arange(n_opp), jnp.arange(p), indexing="ij")
    slot = jnp.full_like(cand, COMMON_SLOT) if cfg.common_keys else cand
    keys = rollout.match_keys(seed, generation, slot, rep, opp).reshape(-1, 2)
    return candidates[cand.reshape(-1)], opp.reshape(-1).astype(jnp.int32), keys


@functools.partial(jax.jit, static_argnums=0)
def play(arena: Arena, home_params, away_params, keys):
    """Play the matches (home strategies, opponent indices into ``arena.opponent_names``,
    keys), in device calls of ``arena.batch_size`` sharded over the mesh. Returns their
    ``MatchStats``, replicated."""
    total = keys.shape[0]
    # device calls of `chunk` matches, a multiple of rollout.LANES per device; the padding is copies of
    # the last match, whose results are dropped
    chunk = rollout.call_size(arena.batch_size, total, arena.device_list)
    chunk += -chunk % (arena.devices * rollout.LANES)
    n_chunks = -(-total // chunk)
    idx = jnp.minimum(jnp.arange(n_chunks * chunk), total - 1).reshape(n_chunks, chunk)

    def one_call(i):
        hp, ap, k = _constrain(arena.mesh, (home_params[i], away_params[i], keys[i]), PartitionSpec("matches"))
        return rollout.play_matches(arena.engine, arena.home, arena.opponents_team, hp, ap, k, arena.seconds)

    stats = one_call(idx[0]) if n_chunks == 1 else jax.lax.map(one_call, idx)
    stats = jax.tree.map(lambda a: a.reshape(-1, *a.shape[(1 if n_chunks == 1 else 2):])[:total], stats)
    return replicated(arena.mesh, stats)  # every device (and process) gets every result


def match_fitness(cfg: EvaluationConfig, stats, n: int):
    """The fitness of every match (Eq. 4) of n candidates laid out by ``match_inputs``, shaped
    (n, opponents, replicas): what the optimizers receive (``ea.estimates`` pools them)."""
    return fitness(stats, FitnessParams(cfg.penalty_fraction)).reshape(n, len(cfg.opponents), cfg.replicas)
