"""A finished sweep's summary: one row per cell (setting x seed), one per setting (mean and
spread over seeds), as summary.csv, summary.md, summary.json and a plot per swept axis.

Two views of each run's result sit side by side. The EA's own: the final best-so-far (BSF, a
PFEM aggregate) and KKBase scored by the same evaluation at generation 0. And the fresh
re-evaluation: the best strategy and KKBase on the same new matches, whose mean difference in
fitness per match (the *gain*) is an unbiased estimate of how much better the evolved
strategy is. A BSF far above KKBase with a gain near zero is the winner's curse of a noisy
fitness, not progress.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from feaso_jax.files import atomic_write, finite
from feaso_jax.studies import significance
from feaso_jax.studies.run_dir import state_summary
from feaso_jax.teams.strategy import strategy_dict

CELL_FIELDS = (
    "setting",
    "seed",
    "generations",
    "matches",
    "bsf",
    "asf",
    "kkbase",
    "device_seconds",
    "fresh_matches",
    "fresh_fitness",
    "fresh_kkbase_fitness",
    "gain",
    "gain_low",
    "gain_high",
    "fresh_goals_against",
    "fresh_kkbase_goals_against",
)
"""summary.csv's columns after the setting's axis values (``fresh_*``: the re-evaluation)."""


def cell_row(sw, cell, fresh: dict | None, confidence: float = 0.95) -> dict:
    s = state_summary(cell.run.state)
    row = {
        "setting": cell.setting.name,
        **sw.values(cell.setting),
        "seed": cell.seed,
        "generations": s["generation"],
        "matches": s["matches"],
        "bsf": s["bsf"],
        "asf": s["asf"],
        "kkbase": s["kkbase"],
        "device_seconds": cell.seconds,
        "best": strategy_dict(np.asarray(cell.run.state.history.best), cell.run.home),
    }
    if fresh is not None:
        best, base = fresh["best"], fresh["kkbase"]
        gain = significance.mean_ci(best["fitness"] - base["fitness"], confidence)
        row.update(
            {
                "fresh_matches": int(best["fitness"].size),
                "fresh_fitness": float(best["fitness"].mean()),
                "fresh_kkbase_fitness": float(base["fitness"].mean()),
                "gain": gain["mean"],
                "gain_low": gain["low"],
                "gain_high": gain["high"],
                "fresh_goals_against": float(best["goals_against"].mean()),
                "fresh_kkbase_goals_against": float(base["goals_against"].mean()),
            }
        )
    return row


def setting_rows(sw, rows: list[dict], confidence: float = 0.95) -> list[dict]:
    """Per setting: each measure's mean, sd and t CI over the seeds (``significance.mean_ci``)."""
    out = []
    for setting in sw.settings:
        mine = [r for r in rows if r["setting"] == setting.name]
        agg = {
            "setting": setting.name,
            **sw.values(setting),
            "runs": len(mine),
            "matches_per_run": mine[0]["matches"],
        }
        for m in (
            "bsf",
            "asf",
            "kkbase",
            "device_seconds",
            "fresh_fitness",
            "gain",
            "fresh_goals_against",
            "fresh_kkbase_goals_against",
        ):
            if m in mine[0]:
                agg[m] = significance.mean_ci([r[m] for r in mine], confidence)
        out.append(agg)
    return out


