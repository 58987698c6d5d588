"""Scouting's fit (docs/scouting.md): the style of the attack-style space whose simulated matches
measure like a team's logs, by simulation-based fitting against ``homes`` (KKBase by default: the
defence a team's logs were recorded against, as near as we know it). A style's distance to the
logs is the mean over the measures of the squared gap between its mean and the logs' mean, each
in units of the logs' spread per match (``scales``). With logs of the team against several
defences, a style's measures against each stand side by side (K per defence): the fit must then
reproduce how the team reacts to a change of defence, not only how it plays against one.

1. A reference table (``reference_table``): a Sobol sample of the style box, a few matches
   each, and a quadratic response surface of every measure over the box (``surrogate``). It
   knows no log, so one table serves every team scouted with the same settings. The surface's
   nearest style to the logs is the start: it finds the right region of a 13-dimensional box,
   not the last fraction of a spread (its error is about half a spread).
2. A noisy trust-region Gauss-Newton search from there: each iteration plays a Sobol design of
   styles around the centre on common keys, fits every measure's mean and gradient at the
   centre by least squares over the design (the regression averages the matches' noise over
   all the design's points), and steps to the bounded least-squares solution of the linearised
   gaps (``scipy.optimize.lsq_linear``) within the radius. A centre worse than the best so far
   is left for the best, whose estimates are then pooled (one lucky estimate does not stand for
   ever), and the radius shrinks. With ``starts`` > 1, as many searches run side by side from
   the surface's best few starts, every iteration's designs in one batch of matches: a noisy
   search can settle in a poorer fit than the one next to it.
3. The best few centres of each search by their estimates are re-measured on fresh matches,
   and the best of those is the fit (the winner's curse: the least distance of a noisy search is
   biased).
"""

from __future__ import annotations

import dataclasses
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.logs import play_style
from feaso_jax.teams import home_side
from feaso_jax.teams.styles import SPACE, STYLES

SCOUT_STREAM = 0x5C07_0000
"""First index of the scouting matches' keys (seed, SCOUT_STREAM + stage, generation, i)."""


@dataclasses.dataclass(frozen=True)
class FitSettings:
    """The fit's budget: the reference table's styles and matches per style; the local search's
    iterations, design points per iteration and matches per point, and its first trust radius (a
    fraction of every style range); the matches' length (s); the fresh matches of the check and
    of each dimension's probe; and the local searches
    run side by side, each from another of the response surface's best starts (a noisy search
    can settle in a poorer fit than the one next to it: the fit is the best of them). ``homes``:
    the defences the logs were played against, each a home side of ``teams.home_side`` ("base"
    for KKBase, or a strategy file's path); every style plays each of them."""

    table: int = 1024
    table_matches: int = 4
    iterations: int = 12
    design: int = 32
    matches: int = 8
    radius: float = 0.3
    seconds: float = 120.0
    check_matches: int = 64
    probe_matches: int = 16
    homes: tuple[str, ...] = ("base",)
    starts: int = 1


def simulate(
    engine,
    styles,
    matches: int,
    seconds: float,
    seed: int,
    stage: int,
    generation: int,
    homes: tuple[str, ...] = ("base",),
):
    """(styles, matches, K x len(homes)) the measures of every style (S, 13) in ``matches``
    matches of ``seconds`` against each of ``homes``, side by side in their order; every style
    plays the same keys against each, in device calls of at most ``DEVICE_CALL`` matches."""
    styles = jnp.asarray(styles, jnp.float32)
    per_call = _styles_per_call(matches)
    i = np.tile(np.arange(matches), min(per_call, styles.shape[0]))
    keys = rollout.match_keys(seed, SCOUT_STREAM + stage, generation, i)
    out = []
    for first in range(0, styles.shape[0], per_call):
        chunk = styles[first : first + per_call]
        n = chunk.shape[0] * matches
        each = []
        for home in homes:
            h, hp = home_side(home, keys[:n])
            _, frames = rollout.play_matches(
                engine,
                h,
                STYLES,
                hp,
                jnp.repeat(chunk, matches, axis=0),
                keys[:n],
                seconds,
                record=True,
            )
            m = play_style.measure_matches(frames, engine.decision_dt, side=1)
            each.append(np.asarray(m, np.float64).reshape(chunk.shape[0], matches, -1))
        out.append(np.concatenate(each, axis=-1))
    return np.concatenate(out)


