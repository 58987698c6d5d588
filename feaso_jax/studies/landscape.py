"""Fitness landscapes: 2-D slices of a home team's strategy space (the nine distances of the
FEASO team by default), every point scored by the
same fresh matches in one batched rollout (``notebooks/fitness_landscape.ipynb``).

A slice moves two genes over a grid and holds the others at a base strategy (the team's seed,
KKBase, by default). Every grid point plays the same ``replicas`` matches against the opponent, keys
``match_keys(seed, LANDSCAPE_STREAM, replica)`` (common random numbers: differences between
neighbouring points are not drowned by different kick-offs), a stream the EA and the benchmark
never use. Per point: the mean fitness per match, PFEM's aggregate (what the EA sees with p =
replicas), goals against, possession, and the spread over replicas, the noise an EA faces
there.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.engine.measures import per_match
from feaso_jax.engine.policy import Team
from feaso_jax.engine.stats import FitnessParams, pfem_aggregate
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.teams import get_team
from feaso_jax.teams.home import HOME

LANDSCAPE_STREAM = 0x1A4D
"""First index of every landscape match key (the EA's first index is a generation number, the
benchmark's is 0xBE4C)."""


def gene(name: str, team: Team = HOME) -> int:
    names = team.space.names
    if name not in names:
        raise ValueError(f"unknown gene {name!r} (choose from {', '.join(names)})")
    return names.index(name)


def slice_grid(x_gene: str, y_gene: str, n: int, base=None, team: Team = HOME):
    """``n`` x ``n`` strategies of ``team``: ``x_gene`` and ``y_gene`` each over their bounds in
    ``n`` steps, the other genes at ``base`` (default the team's seed). Returns (strategies
    (n * n, d), x values (n,), y values (n,)), row-major with y the slow axis (row i of a
    heatmap is y[i])."""
    space = team.space
    i, j = gene(x_gene, team), gene(y_gene, team)
    if i == j:
        raise ValueError(f"a slice needs two different genes, got {x_gene} twice")
    xs = np.linspace(space.lower[i], space.upper[i], n)
    ys = np.linspace(space.lower[j], space.upper[j], n)
    grid = np.tile(np.asarray(space.x_seed if base is None else base, np.float32), (n * n, 1))
    grid[:, i] = np.tile(xs, n)
    grid[:, j] = np.repeat(ys, n)
    return grid, xs, ys


def score(
    engine,
    strategies,
    opponent: str,
    replicas: int,
    seconds: float,
    seed: int = 0,
    batch_size: int = 0,
    penalty_fraction: float = 0.5,
    on_batch=None,
    team: Team = HOME,
) -> dict[str, np.ndarray]:
    """Each strategy (n, d) of ``team`` on the same ``replicas`` matches against ``opponent``,
    all n x replicas in one batched rollout (device calls of ``batch_size``). Returns per-match
    measures (``engine.measures.per_match``) shaped (n, replicas), plus "pfem" (n,): PFEM's
    aggregate."""
    strategies = jnp.asarray(strategies)
    n = strategies.shape[0]
    keys = rollout.match_keys(seed, LANDSCAPE_STREAM, jnp.arange(replicas))
    stats, _, _ = play_batches(
        engine,
        team,
        get_team(opponent),
        jnp.repeat(strategies, replicas, axis=0),
        (),
        jnp.tile(keys, (n, 1)),
        seconds,
        batch_size,
        on_batch=on_batch,
    )
    out = {
        k: v.reshape(n, replicas)
        for k, v in per_match(stats, FitnessParams(penalty_fraction)).items()
    }
    out["pfem"] = np.asarray(pfem_aggregate(out["fitness"], axis=-1))
    return out