def _csv(rows: list[dict], fields: list[str]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(
            {
                k: (
                    f"{v:.6g}"
                    if isinstance(v, float)
                    else _fmt_value(v)
                    if isinstance(v, tuple)
                    else v
                )
                for k, v in r.items()
            }
        )
    return buf.getvalue()


def _pm(ci: dict, digits=3) -> str:
    if ci["n"] < 2:
        return f"{ci['mean']:.{digits}f}"
    return f"{ci['mean']:.{digits}f} ± {ci['sd']:.{digits}f}"


def markdown(sw, settings: list[dict], wall_seconds: float, device: str) -> str:
    axes = [a.name for a in sw.axes]
    fresh = "gain" in settings[0]
    head = ["setting", *axes, "runs", "matches per run", "final BSF (EA)", "KKBase (EA)"]
    if fresh:
        head += ["fresh fitness of the best", "gain over KKBase [CI]", "goals against per match"]
    head += ["device s per run"]
    lines = [
        f"# Sweep {sw.source}",
        "",
        f"{len(sw.settings)} settings ({sw.design.replace('_', ' ')}) x {len(sw.seeds)} seeds, on "
        f"{device}, {wall_seconds:.0f} s of wall time in the last `feaso sweep` call. Means ± sd "
        "over the seeds.",
    ]
    if fresh:
        lines.append(
            f"Fresh: each run's best and KKBase on the same {sw.reevaluate_matches} new matches "
            "per opponent; the gain is their mean difference in fitness per match, with a t CI "
            "over the seeds."
        )
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in settings:
        cells = [
            r["setting"],
            *(_fmt_value(r[a]) for a in axes),
            str(r["runs"]),
            str(r["matches_per_run"]),
            _pm(r["bsf"]),
            _pm(r["kkbase"]),
        ]
        if fresh:
            g = r["gain"]
            ci = f" [{g['low']:+.3f}, {g['high']:+.3f}]" if g["n"] >= 2 else ""
            cells += [
                _pm(r["fresh_fitness"]),
                f"{g['mean']:+.3f}{ci}",
                f"{r['fresh_goals_against']['mean']:.2f} (KKBase "
                f"{r['fresh_kkbase_goals_against']['mean']:.2f})",
            ]
        cells.append(f"{r['device_seconds']['mean']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fmt_value(v) -> str:
    return f"{v:g}" if isinstance(v, float) else "+".join(v) if isinstance(v, tuple) else str(v)


def axis_lines(sw, axis, rows: list[dict]) -> list[dict]:
    """The points of ``axis``'s plot: one line per setting of the other axes (``grid``), or the
    axis's own settings and the base (``one_at_a_time``); each point holds its per-seed values."""
    others = [a for a in sw.axes if a is not axis]
    base_values = sw.values(sw.settings[0]) if sw.design == "one_at_a_time" else None
    lines = {}
    for setting in sw.settings:
        values = sw.values(setting)
        rest = tuple((a.name, values[a.name]) for a in others)
        if base_values is not None and any(values[a.name] != base_values[a.name] for a in others):
            continue
        mine = [r for r in rows if r["setting"] == setting.name]
        point = {
            "x": values[axis.name],
            "bsf": [r["bsf"] for r in mine],
            "kkbase": [r["kkbase"] for r in mine],
            "gain": [r["gain"] for r in mine] if "gain" in mine[0] else None,
        }
        lines.setdefault(rest, []).append(point)
    return [
        {"label": ", ".join(f"{k}={_fmt_value(v)}" for k, v in rest), "points": pts}
        for rest, pts in lines.items()
    ]


def write(root: Path, sw, cells, fresh: dict, wall_seconds: float, device: str) -> list[Path]:
    """summary.csv, summary.md, summary.json and plots/<axis>.png into the sweep directory."""
    from feaso_jax.studies.figures import optional
    from feaso_jax.studies.report_plots import sweep_axis_figure

    root = Path(root)
    rows = [cell_row(sw, c, fresh.get(str(c.path))) for c in cells]
    settings = setting_rows(sw, rows)
    axes = [a.name for a in sw.axes]
    fields = ["setting", *axes, *(f for f in CELL_FIELDS[1:] if f in rows[0])]
    atomic_write(root / "summary.csv", _csv(rows, fields))
    atomic_write(root / "summary.md", markdown(sw, settings, wall_seconds, device))
    summary = {
        "source": sw.source,
        "design": sw.design,
        "seeds": list(sw.seeds),
        "axes": axes,
        "device": device,
        "wall_seconds": wall_seconds,
        "reevaluate_matches": sw.reevaluate_matches,
        "settings": settings,
        "cells": rows,
    }
    atomic_write(root / "summary.json", json.dumps(finite(summary), indent=1) + "\n")
    (root / "plots").mkdir(exist_ok=True)
    drawn = [
        optional(
            sweep_axis_figure, a.name, axis_lines(sw, a, rows), root / "plots" / f"{a.name}.png"
        )
        for a in sw.axes
    ]
    plots = [p for p in drawn if p is not None]
    return [root / "summary.csv", root / "summary.md", root / "summary.json", *plots]
