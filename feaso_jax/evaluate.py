"""PFEM, the parallel fitness evaluation (paper section 4.2, Table 4) on the batched engine.

A generation's candidates are laid out as one batch of candidates x opponents x replicas
matches, played by one jitted, vmapped rollout: the home team is the FEASO defence with each
candidate's strategy, the opponent is a ``Mixture`` of the configured teams (each match plays its
own). Match keys are ``match_keys(seed, generation, slot, replica, opponent)`` (design.md §3), so
a candidate's matches do not depend on the batch size or on the other candidates.

A candidate's fitness is the PFEM aggregate (mean - variance) of its p replicas against each
opponent, averaged over the opponents.

Over several devices (all of this process's, or all of several processes' after
``jax.distributed.initialize``) the match axis is sharded on a 1-D mesh ``"matches"``: the batch
is padded with copies of its last match to a multiple of the device count, each device plays
its slice, and the fitness comes back replicated on every device. A match's result does not
depend on the device that plays it, so the EA's history is the same on one device or many.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from feaso_jax.config import EvaluationConfig
from feaso_jax.engine import rollout
from feaso_jax.engine.model import Engine
from feaso_jax.stats import FitnessParams, fitness, pfem_aggregate
from feaso_jax.teams import get_team
from feaso_jax.teams.base import Team, mixture
from feaso_jax.teams.home import HOME, SEED


@dataclasses.dataclass(frozen=True, eq=False)
class Evaluator:
    """What scores a candidate: the engine, the opponents, p, match length and fitness settings.

    Hashed by identity (it is a static argument of the jitted EA step)."""

    engine: Engine
    opponent_names: tuple[str, ...]
    opponents_team: Team  # the Mixture of those opponents, built once (it keys compiled kernels)
    replicas: int
    seconds: float
    fitness_params: FitnessParams
    seed: int
    batch_size: int = 0
    mesh: Mesh | None = None  # the devices the matches are sharded over (None: one device)

    @property
    def matches_per_candidate(self) -> int:
        return len(self.opponent_names) * self.replicas

    @property
    def devices(self) -> int:
        return 1 if self.mesh is None else self.mesh.size


def match_mesh(devices=None) -> Mesh | None:
    """A 1-D mesh ``"matches"`` over ``devices`` (default: every device of every process), or
    None for a single device."""
    devices = jax.devices() if devices is None else list(devices)
    return Mesh(np.array(devices), ("matches",)) if len(devices) > 1 else None


def make_evaluator(engine: Engine, cfg: EvaluationConfig, seed: int, mesh: Mesh | None = None) -> Evaluator:
    return Evaluator(
        engine=engine,
        opponent_names=tuple(cfg.opponents),
        opponents_team=mixture([get_team(n) for n in cfg.opponents]),
        replicas=cfg.replicas,
        seconds=cfg.match_seconds,
        fitness_params=FitnessParams(cfg.penalty_fraction),
        seed=seed,
        batch_size=cfg.batch_size,
        mesh=mesh,
    )


def _constrain(ev: Evaluator, tree, spec):
    if ev.mesh is None:
        return tree
    return jax.lax.with_sharding_constraint(tree, NamedSharding(ev.mesh, spec))


def replicated(ev: Evaluator, tree):
    """``tree`` as a full copy on every device of the evaluator's mesh (an EA state after a
    step: every process holds all of it)."""
    return _constrain(ev, tree, PartitionSpec())


def evaluate(ev: Evaluator, strategies, generation, slots):
    """Score ``strategies`` (n, 9) evaluated in ``generation`` at batch positions ``slots`` (n,).

    Returns (fitness (n,), per-match fitness (n, opponents, replicas), goals against (n,
    opponents, replicas)). Traceable: it is called inside the jitted EA steps.
    """
    n, n_opp, p = strategies.shape[0], len(ev.opponent_names), ev.replicas
    cand, opp, rep = jnp.meshgrid(jnp.arange(n), jnp.arange(n_opp), jnp.arange(p), indexing="ij")
    keys = rollout.match_keys(ev.seed, generation, slots[cand], rep, opp).reshape(-1, 2)
    home_params = strategies[cand.reshape(-1)]
    away_params = opp.reshape(-1).astype(jnp.int32)
    total = n * n_opp * p
    # device calls of `chunk` matches (batch_size, all by default), a multiple of the device
    # count; the last is padded with copies of the last match, whose results are dropped
    chunk = min(ev.batch_size or total, total)
    chunk += -chunk % ev.devices
    n_chunks = -(-total // chunk)
    idx = jnp.minimum(jnp.arange(n_chunks * chunk), total - 1).reshape(n_chunks, chunk)

    def play(i):
        hp, ap, k = _constrain(ev, (home_params[i], away_params[i], keys[i]), PartitionSpec("matches"))
        return rollout.play_matches(ev.engine, HOME, ev.opponents_team, hp, ap, k, ev.seconds)

    stats = play(idx[0]) if n_chunks == 1 else jax.lax.map(play, idx)
    stats = jax.tree.map(lambda a: a.reshape(-1, *a.shape[(1 if n_chunks == 1 else 2):])[:total], stats)
    stats = replicated(ev, stats)  # every device (and process) gets every result
    f = fitness(stats, ev.fitness_params).reshape(n, n_opp, p)
    against = stats.goals[:, 1].reshape(n, n_opp, p)
    return jnp.mean(pfem_aggregate(f, axis=-1), axis=-1), f, against


def evaluate_with_seed(ev: Evaluator, strategies):
    """Generation 0: X_seed (KKBase) in slot 0, as every optimizer's reference line, and
    ``strategies`` in slots 1..n, in one batch. Returns (seed fitness, fitness (n,), per-match
    fitness (n, opponents, replicas))."""
    cands = jnp.concatenate([SEED[None], strategies])
    f, fr, _ = evaluate(ev, cands, 0, jnp.arange(cands.shape[0]))
    return f[0], f[1:], fr[1:]
