"""Scouting: from a team's match logs to a style of the attack-style space that plays like it
(docs/scouting.md).

1. ``log_measures``: every usable log of the team is reduced to the play-style measures of
   ``logs.play_style`` (positions only: a log has no kicks). A log that cannot be used (not a
   log, no play, too short, the side missing) is named with its reason and skipped.
2. ``fit``: simulation-based fitting, against ``home`` (KKBase by default: the defence a
   team's logs were recorded against, as near as we know it). A style's distance to the logs
   is the mean over the measures of the squared gap between its mean and the logs' mean, each
   in units of the logs' spread per match (``scales``).

   a. A reference table (``reference_table``): a Sobol sample of the style box, a few matches
      each, and a quadratic response surface of every measure over the box (``surrogate``).
      It knows no log, so one table serves every team scouted with the same settings. The
      surface's nearest style to the logs is the start: it finds the right region of a
      13-dimensional box, not the last fraction of a spread (its error is about half a spread).
   b. A noisy trust-region Gauss-Newton search from there: each iteration plays a Sobol design
      of styles around the centre on common keys, fits every measure's mean and gradient at the
      centre by least squares over the design (the regression averages the matches' noise
      over all the design's points), and steps to the bounded least-squares solution of the
      linearised gaps (``scipy.optimize.lsq_linear``) within the radius. A centre worse than
      the best so far is left for the best, whose estimates are then pooled (one lucky
      estimate does not stand for ever), and the radius shrinks.
   c. The best few centres by their estimates are re-measured on fresh matches, and the best
      of those is the fit (the winner's curse: the least distance of a noisy search is biased).
3. ``check``: the fitted style on fresh matches, each measure's mean and CI beside the logs',
   agreeing when Welch's test does not tell them apart at 5 % after Holm's adjustment over the
   measures (a true style disagrees somewhere in about 5 % of checks, not in 1 - 0.95^11 = 43 %);
   and, per style dimension, whether moving it across its range (the others at the fit) moves
   any measure by more than the logs' CI: a dimension that moves none is one the logs cannot
   identify.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.logs import play_style
from feaso_jax.studies import significance
from feaso_jax.teams import get_team, home_side
from feaso_jax.teams.styles import SPACE, STYLES

SCOUT_STREAM = 0x5C07_0000
"""First index of the scouting matches' keys (seed, SCOUT_STREAM + stage, generation, i)."""
MIN_SECONDS = 60.0
"""A log with less play than this (s of ball in play) is too short to describe a team."""
MIN_PLAYERS = 7
"""A side with fewer players at once is not a team to scout (a lone goalkeeper, a penalty test)."""
PAD = 1024
"""Logs are padded to a multiple of this many frames (uncounted): few compiled shapes."""


@dataclasses.dataclass(frozen=True)
class FitSettings:
    """The fit's budget: the reference table's styles and matches per style; the local search's
    iterations, design points per iteration and matches per point, and its first trust radius (a
    fraction of every style range); the matches' length (s); the fresh matches of the check and
    of each dimension's probe; and the home side the styles play against."""

    table: int = 1024
    table_matches: int = 4
    iterations: int = 12
    design: int = 32
    matches: int = 8
    radius: float = 0.3
    seconds: float = 120.0
    check_matches: int = 64
    probe_matches: int = 16
    home: str = "base"


def _pad(a, fill):
    t = a.shape[0]
    n = max(PAD, math.ceil(t / PAD) * PAD)
    return np.concatenate([a, np.full((n - t, *a.shape[1:]), fill, a.dtype)])


