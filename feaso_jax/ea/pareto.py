"""Multi-objective selection as small pure functions (Deb et al. 2002, NSGA-II;
docs/multi-objective.md).

Every objective is maximised (a defence's goals against enter negated), as the single-objective
optimizers maximise Eq. 4's fitness. Points are rows of ``F`` (n, k), one column per objective.

- ``dominates(a, b)``: ``a`` is at least as good as ``b`` in every objective and better in one.
- ``ranks(F)``: the non-domination rank of each point: 0 for the points no other dominates (the
  first front), 1 for those only the first front dominates, and so on.
- ``crowding(F, rank)``: each point's crowding distance within its own front: the sum over the
  objectives of the gap between its two neighbours, divided by the front's range; the extremes
  of a front get infinity, so a front keeps its ends.
- ``order(F)``: the points best first, by rank and then by crowding (NSGA-II's crowded
  comparison): its first n are NSGA-II's survivors.
- ``hypervolume(F, reference)``: the volume of the objective space that the points dominate and
  that dominates ``reference`` (exact, on the host: a front of tens of points).

The JAX functions are jittable and work on any ``n``; a NaN objective counts as the worst value.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def _finite(F):
    F = jnp.asarray(F, jnp.float32)
    return jnp.where(jnp.isnan(F), -jnp.inf, F)


def dominates(a, b):
    """Whether ``a`` (..., k) dominates ``b`` (..., k): no worse in every objective, better in
    one."""
    return jnp.all(a >= b, axis=-1) & jnp.any(a > b, axis=-1)


def ranks(F):
    """(n,) int: the non-domination rank of each row of ``F`` (n, k), 0 for the first front.

    The fronts are peeled one at a time: a point joins the front of the current round when no
    point still unranked dominates it."""
    F = _finite(F)
    n = F.shape[0]
    beats = dominates(F[:, None, :], F[None, :, :])  # beats[i, j]: i dominates j

    def peel(carry):
        rank, done, r = carry
        dominated = jnp.any(beats & ~done[:, None], axis=0)
        front = ~done & ~dominated
        return jnp.where(front, r, rank), done | front, r + 1

    rank, _, _ = jax.lax.while_loop(
        lambda c: ~jnp.all(c[1]), peel, (jnp.zeros(n, jnp.int32), jnp.zeros(n, bool), jnp.int32(0))
    )
    return rank


def crowding(F, rank):
    """(n,) each point's crowding distance within its front (``rank``): for each objective, the
    points of a front sorted by it, each scores the gap between its neighbours over the front's
    range; a front's first and last point in any objective score infinity, as does a front whose
    range in it is zero (every point of it alike)."""
    F = _finite(F)
    n, k = F.shape
    total = jnp.zeros(n, jnp.float32)
    for m in range(k):
        v = F[:, m]
        idx = jnp.lexsort((v, rank))  # by front, then by the objective
        sv, sr = v[idx], rank[idx]
        first = jnp.concatenate([jnp.array([True]), sr[1:] != sr[:-1]])
        last = jnp.concatenate([sr[1:] != sr[:-1], jnp.array([True])])
        lo = jax.ops.segment_min(jnp.where(jnp.isfinite(v), v, jnp.inf), rank, num_segments=n)[sr]
        hi = jax.ops.segment_max(jnp.where(jnp.isfinite(v), v, -jnp.inf), rank, num_segments=n)[sr]
        span = hi - lo
        padded = jnp.concatenate([sv[:1], sv, sv[-1:]])
        gap = padded[2:] - padded[:-2]  # row j: sv[j + 1] - sv[j - 1]
        inner = jnp.where(span > 0, gap / jnp.where(span > 0, span, 1.0), jnp.inf)
        d = jnp.where(first | last | ~(span > 0) | ~jnp.isfinite(inner), jnp.inf, inner)
        total = total.at[idx].add(d)
    return total


def order(F):
    """(n,) the rows of ``F`` best first: by non-domination rank, then by crowding distance
    (larger first), then by index. ``order(F)[:m]`` are NSGA-II's m survivors."""
    rank = ranks(F)
    crowd = crowding(F, rank)
    return jnp.lexsort((jnp.arange(F.shape[0]), -crowd, rank))


def tournament(key, rank, crowd, n: int):
    """``n`` indices chosen by binary tournaments: of two points drawn at random, the one of lower
    rank, at equal rank the one of larger crowding distance (the first drawn at a tie)."""
    a, b = jax.random.randint(key, (2, n), 0, rank.shape[0])
    a_wins = (rank[a] < rank[b]) | ((rank[a] == rank[b]) & (crowd[a] >= crowd[b]))
    return jnp.where(a_wins, a, b)


def hypervolume(F, reference) -> float:
    """The hypervolume of the points ``F`` (n, k), maximised, over ``reference`` (k,): the volume of
    the region between the reference and the points that dominate it (points that do not
    dominate the reference add nothing). Exact, by slicing along the last objective
    (``O(n^k)``: fine for a raced front)."""
    F = np.asarray(F, np.float64).reshape(-1, np.asarray(reference).size)
    q = F - np.asarray(reference, np.float64)[None, :]
    q = q[np.all(q > 0, axis=1)]
    return float(_union_volume(q)) if len(q) else 0.0


def _union_volume(q: np.ndarray) -> float:
    """The volume of the union of the boxes [0, q_i] (n, k), q > 0."""
    if q.shape[1] == 1:
        return float(q.max())
    q = q[np.argsort(-q[:, -1], kind="stable")]
    volume = 0.0
    for i in range(len(q)):
        below = q[i + 1, -1] if i + 1 < len(q) else 0.0
        if q[i, -1] > below:
            volume += (q[i, -1] - below) * _union_volume(q[: i + 1, :-1])
    return volume


def front_mask(F) -> np.ndarray:
    """(n,) bool on the host: the rows of ``F`` no other row dominates (the first front)."""
    F = np.nan_to_num(np.asarray(F, np.float64), nan=-np.inf)
    beats = np.all(F[:, None] >= F[None], axis=-1) & np.any(F[:, None] > F[None], axis=-1)
    return ~beats.any(axis=0)
