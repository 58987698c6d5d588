"""Scouting's parameter recovery (docs/scouting.md): styles drawn from the attack-style space,
each measured on simulated logs, fitted back by ``scout_fit.fit`` and checked by ``scout.check``
as a scouted team is, beside the true style's own check (the ceiling of the test). It says how
well the logs' measures pin a style down, and which dimensions they cannot identify.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from feaso_jax.logs import play_style
from feaso_jax.studies import scout
from feaso_jax.studies.scout_fit import SCOUT_STREAM, FitSettings, fit, reference_table, simulate
from feaso_jax.teams.styles import SPACE


def agree_over_the_study(ps: list[dict], confidence: float = 0.95) -> int:
    """The points whose every measure agrees when Holm's correction runs over every measure of
    every point: the family of the claim "all the points agree", where the per-point test
    (``scout.check``: Holm over one point's measures) lets about one point in twenty of a perfect
    fit fail."""
    flat = [(i, v) for i, p in enumerate(ps) for v in p.values()]
    adjusted = scout.holm_over_finite([v for _, v in flat])
    failed = {i for (i, _), a in zip(flat, adjusted) if not scout.agrees(a, confidence)}
    return len(ps) - len(failed)


def recovery(
    engine,
    points: int,
    logs: int,
    fs: FitSettings = FitSettings(),
    seed: int = 0,
    on_point=None,
    only=None,
    done=(),
) -> dict:
    """Parameter recovery: ``points`` styles drawn uniformly from the box, each measured on ``logs``
    simulated matches of ``fs.seconds`` against ``fs.homes`` (the logs: an engine match and its
    SimSpark log give the same measures), fitted back (``fit``, one reference table for all) and
    checked (``check``). The true style is checked against its own logs too, on the same fresh
    keys: how often the truth itself agrees is the ceiling of the test. Returns per point the
    true and the fitted style, the distance, the measures that agree (fitted and true) and the
    dimensions the logs cannot identify and each measure's Welch p, and over the points how often
    each measure agrees and each dimension is identified, and how many points agree in every
    measure, per point and over the whole study (``agree_over_the_study``). ``only``: the
    indices of the points to measure (the others drawn but skipped, so that a study can be split
    between machines or a point measured again); each row names its ``point``. ``done``: rows of
    this study measured before (those ``on_point(point, row)`` was given by a run that stopped),
    kept and not measured again."""
    if only is not None and not set(only) <= set(range(points)):
        raise ValueError(f"points to measure must be in [0, {points}), got {sorted(set(only))}")
    truth = np.asarray(
        SPACE.random(jax.random.fold_in(jax.random.PRNGKey(seed), SCOUT_STREAM), points)
    )
    wanted = range(points) if only is None else sorted(set(only))
    kept = {r["point"]: r for r in done if r["point"] in wanted}
    rows, table = [], None
    for p in wanted:
        if p in kept:
            rows.append(kept[p])
            continue
        if table is None:  # one table for every point, built only if a point is to be measured
            table = reference_table(engine, fs, seed + 10_000)
        measured = simulate(engine, truth[p][None], logs, fs.seconds, seed, 8 + p, 0, fs.homes)[0]
        fitted = fit(engine, measured, fs, seed + 1 + p, table)
        c = scout.check(engine, measured, fitted["style"], fs, seed + 1 + p)
        own = scout.agreement(engine, measured, truth[p], fs, seed + 1 + p)
        given = [r for r in c["measures"] if r["given"]]
        rows.append(
            {
                "point": p,
                "true": dict(zip(SPACE.names, truth[p].tolist())),
                "fitted": dict(zip(SPACE.names, fitted["style"].tolist())),
                "distance": fitted["distance"],
                "agree": [r["measure"] for r in given if r["agree"]],
                "disagree": [r["measure"] for r in given if not r["agree"]],
                "true_disagree": [r["measure"] for r in own if r["given"] and not r["agree"]],
                "not_identified": [d["dimension"] for d in c["dimensions"] if not d["identified"]],
                "p": {r["measure"]: r["p"] for r in given},
                "true_p": {r["measure"]: r["p"] for r in own if r["given"]},
            }
        )
        if on_point is not None:
            on_point(p, rows[-1])
    return {
        "points": points,
        "logs": logs,
        "settings": dataclasses.asdict(fs),
        "seed": seed,
        "only": None if only is None else sorted(set(only)),
        "rows": rows,
        "agree_share": {
            m: float(np.mean([m in r["agree"] for r in rows])) for m in play_style.MEASURES
        },
        "all_agree": int(sum(not r["disagree"] for r in rows)),
        "true_all_agree": int(sum(not r["true_disagree"] for r in rows)),
        "all_agree_study": agree_over_the_study([r["p"] for r in rows]),
        "true_all_agree_study": agree_over_the_study([r["true_p"] for r in rows]),
        "identified_share": {
            d: float(np.mean([d not in r["not_identified"] for r in rows])) for d in SPACE.names
        },
    }
