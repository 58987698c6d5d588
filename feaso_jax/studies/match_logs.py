"""Matches written as SimSpark monitor logs in bulk (``feaso match --logs DIR``): a team of any
origin, a file team or a style included, recorded by the hundred for ``feaso score`` and for
whoever studies its play from its logs.

The matches are played with their frames recorded, in device calls of ``CHUNK`` (whole SIMD
vectors, ``batching.LANES``), so match i is the match ``feaso match --seed K`` plays as its i-th
and ``feaso replay --seed K --match i`` writes alone. Match i is ``match-<i>.log.gz`` (gzip, the
format ``feaso replay`` writes and RoboViz plays: docs/formats.md §1). The logs are written into
a temporary directory renamed into place at the end, so a log directory is complete or absent.
"""

from __future__ import annotations

import jax
import numpy as np

from feaso_jax import files
from feaso_jax.engine import rollout
from feaso_jax.evaluation import batching
from feaso_jax.logs import simspark_writer

CHUNK = 4 * batching.LANES
"""Matches per recorded call: their frames (a few MB per 300 s match) stay small on the host."""


def log_name(i: int, total: int) -> str:
    return f"match-{i:0{max(len(str(total - 1)), 3)}d}.log.gz"


def record(
    engine, home, away, home_params, away_params, keys, seconds: float, out, names, on_batch=None
):
    """Play ``len(keys)`` matches (per-match parameters of each side, or ``()``) with their frames
    and write each as ``out/match-<i>.log.gz`` (``out``: a new or empty directory), the teams
    named ``names``. Returns their ``MatchStats`` on the host; ``on_batch(done, total)`` after
    each call."""
    total = int(keys.shape[0])
    inputs = jax.tree.map(np.asarray, (home_params, away_params, keys))
    parts = []
    with files.atomic_directory(out) as tmp:
        for start in range(0, total, CHUNK):
            # the last call padded with copies
            idx = np.minimum(np.arange(start, start + CHUNK), total - 1)
            hp, ap, k = jax.tree.map(lambda a: a[idx], inputs)
            stats, frames = jax.device_get(
                rollout.play_matches(engine, home, away, hp, ap, k, seconds, record=True)
            )
            n = min(CHUNK, total - start)
            for j in range(n):
                simspark_writer.write(
                    tmp / log_name(start + j, total), jax.tree.map(lambda a: a[j], frames), names
                )
            parts.append(jax.tree.map(lambda a: a[:n], stats))
            if on_batch is not None:
                on_batch(start + n, total)
    return jax.tree.map(lambda *a: np.concatenate(a), *parts)
