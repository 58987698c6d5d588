"""Scouting: from a team's match logs to a style of the attack-style space that plays like it
(docs/scouting.md).

1. ``log_measures``: every usable log of the team is reduced to the play-style measures of
   ``logs.play_style`` (positions only: a log has no kicks). A log that cannot be used (not a
   log, no play, too short, the side missing) is named with its reason and skipped.
2. ``scout_fit.fit``: the style whose simulated matches measure like the logs. Logs of the team
   against several defences (``FitSettings.homes``) stand side by side (``side_by_side``): each
   measure against a second defence is a measure of its own, MEASURE@DEFENCE.
3. ``check``: the fitted style on fresh matches, each measure's mean and CI beside the logs',
   agreeing when Welch's test does not tell them apart at 5 % after Holm's adjustment over the
   measures (a true style disagrees somewhere in about 5 % of checks, not in 1 - 0.95^11 = 43 %);
   and, per style dimension, whether moving it across its range (the others at the fit) moves
   any measure by more than the logs' CI: a dimension that moves none is one the logs cannot
   identify.
"""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from feaso_jax.logs import play_style
from feaso_jax.studies import significance
from feaso_jax.studies.scout_fit import FitSettings, simulate
from feaso_jax.teams import get_team
from feaso_jax.teams.styles import SPACE, STYLES

MIN_SECONDS = 60.0
"""A log with less play than this (s of ball in play) is too short to describe a team."""
MIN_PLAYERS = 7
"""A side with fewer players at once is not a team to scout (a lone goalkeeper, a penalty test)."""
PAD = 1024
"""Logs are padded to a multiple of this many frames (uncounted): few compiled shapes."""


def _pad(a, fill):
    t = a.shape[0]
    n = max(PAD, math.ceil(t / PAD) * PAD)
    return np.concatenate([a, np.full((n - t, *a.shape[1:]), fill, a.dtype)])


def log_measures(logs, side: str, warn=lambda message: None):
    """(measures (n, K) of the usable logs, their names, [(name, reason)] of the skipped, (n,) each
    usable log's game time, s) of the team on ``side`` ("left", "right" or a team name the logs
    give) in ``logs`` ((name, rows) pairs, ``logs.sources.match_logs``)."""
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
        which = (
            side
            if side in ("left", "right")
            else ("left" if info.teams[0] == side else "right" if info.teams[1] == side else None)
        )
        if which is None:
            skipped.append(
                (
                    name,
                    f"team {side!r} does not play in it (its teams: {info.teams[0]}, "
                    f"{info.teams[1]})",
                )
            )
            continue
        if not frames:
            skipped.append((name, "no game frames"))
            continue
        ball, team, other, counted, goals, dt = play_style.log_arrays(frames, info, which)
        players = int(np.max(np.sum(~np.isnan(team[..., 0]), 1), initial=0))
        if players < MIN_PLAYERS:
            skipped.append(
                (
                    name,
                    f"the {which} side has {players} player{'s' * (players != 1)} in it (a team "
                    f"needs {MIN_PLAYERS})",
                )
            )
            continue
        if dt <= 0 or counted.sum() * dt < MIN_SECONDS:
            skipped.append(
                (
                    name,
                    f"too short: {counted.sum() * max(dt, 0):.0f} s of play (at least "
                    f"{MIN_SECONDS:.0f})",
                )
            )
            continue
        arrays = (_pad(ball, 0.0), _pad(team, np.nan), _pad(other, np.nan), _pad(counted, False))
        rows.append(
            np.asarray(
                play_style.measure(*(jnp.asarray(a) for a in arrays), goals, dt=round(dt, 6))
            )
        )
        names.append(name)
        seconds.append(float(len(counted) * dt))
    return (
        np.array(rows, np.float64).reshape(-1, len(play_style.MEASURES)),
        names,
        skipped,
        np.array(seconds),
    )


def defence_name(home: str) -> str:
    """A defence of ``FitSettings.homes`` as a report names it: KKBase, or its strategy file's
    name."""
    return "KKBase" if home == "base" else Path(home).stem