def log_measures(logs, side: str, warn=lambda message: None):
    """(measures (n, K) of the usable logs, their names, [(name, reason)] of the skipped, (n,) each
    usable log's game time, s) of the team on ``side`` ("left", "right" or a team name the logs give) in ``logs`` ((name, rows)
    pairs, ``logs.sources.match_logs``)."""
    from feaso_jax.logs import read
    from feaso_jax.logs.sexp import LogFormatError

    rows, names, skipped, seconds = [], [], [], []
    for name, lines in logs:
        try:
            info, frames = read(name, lines)
            frames = list(frames)
        except LogFormatError as e:
            skipped.append((name, str(e).split(": ", 1)[-1]))
            continue
        which = side if side in ("left", "right") else ("left" if info.teams[0] == side else "right" if info.teams[1] == side else None)
        if which is None:
            skipped.append((name, f"team {side!r} does not play in it (its teams: {info.teams[0]}, {info.teams[1]})"))
            continue
        if not frames:
            skipped.append((name, "no game frames"))
            continue
        ball, team, other, counted, goals, dt = play_style.log_arrays(frames, info, which)
        players = int(np.max(np.sum(~np.isnan(team[..., 0]), 1), initial=0))
        if players < MIN_PLAYERS:
            skipped.append((name, f"the {which} side has {players} player{'s' * (players != 1)} in it (a team needs {MIN_PLAYERS})"))
            continue
        if dt <= 0 or counted.sum() * dt < MIN_SECONDS:
            skipped.append((name, f"too short: {counted.sum() * max(dt, 0):.0f} s of play (at least {MIN_SECONDS:.0f})"))
            continue
        arrays = (_pad(ball, 0.0), _pad(team, np.nan), _pad(other, np.nan), _pad(counted, False))
        rows.append(np.asarray(play_style.measure(*(jnp.asarray(a) for a in arrays), goals, dt=round(dt, 6))))
        names.append(name)
        seconds.append(float(len(counted) * dt))
    return np.array(rows, np.float64).reshape(-1, len(play_style.MEASURES)), names, skipped, np.array(seconds)


def match_seconds(seconds) -> float:
    """The simulated matches' length for logs of these ``seconds`` of game time: their median, to 10 s,
    in [60, 600]. A measure's spread per match shrinks with the match's length (and the share of
    kick-offs in it changes its mean), so the model plays matches as long as the logs'."""
    return float(min(max(round(float(np.median(seconds)) / 10) * 10, MIN_SECONDS), 600.0))


def simulate(engine, styles, matches: int, seconds: float, seed: int, stage: int, generation: int, home: str = "base"):
    """(styles, matches, K) the measures of every style (S, 13) in ``matches`` matches of
    ``seconds`` against ``home``; every style plays the same keys."""
    styles = jnp.asarray(styles, jnp.float32)
    s, i = np.meshgrid(np.arange(styles.shape[0]), np.arange(matches), indexing="ij")
    keys = rollout.match_keys(seed, SCOUT_STREAM + stage, generation, i.reshape(-1))
    h, hp = home_side(home, keys)
    _, frames = rollout.play_matches(engine, h, STYLES, hp, styles[s.reshape(-1)], keys, seconds, record=True)
    m = play_style.measure_matches(frames, engine.decision_dt, side=1)
    return np.asarray(m, np.float64).reshape(styles.shape[0], matches, -1)


def distance(sim, target, scale):
    """(S,) each style's mean over the measures of ((its mean - the logs' mean) / the logs' spread)^2
    (``sim`` (S, matches, K)); measures the logs do not give are left out, and one the style's
    matches never give counts as 4 (two spreads away)."""
    return _distance(np.nanmean(sim, axis=1), target, scale)


def _distance(mean, target, scale):
    ok = np.isfinite(target) & (scale > 0)
    z = (mean[..., ok] - target[ok]) / scale[ok]
    return np.nanmean(np.where(np.isnan(z), 2.0, z) ** 2, axis=-1)


def _unit(z):
    lo, hi = np.asarray(SPACE.lo), np.asarray(SPACE.hi)
    return (lo + np.clip(z, 0.0, 1.0) * (hi - lo)).astype(np.float32)


TABLE_CALL = {"cpu": 512}
"""Matches of the reference table per device call on a backend (their recorded frames bound the
memory on a CPU; a GPU's call costs about the same for a few hundred matches and for 8 192, the
default for any other backend)."""


