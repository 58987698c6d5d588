"""Fitness landscapes: 2-D slices of the nine-distance strategy space, every point scored by the
same fresh matches in one batched rollout (``notebooks/fitness_landscape.ipynb``).

A slice moves two genes over a grid and holds the other seven at a base strategy (KKBase by
default). Every grid point plays the same ``replicas`` matches against the opponent, keys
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
from feaso_jax.engine.stats import FitnessParams, pfem_aggregate
from feaso_jax.studies.benchmark import per_match
from feaso_jax.teams import get_team
from feaso_jax.teams.home import HOME, KKBASE, LOWER, STRATEGY_NAMES, UPPER

LANDSCAPE_STREAM = 0x1A4D
"""First index of every landscape match key (the EA's first index is a generation number, the
benchmark's is 0xBE4C)."""


def gene(name: str) -> int:
    if name not in STRATEGY_NAMES:
        raise ValueError(f"unknown gene {name!r} (choose from {', '.join(STRATEGY_NAMES)})")
    return STRATEGY_NAMES.index(name)


def slice_grid(x_gene: str, y_gene: str, n: int, base=KKBASE):
    """``n`` x ``n`` strategies: ``x_gene`` and ``y_gene`` each over their bounds in ``n`` steps,
    the other genes at ``base``. Returns (strategies (n * n, 9), x values (n,), y values (n,)),
    row-major with y the slow axis (row i of a heatmap is y[i])."""
    i, j = gene(x_gene), gene(y_gene)
    if i == j:
        raise ValueError(f"a slice needs two different genes, got {x_gene} twice")
    xs = np.linspace(float(LOWER[i]), float(UPPER[i]), n)
    ys = np.linspace(float(LOWER[j]), float(UPPER[j]), n)
    grid = np.tile(np.asarray(base, np.float32), (n * n, 1))
    grid[:, i] = np.tile(xs, n)
    grid[:, j] = np.repeat(ys, n)
    return grid, xs, ys


def score(engine, strategies, opponent: str, replicas: int, seconds: float, seed: int = 0,
          batch_size: int = 0, penalty_fraction: float = 0.5, on_batch=None) -> dict[str, np.ndarray]:
    """Each strategy (n, 9) on the same ``replicas`` matches against ``opponent``, all n x
    replicas in one batched rollout (device calls of ``batch_size``). Returns per-match measures
    (``benchmark.per_match``) shaped (n, replicas), plus "pfem" (n,): PFEM's aggregate."""
    strategies = jnp.asarray(strategies)
    n = strategies.shape[0]
    keys = rollout.match_keys(seed, LANDSCAPE_STREAM, jnp.arange(replicas))
    stats, _, _ = rollout.play_in_batches(
        engine, HOME, get_team(opponent), jnp.repeat(strategies, replicas, axis=0), (),
        jnp.tile(keys, (n, 1)), seconds, batch_size, on_batch,
    )
    out = {k: v.reshape(n, replicas) for k, v in per_match(stats, FitnessParams(penalty_fraction)).items()}
    out["pfem"] = np.asarray(pfem_aggregate(out["fitness"], axis=-1))
    return out