def measure_names(homes) -> list[str]:
    """The side-by-side measures against ``homes`` (``scout_fit.simulate``): the first defence's
    by their names, every other's as MEASURE@DEFENCE."""
    return [
        m if j == 0 else f"{m}@{defence_name(h)}"
        for j, h in enumerate(homes)
        for m in play_style.MEASURES
    ]


def side_by_side(sets) -> np.ndarray:
    """The measures (n_j, K) of the logs against each defence as one (max n_j, K x sets) array:
    set j's logs in its K columns, NaN below its last (the fit takes each column's mean and
    spread over its own logs)."""
    n = max(len(m) for m in sets)
    return np.concatenate(
        [np.vstack([m, np.full((n - len(m), m.shape[1]), np.nan)]) for m in sets], axis=1
    )


def logs_per_defence(measures: np.ndarray, homes) -> list[int]:
    """How many logs against each of ``homes`` the side-by-side ``measures`` hold."""
    k = len(play_style.MEASURES)
    return [
        int(np.isfinite(measures[:, j * k : (j + 1) * k]).any(axis=1).sum())
        for j in range(len(homes))
    ]


def match_seconds(seconds) -> float:
    """The simulated matches' length for logs of these ``seconds`` of game time: their median,
    to 10 s, in [60, 600]. A measure's spread per match shrinks with the match's length (and the
    share of kick-offs in it changes its mean), so the model plays matches as long as the logs'."""
    return float(min(max(round(float(np.median(seconds)) / 10) * 10, MIN_SECONDS), 600.0))


def agreement(
    engine,
    measures: np.ndarray,
    style,
    fs: FitSettings = FitSettings(),
    seed: int = 0,
    confidence: float = 0.95,
) -> list[dict]:
    """Per measure the logs' and ``style``'s mean and CI on ``fs.check_matches`` fresh matches,
    Welch's p, Holm's over the measures, and whether they agree (module doc, step 3)."""
    model = simulate(
        engine, np.asarray(style)[None], fs.check_matches, fs.seconds, seed, 2, 0, fs.homes
    )[0]
    rows = []
    for k, name in enumerate(measure_names(fs.homes)):
        a, b = measures[:, k][np.isfinite(measures[:, k])], model[:, k][np.isfinite(model[:, k])]
        logs_ci, model_ci = significance.mean_ci(a, confidence), significance.mean_ci(b, confidence)
        rows.append(
            {
                "measure": name,
                "unit": play_style.UNITS[k % len(play_style.UNITS)],
                "logs": logs_ci,
                "model": model_ci,
                "p": _welch_p(a, b),
                "given": bool(len(a)),
            }
        )
    given = [r for r in rows if r["given"]]
    for r, adjusted in zip(given, holm_over_finite([r["p"] for r in given])):
        r["holm_p"] = adjusted
    for r in rows:
        r.setdefault("holm_p", math.nan)
        r["agree"] = agrees(r["holm_p"], confidence)
    return rows


def holm_over_finite(ps: list[float]) -> list[float]:
    """Holm's adjusted p over the finite ``ps``, in their order; NaN where a p is not (a measure
    with fewer than two matches on a side, which has no test)."""
    finite = [i for i, p in enumerate(ps) if math.isfinite(p)]
    adjusted = [math.nan] * len(ps)
    for i, a in zip(finite, significance.holm([ps[i] for i in finite])):
        adjusted[i] = float(a)
    return adjusted


def agrees(holm_p: float, confidence: float) -> bool:
    """A measure agrees when its Holm-adjusted p is at least 1 - ``confidence``; one without a
    test does not (no evidence that the model plays like the logs)."""
    return bool(math.isfinite(holm_p) and holm_p >= 1 - confidence)


