"""A candidate's fitness estimate from every match it has played, pooled (noise-aware
selection, beside the paper's PFEM of Table 4).

The fitness of one match has a standard deviation near 1 while good and bad defences differ by
a tenth of that, so a single estimate from p = 3 replicas ranks candidates mostly by luck. With
``ea.reevaluate`` the GA's survivors play again every generation and their estimates pool all
their matches: a lucky first draw regresses towards the candidate's true mean instead of
surviving forever.

An estimate keeps, per candidate and opponent, the count, sum and sum of squares of its
matches' fitness, so merging two is an addition and the PFEM aggregate over the pooled matches
(mean - variance, Table 4, the variance over n matches dividing by n) is exact.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Estimates:
    count: jax.Array  # (n, opponents) matches played
    total: jax.Array  # (n, opponents) sum of their fitness
    total_sq: jax.Array  # (n, opponents) sum of squared fitness

    @staticmethod
    def of(match_fitness) -> "Estimates":
        """From per-match fitness (n, opponents, replicas)."""
        f = jnp.asarray(match_fitness, jnp.float32)
        return Estimates(jnp.full(f.shape[:2], f.shape[2], jnp.float32), f.sum(-1), (f * f).sum(-1))

    def merge(self, other: "Estimates") -> "Estimates":
        """The same candidates' estimates over both sets of matches."""
        return Estimates(
            self.count + other.count, self.total + other.total, self.total_sq + other.total_sq
        )

    def take(self, idx) -> "Estimates":
        return jax.tree.map(lambda a: a[idx], self)

    def concat(self, other: "Estimates") -> "Estimates":
        return jax.tree.map(lambda a, b: jnp.concatenate([a, b]), self, other)

    def _per_opponent(self):
        mean = self.total / self.count
        return mean, jnp.maximum(self.total_sq / self.count - mean * mean, 0.0)

    def mean(self):
        """(n,) mean fitness per match, averaged over the opponents."""
        return jnp.mean(self._per_opponent()[0], axis=-1)

    def stderr(self):
        """(n,) standard error of ``mean`` (the sample variance over each opponent's matches)."""
        _, var = self._per_opponent()
        sample_var = var * self.count / jnp.maximum(self.count - 1, 1)
        return jnp.sqrt(jnp.sum(sample_var / self.count, axis=-1)) / self.count.shape[-1]

    def score(
        self, aggregate: str, named: int = 0, tail_fraction: float = 0.25, tail_weight: float = 0.5
    ):
        """(n,) what selection ranks: "pfem", the mean over opponents of mean - variance over the
        pooled matches (Table 4: with p matches of one generation, exactly PFEM); "mean"; or
        "tail" (``aggregate_means``)."""
        mean, var = self._per_opponent()
        if aggregate == "pfem":
            return jnp.mean(mean - var, axis=-1)
        return aggregate_means(mean, aggregate, named, tail_fraction, tail_weight)


def aggregate_means(
    mean, aggregate: str, named: int = 0, tail_fraction: float = 0.25, tail_weight: float = 0.5
):
    """(n,) a score from each candidate's mean fitness per opponent column (n, columns): "tail",
    the risk-aware aggregate, (1 - tail_weight) x the mean over the columns + tail_weight x the
    mean of the worst ``tail_fraction`` of the first ``named`` columns (the named opponents, whose
    identity is the same every generation; a column of fresh styles pools a new style each
    generation, so its pooled mean says nothing of a worst case); "mean", the mean. Under
    ``evaluation.tail_reference = "seed"``
    the named columns arrive counted from X_seed's fitness (``evaluation.pfem.match_fitness``), so
    the worst are where a candidate gains least over KKBase."""
    if aggregate != "tail":
        return jnp.mean(mean, axis=-1)
    worst = max(1, math.ceil(tail_fraction * named))
    tail = jnp.mean(jnp.sort(mean[:, :named], axis=-1)[:, :worst], axis=-1)
    return (1.0 - tail_weight) * jnp.mean(mean, axis=-1) + tail_weight * tail


def aggregate_of(ev) -> tuple:
    """``Estimates.score``'s arguments for the evaluation config ``ev`` (``evaluation.aggregate``
    and its tail settings, the named opponents being ``evaluation.opponents``)."""
    return ev.aggregate, len(ev.opponents), ev.tail_fraction, ev.tail_weight
