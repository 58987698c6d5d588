"""Scouting: from a team's match logs to a style of the attack-style space that plays like it
(docs/scouting.md).

1. ``log_measures``: every usable log of the team is reduced to the play-style measures of
   ``logs.play_style`` (positions only: a log has no kicks). A log that cannot be used (not a
   log, no play, too short, the side missing) is named with its reason and skipped.
2. ``fit``: simulation-based fitting. CMA-ES (``ea.cmaes``, on the style box scaled to [0, 1])
   searches for the style whose simulated matches against ``home`` (KKBase by default: the
   defence a team's logs were recorded against, as near as we know it) give the logs' mean
   measures. A candidate's distance is the mean over the measures of the squared difference
   of its mean and the logs' mean, each in units of the logs' spread per match; every candidate
   of a generation plays the same keys (common random numbers), and the fitted style is the best
   by distance of the last generations' candidates after a re-measure on fresh matches.
3. ``check``: the fitted style on fresh matches, each measure's mean and CI beside the logs',
   agreeing when Welch's test does not tell them apart at 5 %; and, per style dimension, whether
   moving it across its range (the others at the fit) moves any measure by more than the logs'
   CI: a dimension that moves none is one the logs cannot identify.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax import config as config_mod
from feaso_jax.ea import cmaes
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
    """The fit's budget: CMA-ES generations and population, matches per candidate, their length
    (s), the step size (a fraction of each style range), the fresh matches of the check and of
    each dimension's probe, and the home side the styles play against."""

    generations: int = 12
    population: int = 12
    matches: int = 16
    seconds: float = 120.0
    sigma: float = 0.3
    check_matches: int = 64
    probe_matches: int = 16
    home: str = "base"


def _pad(a, fill):
    t = a.shape[0]
    n = max(PAD, math.ceil(t / PAD) * PAD)
    return np.concatenate([a, np.full((n - t, *a.shape[1:]), fill, a.dtype)])


def log_measures(logs, side: str, warn=lambda message: None):
    """(measures (n, K) of the usable logs, their names, [(name, reason)] of the skipped) of the
    team on ``side`` ("left", "right" or a team name the logs give) in ``logs`` ((name, rows)
    pairs, ``logs.sources.match_logs``)."""
    from feaso_jax.logs import read
    from feaso_jax.logs.sexp import LogFormatError

    rows, names, skipped = [], [], []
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
    return np.array(rows, np.float64).reshape(-1, len(play_style.MEASURES)), names, skipped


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
    mean = np.nanmean(sim, axis=1)
    ok = np.isfinite(target) & (scale > 0)
    z = (mean[:, ok] - target[ok]) / scale[ok]
    return np.nanmean(np.where(np.isnan(z), 2.0, z) ** 2, axis=1)


def _cmaes_config(fs: FitSettings) -> config_mod.Config:
    return config_mod.Config(
        ea=config_mod.EAConfig(algorithm="cmaes", generations=fs.generations),
        evaluation=config_mod.EvaluationConfig(home=STYLES.name, opponents=("statue",), replicas=1, aggregate="mean"),
        cmaes=config_mod.CMAESConfig(population=fs.population, sigma=fs.sigma),
    )