def check(
    engine,
    measures: np.ndarray,
    style,
    fs: FitSettings = FitSettings(),
    seed: int = 0,
    confidence: float = 0.95,
) -> dict:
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
    moved = simulate(engine, np.stack(ends), fs.probe_matches, fs.seconds, seed, 3, 0, fs.homes)
    half = np.array(
        [(r["logs"]["high"] - r["logs"]["low"]) / 2 if r["given"] else np.nan for r in rows]
    )
    for j, name in enumerate(SPACE.names):
        by = []
        for k in range(len(rows)):
            a, b = moved[2 * j][:, k], moved[2 * j + 1][:, k]
            a, b = a[np.isfinite(a)], b[np.isfinite(b)]
            if len(a) < 2 or len(b) < 2 or not np.isfinite(half[k]):
                continue
            if abs(b.mean() - a.mean()) > half[k] and _welch_p(a, b) < 0.01:
                by.append(rows[k]["measure"])
        probes.append({"dimension": name, "identified": bool(by), "moves": by})
    per = logs_per_defence(measures, fs.homes)
    return {
        "measures": rows,
        "dimensions": probes,
        "matches": fs.check_matches,
        "logs": sum(per),
        "defences": [
            {"defence": defence_name(h), "home": h, "logs": n} for h, n in zip(fs.homes, per)
        ],
    }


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
    lines = [
        f"# Scouting report: {c['logs']} logs",
        "",
        "Against "
        + ", ".join(f"{d['defence']} ({d['logs']} logs)" for d in c["defences"])
        + (
            ": each measure against a second defence is a measure of its own (@DEFENCE)."
            if len(c["defences"]) > 1
            else "."
        ),
        "",
        f"Fitted style: distance {result['fit']['distance']:.3f} (mean squared gap in the logs' "
        f"spreads) on fresh matches; checked on {c['matches']} more.",
        "",
        "| measure | unit | logs [95 % CI] | model [95 % CI] | Welch p | Holm p | agree |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in c["measures"]:
        if not r["given"]:
            lines.append(
                f"| {r['measure']} | {r['unit']} | not in the logs | "
                f"{r['model']['mean']:.3f} | | | |"
            )
            continue
        lines.append(
            f"| {r['measure']} | {r['unit']} | {r['logs']['mean']:.3f} [{r['logs']['low']:.3f}, "
            f"{r['logs']['high']:.3f}] | {r['model']['mean']:.3f} [{r['model']['low']:.3f}, "
            f"{r['model']['high']:.3f}] | {significance.format_p(r['p'], 'nan')} | "
            f"{significance.format_p(r['holm_p'], 'nan')} | {'yes' if r['agree'] else '**no**'} |"
        )
    blind = [d["dimension"] for d in c["dimensions"] if not d["identified"]]
    lines += [
        "",
        "Style dimensions the logs identify (moving one across its range changes a measure by more "
        "than the logs' CI): "
        + ", ".join(
            f"`{d['dimension']}` ({', '.join(d['moves'])})"
            for d in c["dimensions"]
            if d["identified"]
        ),
        "",
        "Not identified by these logs: "
        + (", ".join(f"`{b}`" for b in blind) if blind else "none"),
        "",
        "| style dimension | fitted |",
        "| --- | --- |",
    ]
    lines += [
        f"| `{k}` | {v} |" for k, v in style_dict(result["fit"]["style"]).items() if k != "team"
    ]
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
            low, high = (
                (m["low"] / base, m["high"] / base)
                if math.isfinite(m["low"])
                else (m["mean"] / base,) * 2
            )
            ax.errorbar(
                i + dx,
                m["mean"] / base,
                yerr=[[m["mean"] / base - low], [high - m["mean"] / base]],
                fmt="o",
                color=colour,
                label=key if i == 0 else None,
            )
    ax.set_xticks(
        range(len(rows)),
        [r["measure"] + ("" if r["agree"] else " *") for r in rows],
        rotation=30,
        ha="right",
    )
    ax.axhline(np.sign(rows[0]["logs"]["mean"]) if rows else 1.0, color="grey", lw=0.5)
    ax.set_ylabel("mean / the logs' mean")
    ax.set_title(
        f"{checked['logs']} logs against the fitted style ({checked['matches']} matches); "
        "* disagree"
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)