def distance(sim, target, scale):
    """(S,) each style's mean over the measures of ((its mean - the logs' mean) / the logs'
    spread)^2 (``sim`` (S, matches, K)); measures the logs do not give are left out, and one the
    style's matches never give counts as 4 (two spreads away)."""
    return _distance(np.nanmean(sim, axis=1), target, scale)


def _distance(mean, target, scale):
    ok = np.isfinite(target) & (scale > 0)
    z = (mean[..., ok] - target[ok]) / scale[ok]
    return np.nanmean(np.where(np.isnan(z), 2.0, z) ** 2, axis=-1)


def _unit(z):
    lo, hi = np.asarray(SPACE.lo), np.asarray(SPACE.hi)
    return (lo + np.clip(z, 0.0, 1.0) * (hi - lo)).astype(np.float32)


DEVICE_CALL = {"cpu": 512}
"""Matches per device call on a backend (their recorded frames bound the memory on a CPU; a GPU's
call costs about the same for a few hundred matches and for 8 192, the default for any other
backend)."""


def _styles_per_call(matches: int) -> int:
    """Styles of ``matches`` matches each that one device call plays (``DEVICE_CALL``)."""
    return max(1, DEVICE_CALL.get(jax.default_backend(), 8192) // matches)


def reference_table(engine, fs: FitSettings = FitSettings(), seed: int = 0, on_chunk=None) -> dict:
    """The reference table: ``fs.table`` styles spread over the box (a scrambled Sobol sequence,
    ``scipy.stats.qmc``), each measured in ``fs.table_matches`` matches against ``fs.homes``.
    Returns {"z": (N, 13) the styles scaled to [0, 1], "measures": (N, m, K)}. It depends on
    no log: one table serves every team scouted with the same settings. ``on_chunk(styles done)``
    follows its progress."""
    from scipy.stats import qmc

    z = qmc.Sobol(SPACE.dim, scramble=True, seed=seed).random(fs.table)
    chunks, chunk = [], _styles_per_call(fs.table_matches)
    for i in range(0, fs.table, chunk):
        chunks.append(
            simulate(
                engine, _unit(z[i : i + chunk]), fs.table_matches, fs.seconds, seed, 4, i, fs.homes
            )
        )
        if on_chunk is not None:
            on_chunk(min(i + chunk, fs.table))
    return {"z": z, "measures": np.concatenate(chunks)}


def _quadratic(z):
    """Features of a quadratic response surface in the scaled box: 1, z_i, z_i z_j (i <= j)."""
    i, j = np.triu_indices(z.shape[-1])
    return np.concatenate([np.ones((*z.shape[:-1], 1)), z, z[..., i] * z[..., j]], axis=-1)


RIDGE = 1e-2
"""Ridge penalty of the reference table's response surface (its features are O(1) in the box)."""


def surrogate(table: dict) -> np.ndarray:
    """(F, K) a quadratic response surface of every measure's mean over the table's styles, fitted
    by ridge least squares, per measure on the styles whose matches give it."""
    mean = _nanmean(table["measures"], 1)
    f = _quadratic(table["z"])
    coef = np.zeros((f.shape[1], mean.shape[1]))
    for k in range(mean.shape[1]):
        ok = np.isfinite(mean[:, k])
        a = f[ok]
        coef[:, k] = np.linalg.solve(a.T @ a + RIDGE * np.eye(f.shape[1]), a.T @ mean[ok, k])
    return coef


def _nanmean(a, axis):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a measure no match gives: all-NaN means
        return np.nanmean(a, axis)


def scales(measures: np.ndarray, table: dict) -> np.ndarray:
    """(K,) the units the distance is taken in: the logs' spread per match of every measure, but at
    least a quarter of the table's pooled spread within a style (a measure the logs show as
    constant, a team that never scores, would otherwise weigh without bound)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        logs = (
            np.nanstd(measures, 0, ddof=1)
            if len(measures) > 1
            else np.full(measures.shape[1], np.nan)
        )
        pooled = np.sqrt(np.nanmean(np.nanvar(table["measures"], 1, ddof=1), 0))
    floor = np.where(np.isfinite(pooled) & (pooled > 0), 0.25 * pooled, 1e-3)
    return np.where(np.isfinite(logs), np.maximum(logs, floor), floor)


def _surrogate_starts(coef, target, scale, seed: int, k: int = 1) -> np.ndarray:
    """(k, 13) the scaled styles that the response surface puts nearest the logs: the best of
    20 000 random points, polished by bounded L-BFGS-B from the best max(8, k), best first."""
    from scipy.optimize import minimize

    def d(z):
        return _distance(_quadratic(z) @ coef, target, scale)

    z = np.random.default_rng(seed).random((20_000, SPACE.dim))
    starts = z[np.argsort(d(z))[: max(8, k)]]
    polished = [
        minimize(
            lambda v: float(d(v[None])[0]), s, bounds=[(0.0, 1.0)] * SPACE.dim, method="L-BFGS-B"
        )
        for s in starts
    ]
    return np.stack([r.x for r in sorted(polished, key=lambda r: r.fun)[:k]])


def _local_model(design, mean, centre):
    """(a (K,), J (K, 13)): each measure's mean at ``centre`` and its gradient, by least squares
    over the design's points on the measures they give."""
    a, jac = np.zeros(mean.shape[1]), np.zeros((mean.shape[1], design.shape[1]))
    x = np.concatenate([np.ones((len(design), 1)), design - centre], axis=1)
    for k in range(mean.shape[1]):
        ok = np.isfinite(mean[:, k])
        if ok.sum() > x.shape[1] // 2:
            sol = np.linalg.lstsq(x[ok], mean[ok, k], rcond=None)[0]
            a[k], jac[k] = sol[0], sol[1:]
        else:
            a[k] = np.nanmean(mean[:, k]) if ok.any() else np.nan
    return a, jac


SHRINK, MIN_RADIUS = 0.7, 0.02
"""The local search's trust radius shrinks by this factor after a worse centre, to at least this."""
FINALISTS = 4
"""Centres of each local search re-measured on fresh matches at the end of the fit."""


@dataclasses.dataclass
class _Search:
    """One noisy trust-region search (module doc, step 2): its centre and radius, its best centre
    so far as (distance, centre, estimates pooled), whether it went back to that best, and each
    iteration's (iteration, distance, radius) and (distance, centre)."""

    centre: np.ndarray
    radius: float
    best: tuple | None = None
    back: bool = False
    history: list = dataclasses.field(default_factory=list)
    centres: list = dataclasses.field(default_factory=list)

    def design(self, points: int, seed: int) -> np.ndarray:
        """The centre and ``points`` - 1 Sobol points of the box around it within the radius."""
        from scipy.stats import qmc

        with warnings.catch_warnings():
            # Sobol's balance wants 2^k points; the centre is one more
            warnings.simplefilter("ignore", UserWarning)
            u = qmc.Sobol(SPACE.dim, scramble=True, seed=seed).random(points - 1)
        return np.clip(
            np.concatenate([self.centre[None], self.centre + self.radius * (2 * u - 1)]), 0.0, 1.0
        )

    def step(self, it: int, design, mean, target, scale) -> float:
        """Take iteration ``it``'s measured ``design`` (its means per style): the centre's distance
        by the local model, then back to the best centre if it got worse, else a bounded
        Gauss-Newton step (``scipy.optimize.lsq_linear``). Returns that distance."""
        from scipy.optimize import lsq_linear

        a, jac = _local_model(design, mean, self.centre)
        d = float(_distance(a, target, scale))
        self.history.append((it, d, self.radius))
        self.centres.append((d, self.centre.copy()))
        if self.back:  # the best centre again: its estimates pooled, and a step from it
            b = self.best
            self.best, self.back = ((b[0] * b[2] + d) / (b[2] + 1), b[1], b[2] + 1), False
        elif self.best is not None and d > self.best[0]:  # worse: back, and a smaller region
            self.centre, self.back = self.best[1], True
            self.radius = max(self.radius * SHRINK, MIN_RADIUS)
            return d
        else:
            self.best = (d, self.centre.copy(), 1)
        ok = np.isfinite(target) & np.isfinite(a) & (scale > 0)
        w = 1.0 / scale[ok]
        step = lsq_linear(
            jac[ok] * w[:, None],
            (target[ok] - a[ok]) * w,
            bounds=(
                np.maximum(-self.radius, -self.centre),
                np.minimum(self.radius, 1.0 - self.centre),
            ),
        )
        self.centre = self.centre + step.x
        return d


def fit(
    engine,
    measures: np.ndarray,
    fs: FitSettings = FitSettings(),
    seed: int = 0,
    table: dict | None = None,
    on_iteration=None,
) -> dict:
    """The style that plays like the logs' ``measures`` (n, K) (module doc), by ``fs.starts``
    local searches side by side, every iteration's designs in one batch of matches on the same
    keys. ``table``: a ``reference_table`` of the same settings, else one is simulated. Returns
    {"style" (13,), "distance" (its distance on fresh matches), "search" (the search it came
    from), "start" (that search's start, the response surface's style), "starts" (every
    search's), "history": [(iteration, distance at the centre, trust radius)] of that search,
    "target" and "scale" (K,)}; ``on_iteration(iteration, the least distance)`` follows it."""
    table = reference_table(engine, fs, seed) if table is None else table
    target, scale = _nanmean(measures, 0), scales(measures, table)
    starts = _surrogate_starts(surrogate(table), target, scale, seed, fs.starts)
    searches = [_Search(z.copy(), fs.radius) for z in starts]
    for it in range(fs.iterations):
        # search 0's design seed is the single search's, so that one start fits as it always did
        designs = [
            s.design(
                fs.design, seed * 1000 + it if j == 0 else np.random.default_rng([j, seed, it])
            )
            for j, s in enumerate(searches)
        ]
        mean = _nanmean(
            simulate(
                engine,
                _unit(np.concatenate(designs)),
                fs.matches,
                fs.seconds,
                seed,
                0,
                it,
                fs.homes,
            ),
            1,
        )
        d = [
            s.step(it, x, mean[j * fs.design : (j + 1) * fs.design], target, scale)
            for j, (s, x) in enumerate(zip(searches, designs))
        ]
        if on_iteration is not None:
            on_iteration(it, min(d))
    # the winner's curse: each search's best few centres by their noisy estimates, re-measured on
    # fresh matches
    finalists = [
        (j, c)
        for j, s in enumerate(searches)
        for _, c in sorted(s.centres, key=lambda t: t[0])[:FINALISTS]
    ]
    fresh = distance(
        simulate(
            engine,
            _unit(np.stack([c for _, c in finalists])),
            fs.check_matches,
            fs.seconds,
            seed,
            1,
            0,
            fs.homes,
        ),
        target,
        scale,
    )
    best = int(np.argmin(fresh))
    search = finalists[best][0]
    return {
        "style": _unit(finalists[best][1]),
        "distance": float(fresh[best]),
        "search": search,
        "start": _unit(starts[search]),
        "starts": _unit(starts),
        "history": searches[search].history,
        "target": target,
        "scale": scale,
    }