def fit(engine, measures: np.ndarray, fs: FitSettings = FitSettings(), seed: int = 0, on_generation=None) -> dict:
    """The style that plays like the logs' ``measures`` (n, K) (module doc). Returns {"style" (13,),
    "distance" (its distance on fresh matches), "history": [(generation, best distance)],
    "target" and "scale" (K,): the logs' means and spreads the distance is taken in}."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a measure no log gives: all-NaN means
        target, scale = np.nanmean(measures, 0), np.nanstd(measures, 0, ddof=1) if len(measures) > 1 else np.nanstd(measures, 0)
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, np.nanmax(np.abs(measures), 0) * 0.1 + 1e-3)
    cfg, key = _cmaes_config(fs), jax.random.PRNGKey(seed)
    state, history, tried = None, [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for g in range(fs.generations + 1):
            styles = cmaes.ask_initial(cfg, key) if state is None else cmaes.ask(cfg, state)
            d = distance(simulate(engine, styles, fs.matches, fs.seconds, seed, 0, g, fs.home), target, scale)
            score = jnp.asarray(-d, jnp.float32)[:, None, None]
            state = cmaes.tell_initial(cfg, key, styles, score) if state is None else cmaes.tell(cfg, state, styles, score)
            tried += [(float(x), np.asarray(s)) for x, s in zip(d, np.asarray(styles))]
            history.append((g, float(np.min(d))))
            if on_generation is not None:
                on_generation(g, float(np.min(d)))
        # the winner's curse: re-measure the best few, and the search's mean, on fresh matches
        tried.sort(key=lambda t: t[0])
        finalists = np.stack([np.asarray(cmaes.centre(cfg, state))] + [s for _, s in tried[:5]])
        d = distance(simulate(engine, finalists, fs.matches, fs.seconds, seed, 1, 0, fs.home), target, scale)
    best = int(np.argmin(d))
    return {"style": finalists[best].astype(np.float32), "distance": float(d[best]), "history": history,
            "target": target, "scale": scale}


def check(engine, measures: np.ndarray, style, fs: FitSettings = FitSettings(), seed: int = 0, confidence: float = 0.95) -> dict:
    """The fitted ``style`` against the logs (module doc, step 3): per measure the logs' and the
    model's mean and CI on ``check_matches`` fresh matches and whether they agree; per style
    dimension the measures that moving it across its range changes by more than the logs' CI."""
    model = simulate(engine, np.asarray(style)[None], fs.check_matches, fs.seconds, seed, 2, 0, fs.home)[0]
    rows = []
    for k, name in enumerate(play_style.MEASURES):
        a, b = measures[:, k][np.isfinite(measures[:, k])], model[:, k][np.isfinite(model[:, k])]
        logs_ci, model_ci = significance.mean_ci(a, confidence), significance.mean_ci(b, confidence)
        p = significance.welch_t_test(a, b)["p"] if len(a) > 1 and len(b) > 1 else math.nan
        rows.append({"measure": name, "unit": play_style.UNITS[k], "logs": logs_ci, "model": model_ci, "p": p,
                     "agree": bool(math.isfinite(p) and p >= 1 - confidence), "given": bool(len(a))})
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
            if abs(b.mean() - a.mean()) > half[k] and significance.welch_t_test(a, b)["p"] < 0.01:
                by.append(play_style.MEASURES[k])
        probes.append({"dimension": name, "identified": bool(by), "moves": by})
    return {"measures": rows, "dimensions": probes, "matches": fs.check_matches, "logs": int(len(measures))}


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
             "| measure | unit | logs [95 % CI] | model [95 % CI] | Welch p | agree |", "| --- | --- | --- | --- | --- | --- |"]
    for r in c["measures"]:
        if not r["given"]:
            lines.append(f"| {r['measure']} | {r['unit']} | not in the logs | {r['model']['mean']:.3f} | | |")
            continue
        lines.append(f"| {r['measure']} | {r['unit']} | {r['logs']['mean']:.3f} [{r['logs']['low']:.3f}, {r['logs']['high']:.3f}] | "
                     f"{r['model']['mean']:.3f} [{r['model']['low']:.3f}, {r['model']['high']:.3f}] | "
                     f"{significance.format_p(r['p'], 'nan')} | {'yes' if r['agree'] else '**no**'} |")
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
    SimSpark log give the same measures), fitted back (``fit``) and checked (``check``). Returns
    per point the true and the fitted style, the distance, the measures that agree and the
    dimensions the logs cannot identify, and over the points how often each measure agrees and
    each dimension is identified."""
    truth = np.asarray(SPACE.random(jax.random.fold_in(jax.random.PRNGKey(seed), SCOUT_STREAM), points))
    rows = []
    for p in range(points):
        measured = simulate(engine, truth[p][None], logs, fs.seconds, seed, 8 + p, 0, fs.home)[0]
        fitted = fit(engine, measured, fs, seed + 1 + p)
        c = check(engine, measured, fitted["style"], fs, seed + 1 + p)
        given = [r for r in c["measures"] if r["given"]]
        rows.append({"true": dict(zip(SPACE.names, truth[p].tolist())), "fitted": dict(zip(SPACE.names, fitted["style"].tolist())),
                     "distance": fitted["distance"], "agree": [r["measure"] for r in given if r["agree"]],
                     "disagree": [r["measure"] for r in given if not r["agree"]],
                     "not_identified": [d["dimension"] for d in c["dimensions"] if not d["identified"]]})
        if on_point is not None:
            on_point(p, rows[-1])
    return {
        "points": points, "logs": logs, "settings": dataclasses.asdict(fs), "seed": seed, "rows": rows,
        "agree_share": {m: float(np.mean([m in r["agree"] for r in rows])) for m in play_style.MEASURES},
        "all_agree": int(sum(not r["disagree"] for r in rows)),
        "identified_share": {d: float(np.mean([d not in r["not_identified"] for r in rows])) for d in SPACE.names},
    }