def reference_table(engine, fs: FitSettings = FitSettings(), seed: int = 0, on_chunk=None) -> dict:
    """The reference table: ``fs.table`` styles spread over the box (a scrambled Sobol sequence,
    ``scipy.stats.qmc``), each measured in ``fs.table_matches`` matches against ``fs.home``.
    Returns {"z": (N, 13) the styles scaled to [0, 1], "measures": (N, m, K)}. It depends on
    no log: one table serves every team scouted with the same settings. ``on_chunk(styles done)``
    follows its progress."""
    from scipy.stats import qmc

    z = qmc.Sobol(SPACE.dim, scramble=True, seed=seed).random(fs.table)
    chunks, chunk = [], max(1, TABLE_CALL.get(jax.default_backend(), 8192) // fs.table_matches)
    for i in range(0, fs.table, chunk):
        chunks.append(simulate(engine, _unit(z[i:i + chunk]), fs.table_matches, fs.seconds, seed, 4, i, fs.home))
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
    """(F, K) a quadratic response surface of every measure's mean over the table's styles, fitted by
    ridge least squares, per measure on the styles whose matches give it."""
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
        logs = np.nanstd(measures, 0, ddof=1) if len(measures) > 1 else np.full(measures.shape[1], np.nan)
        pooled = np.sqrt(np.nanmean(np.nanvar(table["measures"], 1, ddof=1), 0))
    floor = np.where(np.isfinite(pooled) & (pooled > 0), 0.25 * pooled, 1e-3)
    return np.where(np.isfinite(logs), np.maximum(logs, floor), floor)


def _surrogate_start(coef, target, scale, seed: int):
    """The scaled style that the response surface puts nearest the logs: the best of 20 000 random
    points, polished by bounded L-BFGS-B from the best eight."""
    from scipy.optimize import minimize

    def d(z):
        return _distance(_quadratic(z) @ coef, target, scale)

    z = np.random.default_rng(seed).random((20_000, SPACE.dim))
    starts = z[np.argsort(d(z))[:8]]
    polished = [minimize(lambda v: float(d(v[None])[0]), s, bounds=[(0.0, 1.0)] * SPACE.dim, method="L-BFGS-B") for s in starts]
    return min(polished, key=lambda r: r.fun).x


def _local_model(design, mean, centre):
    """(a (K,), J (K, 13)): each measure's mean at ``centre`` and its gradient, by least squares over
    the design's points on the measures they give."""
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
"""Centres re-measured on fresh matches at the end of the fit."""


def fit(engine, measures: np.ndarray, fs: FitSettings = FitSettings(), seed: int = 0, table: dict | None = None,
        on_iteration=None) -> dict:
    """The style that plays like the logs' ``measures`` (n, K) (module doc). ``table``: a
    ``reference_table`` of the same settings, else one is simulated. Returns {"style" (13,),
    "distance" (its distance on fresh matches), "start" (the response surface's style),
    "history": [(iteration, distance at the centre, trust radius)], "target" and "scale" (K,)}."""
    from scipy.optimize import lsq_linear
    from scipy.stats import qmc

    table = reference_table(engine, fs, seed) if table is None else table
    target, scale = _nanmean(measures, 0), scales(measures, table)
    start = _surrogate_start(surrogate(table), target, scale, seed)
    centre, radius, best, back, history, centres = start, fs.radius, None, False, [], []
    for it in range(fs.iterations):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # Sobol's balance wants 2^k points; the centre is one more
            u = qmc.Sobol(SPACE.dim, scramble=True, seed=seed * 1000 + it).random(fs.design - 1)
        design = np.clip(np.concatenate([centre[None], centre + radius * (2 * u - 1)]), 0.0, 1.0)
        mean = _nanmean(simulate(engine, _unit(design), fs.matches, fs.seconds, seed, 0, it, fs.home), 1)
        a, jac = _local_model(design, mean, centre)
        d = float(_distance(a, target, scale))
        history.append((it, d, radius))
        centres.append((d, centre.copy()))
        if on_iteration is not None:
            on_iteration(it, d)
        if back:  # the best centre again: its estimates pooled, and a step from it
            best, back = ((best[0] * best[2] + d) / (best[2] + 1), best[1], best[2] + 1), False
        elif best is not None and d > best[0]:  # the step made it worse: back, and a smaller region
            centre, radius, back = best[1], max(radius * SHRINK, MIN_RADIUS), True
            continue
        else:
            best = (d, centre.copy(), 1)
        ok = np.isfinite(target) & np.isfinite(a) & (scale > 0)
        w = 1.0 / scale[ok]
        step = lsq_linear(jac[ok] * w[:, None], (target[ok] - a[ok]) * w,
                          bounds=(np.maximum(-radius, -centre), np.minimum(radius, 1.0 - centre)))
        centre = centre + step.x
    # the winner's curse: the best few centres by their noisy estimates, re-measured on fresh matches
    centres.sort(key=lambda t: t[0])
    finalists = _unit(np.stack([c for _, c in centres[:FINALISTS]]))
    fresh = distance(simulate(engine, finalists, fs.check_matches, fs.seconds, seed, 1, 0, fs.home), target, scale)
    style, fresh = finalists[int(np.argmin(fresh))], float(np.min(fresh))
    return {"style": style, "distance": fresh, "start": _unit(start), "history": history, "target": target, "scale": scale}


def agreement(engine, measures: np.ndarray, style, fs: FitSettings = FitSettings(), seed: int = 0,
              confidence: float = 0.95) -> list[dict]:
    """Per measure the logs' and ``style``'s mean and CI on ``fs.check_matches`` fresh matches,
    Welch's p, Holm's over the measures, and whether they agree (module doc, step 3)."""
    model = simulate(engine, np.asarray(style)[None], fs.check_matches, fs.seconds, seed, 2, 0, fs.home)[0]
    rows = []
    for k, name in enumerate(play_style.MEASURES):
        a, b = measures[:, k][np.isfinite(measures[:, k])], model[:, k][np.isfinite(model[:, k])]
        logs_ci, model_ci = significance.mean_ci(a, confidence), significance.mean_ci(b, confidence)
        rows.append({"measure": name, "unit": play_style.UNITS[k], "logs": logs_ci, "model": model_ci, "p": _welch_p(a, b),
                     "given": bool(len(a))})
    given = [r for r in rows if r["given"] and math.isfinite(r["p"])]
    for r, adjusted in zip(given, significance.holm([r["p"] for r in given])):
        r["holm_p"] = float(adjusted)
    for r in rows:
        r.setdefault("holm_p", math.nan)
        r["agree"] = bool(math.isfinite(r["holm_p"]) and r["holm_p"] >= 1 - confidence)
    return rows


def check(engine, measures: np.ndarray, style, fs: FitSettings = FitSettings(), seed: int = 0, confidence: float = 0.95) -> dict:
    """The fitted ``style`` against the logs (module doc, step 3): per measure the logs' and the
    model's mean and CI on ``check_matches`` fresh matches and whether they agree (``agreement``);
    per style dimension the measures that moving it across its range changes by more than the
    logs' CI."""
    rows = agreement(engine, measures, style, fs, seed, confidence)
    probes = []
    lo, hi = np.asarray(SPACE.lo), np.asarray(SPACE.hi)
    ends = []
    for j in range(SPACE.dim):
        for v in (lo[j], hi[j]):
            x = np.asarray(style, np.float32).copy()
            x[j] = v
            ends.append(x)
    moved = simulate(engine, np.stack(ends), fs.probe_matches, fs.seconds, seed, 3, 0, fs.home)
    half = np.array([(r["logs"]["high"] - r["logs"]["low"]) / 2 if r["given"] else np.nan for r in rows])
    for j, name in enumerate(SPACE.names):
        by = []
        for k in range(len(rows)):
            a, b = moved[2 * j][:, k], moved[2 * j + 1][:, k]
            a, b = a[np.isfinite(a)], b[np.isfinite(b)]
            if len(a) < 2 or len(b) < 2 or not np.isfinite(half[k]):
                continue
            if abs(b.mean() - a.mean()) > half[k] and _welch_p(a, b) < 0.01:
                by.append(play_style.MEASURES[k])
        probes.append({"dimension": name, "identified": bool(by), "moves": by})
    return {"measures": rows, "dimensions": probes, "matches": fs.check_matches, "logs": int(len(measures))}


def _welch_p(a, b) -> float:
    """Welch's p of mean(a) = mean(b); two constant samples are equal (p = 1) or not (p = 0)."""
    if len(a) < 2 or len(b) < 2:
        return math.nan
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        return float(a[0] == b[0])
    return float(significance.welch_t_test(a, b)["p"])


def style_dict(style) -> dict:
    """The style as a strategy file of ``styles`` (``opponent.json``)."""
    from feaso_jax.teams.strategy import strategy_dict

    return strategy_dict(np.asarray(style, np.float32), get_team(STYLES.name))


def markdown(result: dict, names: list[str], skipped: list) -> str:
    """scout.md: the fit, each measure beside the logs', the dimensions the logs identify."""
    c = result["check"]
    lines = [f"# Scouting report: {c['logs']} logs", "",
             f"Fitted style: distance {result['fit']['distance']:.3f} (mean squared gap in the logs' spreads) on fresh matches; "
             f"checked on {c['matches']} more.", "",
             "| measure | unit | logs [95 % CI] | model [95 % CI] | Welch p | Holm p | agree |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in c["measures"]:
        if not r["given"]:
            lines.append(f"| {r['measure']} | {r['unit']} | not in the logs | {r['model']['mean']:.3f} | | | |")
            continue
        lines.append(f"| {r['measure']} | {r['unit']} | {r['logs']['mean']:.3f} [{r['logs']['low']:.3f}, {r['logs']['high']:.3f}] | "
                     f"{r['model']['mean']:.3f} [{r['model']['low']:.3f}, {r['model']['high']:.3f}] | "
                     f"{significance.format_p(r['p'], 'nan')} | {significance.format_p(r['holm_p'], 'nan')} | "
                     f"{'yes' if r['agree'] else '**no**'} |")
    blind = [d["dimension"] for d in c["dimensions"] if not d["identified"]]
    lines += ["", "Style dimensions the logs identify (moving one across its range changes a measure by more than the "
              "logs' CI): " + ", ".join(f"`{d['dimension']}` ({', '.join(d['moves'])})" for d in c["dimensions"] if d["identified"]),
              "", "Not identified by these logs: " + (", ".join(f"`{b}`" for b in blind) if blind else "none"), "",
              "| style dimension | fitted |", "| --- | --- |"]
    lines += [f"| `{k}` | {v} |" for k, v in style_dict(result["fit"]["style"]).items() if k != "team"]
    if skipped:
        lines += ["", "Logs skipped:", ""] + [f"- {n}: {why}" for n, why in skipped]
    return "\n".join(lines) + "\n"


def figure(checked: dict, path) -> None:
    """The logs' and the model's mean of every measure side by side with their CIs, each measure
    in units of the logs' mean (1 = the logs)."""
    from feaso_jax.studies.figures import pyplot, save

    plt = pyplot()
    rows = [r for r in checked["measures"] if r["given"]]
    fig, ax = plt.subplots(figsize=(8.0, 3.8))
    for i, r in enumerate(rows):
        base = abs(r["logs"]["mean"]) or 1.0
        for dx, key, colour in ((-0.15, "logs", "tab:blue"), (0.15, "model", "tab:orange")):
            m = r[key]
            low, high = (m["low"] / base, m["high"] / base) if math.isfinite(m["low"]) else (m["mean"] / base,) * 2
            ax.errorbar(i + dx, m["mean"] / base, yerr=[[m["mean"] / base - low], [high - m["mean"] / base]], fmt="o",
                        color=colour, label=key if i == 0 else None)
    ax.set_xticks(range(len(rows)), [r["measure"] + ("" if r["agree"] else " *") for r in rows], rotation=30, ha="right")
    ax.axhline(np.sign(rows[0]["logs"]["mean"]) if rows else 1.0, color="grey", lw=0.5)
    ax.set_ylabel("mean / the logs' mean")
    ax.set_title(f"{checked['logs']} logs against the fitted style ({checked['matches']} matches); * disagree")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)


def recovery(engine, points: int, logs: int, fs: FitSettings = FitSettings(), seed: int = 0, on_point=None) -> dict:
    """Parameter recovery: ``points`` styles drawn uniformly from the box, each measured on ``logs``
    simulated matches of ``fs.seconds`` against ``fs.home`` (the logs: an engine match and its
    SimSpark log give the same measures), fitted back (``fit``, one reference table for all) and
    checked (``check``). The true style is checked against its own logs too, on the same fresh
    keys: how often the truth itself agrees is the ceiling of the test. Returns per point the
    true and the fitted style, the distance, the measures that agree (fitted and true) and the
    dimensions the logs cannot identify, and over the points how often each measure agrees and
    each dimension is identified."""
    truth = np.asarray(SPACE.random(jax.random.fold_in(jax.random.PRNGKey(seed), SCOUT_STREAM), points))
    table = reference_table(engine, fs, seed + 10_000)
    rows = []
    for p in range(points):
        measured = simulate(engine, truth[p][None], logs, fs.seconds, seed, 8 + p, 0, fs.home)[0]
        fitted = fit(engine, measured, fs, seed + 1 + p, table)
        c = check(engine, measured, fitted["style"], fs, seed + 1 + p)
        own = agreement(engine, measured, truth[p], fs, seed + 1 + p)
        given = [r for r in c["measures"] if r["given"]]
        rows.append({"true": dict(zip(SPACE.names, truth[p].tolist())), "fitted": dict(zip(SPACE.names, fitted["style"].tolist())),
                     "distance": fitted["distance"], "agree": [r["measure"] for r in given if r["agree"]],
                     "disagree": [r["measure"] for r in given if not r["agree"]],
                     "true_disagree": [r["measure"] for r in own if r["given"] and not r["agree"]],
                     "not_identified": [d["dimension"] for d in c["dimensions"] if not d["identified"]]})
        if on_point is not None:
            on_point(p, rows[-1])
    return {
        "points": points, "logs": logs, "settings": dataclasses.asdict(fs), "seed": seed, "rows": rows,
        "agree_share": {m: float(np.mean([m in r["agree"] for r in rows])) for m in play_style.MEASURES},
        "all_agree": int(sum(not r["disagree"] for r in rows)),
        "true_all_agree": int(sum(not r["true_disagree"] for r in rows)),
        "identified_share": {d: float(np.mean([d not in r["not_identified"] for r in rows])) for d in SPACE.names},
    }
