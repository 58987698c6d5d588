"""The benchmark's files: ``benchmark.json``, ``benchmark.md`` (laid out like the paper's Tables
10-14), ``benchmark.csv`` (one row per opponent and team), ``matches.csv`` (every match) and
``benchmark.png`` (bars with confidence intervals); with fresh styles (``--styles``) also
``styles.csv`` (one row per style: its vector, both teams' goals against and for, the paired
test) and ``styles.png`` (the styles on the dimensions that matter).

They are written into a temporary directory renamed into place at the end, so a benchmark
directory is complete or absent (docs/design.md §11).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from feaso_jax import files
from feaso_jax.engine.measures import MEASURES
from feaso_jax.files import finite
from feaso_jax.studies.benchmark import HOME_TEAMS, POWER
from feaso_jax.studies.figures import optional
from feaso_jax.studies.report_plots import benchmark_figure, generalisation_figure
from feaso_jax.studies.significance import format_p

ROW_LABELS = {
    "goals_against": "goals against per match",
    "first_goal_against_s": "time of the first goal against (s)",
    "possession_against": "% of ball possession against",
    "out_of_danger": "out-of-danger ratio",
    "fitness": "fitness f(x)",
    "goals_for": "goals for per match",
    "goal_difference": "goal difference per match",
    "points": "points per match (3 / 1 / 0)",
}
PERCENT = {"possession_against"}


def _num(x, digits=2):
    return (
        "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"
    )


def _cell(s: dict, scale=1.0, digits=2) -> str:
    if s["n"] == 0:
        return "–"
    ci = (
        ""
        if not math.isfinite(s["low"])
        else f" [{_num(scale * s['low'], digits)}, {_num(scale * s['high'], digits)}]"
    )
    return f"{_num(scale * s['mean'], digits)}{ci}"


def format_needed(n) -> str:
    """A number of matches needed: '∞' where the teams did not differ at all, '–' unknown."""
    if n is None or math.isnan(n):
        return "–"
    return "∞" if math.isinf(n) else str(int(n))


def markdown(result: dict) -> str:
    """Tables 10-14's layout: measures by rows and home teams by columns for each opponent,
    then Table 11's tests of each comparison, decided by the Holm-corrected paired p."""
    cfg = result["config"]
    conf = round(100 * cfg["confidence"])
    tests = sum(len(t["comparisons"]) for t in result["tables"])
    out = [
        f"# Benchmark of {result['strategy_path']}",
        "",
        f"{cfg['seconds']:g} s matches on {result['device']}; means per match with {conf} % "
        "confidence intervals; the three home teams play the same match seeds (seed "
        f"{cfg['seed']}). Tests are two-sided; 'significant' is the paired t-test's Holm-corrected "
        f"p < {cfg['alpha']:g}.",
    ]
    for t in result["tables"]:
        role = (
            "the training opponent (Tables 10-11)"
            if t["training"]
            else "another opponent (Tables 12-14)"
        )
        out += ["", f"## {t['opponent']}: {role}, {t['matches']} matches per team", ""]
        out += [
            "| performance measure | " + " | ".join(HOME_TEAMS) + " |",
            "| --- |" + " --- |" * len(HOME_TEAMS),
        ]
        out.append(
            "| goals against (total) | "
            + " | ".join(str(t["teams"][h]["goals_against_total"]) for h in HOME_TEAMS)
            + " |"
        )
        for m in MEASURES:
            scale, digits = (
                (100.0, 1) if m in PERCENT else (1.0, 1 if m == "first_goal_against_s" else 3)
            )
            cells = []
            for h in HOME_TEAMS:
                c = _cell(t["teams"][h][m], scale, digits)
                if m == "first_goal_against_s":
                    c += f" (in {t['teams'][h]['matches_with_goal_against']})"
                cells.append(c)
            out.append(f"| {ROW_LABELS[m]} | " + " | ".join(cells) + " |")
        out += [
            "",
            "| comparison | measure | difference [CI] | Welch t-test | paired t-test | Holm p | "
            "Cohen's d | paired d_z | matches needed | significant |",
            "|" + " --- |" * 10,
        ]
        for c in t["comparisons"]:
            diff = (
                f"{_num(c['mean_difference'], 3)} [{_num(c['difference_low'], 3)}, "
                f"{_num(c['difference_high'], 3)}]"
            )
            out.append(
                f"| {c['a']} vs {c['b']} | {c['measure'].replace('_', ' ')} | {diff} | p = "
                f"{format_p(c['welch']['p'])} | p = {format_p(c['paired']['p'])} | p = "
                f"{format_p(c['p_holm'])} | {_num(c['cohens_d'])} | {_num(c['paired_d'])} | "
                f"{format_needed(c['matches_needed'])} | {'yes' if c['significant'] else 'no'} |"
            )
        out += [
            "",
            f"Holm p: the paired p after Holm-Bonferroni step-down correction over all {tests} "
            "paired tests of this benchmark (every opponent, comparison and measure). Matches "
            f"needed: paired matches per team at which a paired t-test at {cfg['alpha']:g} sees "
            f"the observed difference with power {POWER:g}.",
        ]
        out += _trade_off(t)
    if "generalisation" in result:
        from feaso_jax.studies.generalisation import markdown as styles_markdown

        out += ["", styles_markdown(result["generalisation"], cfg["alpha"]).rstrip()]
    return "\n".join(out) + "\n"


def _trade_off(table: dict) -> list[str]:
    """A line where KKEvolved concedes significantly fewer goals than KKBase and also scores
    significantly fewer: the defence was bought with attack."""
    c = {(x["a"], x["b"], x["measure"]): x for x in table["comparisons"]}
    against, scored = (
        c.get(("KKEvolved", "KKBase", "goals_against")),
        c.get(("KKEvolved", "KKBase", "goals_for")),
    )
    if against and scored and scored["significant"] and scored["mean_difference"] < 0:
        how = (
            "concedes fewer goals but "
            if against["significant"] and against["mean_difference"] < 0
            else ""
        )
        return [
            "",
            f"Against {table['opponent']} KKEvolved {how}scores fewer goals than KKBase "
            f"({_num(scored['mean_difference'], 3)} per match, Holm p = "
            f"{format_p(scored['p_holm'])}): its defence costs it attack.",
        ]
    return []


def styles_csv(summary: dict) -> str:
    """One row per fresh style: its vector, each team's goals against and for, the paired test."""
    from feaso_jax.teams.styles import STYLES

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = list(STYLES.space.names)
    w.writerow(
        [
            "style",
            *names,
            "kkbase_goals_against",
            "evolved_goals_against",
            "difference",
            "low",
            "high",
            "p",
            "p_holm",
            "verdict",
            "kkbase_goals_for",
            "evolved_goals_for",
        ]
    )
    for j, r in enumerate(summary["per_style"]):
        ga, gf = r["goals_against"], r["goals_for"]
        w.writerow(
            [
                j,
                *(r["style"][n] for n in names),
                _csv(ga["kkbase"]),
                _csv(ga["evolved"]),
                _csv(ga["mean_difference"]),
                _csv(ga["difference_low"]),
                _csv(ga["difference_high"]),
                _csv(ga["paired"]["p"]),
                _csv(r["p_holm"]),
                r["verdict"],
                _csv(gf["kkbase"]),
                _csv(gf["evolved"]),
            ]
        )
    return buf.getvalue()


def summary_csv(result: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "opponent",
            "training",
            "team",
            "matches",
            "goals_against_total",
            "matches_with_goal_against",
        ]
        + [f"{m}_{k}" for m in MEASURES for k in ("mean", "low", "high")]
    )
    for t in result["tables"]:
        for h in HOME_TEAMS:
            r = t["teams"][h]
            w.writerow(
                [
                    t["opponent"],
                    int(t["training"]),
                    h,
                    t["matches"],
                    r["goals_against_total"],
                    r["matches_with_goal_against"],
                ]
                + [_csv(r[m][k]) for m in MEASURES for k in ("mean", "low", "high")]
            )
    return buf.getvalue()


def matches_csv(samples: dict) -> str:
    """Every match: opponent, match index (the same seed for the three teams), team, measures."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["opponent", "match", "team", *MEASURES])
    for opponent, teams in samples.items():
        for h in HOME_TEAMS:
            s = teams[h]
            for i in range(len(s["goals_against"])):
                w.writerow([opponent, i, h, *(_csv(s[m][i]) for m in MEASURES)])
    return buf.getvalue()


def _csv(x) -> str:
    x = float(x)
    return "" if not math.isfinite(x) else f"{x:.9g}"


FILES = (
    "benchmark.md",
    "benchmark.json",
    "benchmark.csv",
    "matches.csv",
    "benchmark.png",
    "styles.csv",
    "styles.png",
)
"""What ``write`` may put in a benchmark's directory: the figures only where matplotlib is
installed, the styles' files only for a generalisation benchmark."""


def write(out: Path, result: dict) -> Path:
    """Write the benchmark's files into ``out`` (which must not hold a benchmark) atomically."""
    out = Path(out)
    samples, style_samples = result.pop("samples"), result.pop("style_samples", None)
    with files.atomic_directory(out) as tmp:
        (tmp / "benchmark.json").write_text(json.dumps(finite(result), indent=1) + "\n")
        (tmp / "benchmark.md").write_text(markdown(result))
        (tmp / "benchmark.csv").write_text(summary_csv(result))
        (tmp / "matches.csv").write_text(matches_csv(samples))
        optional(benchmark_figure, result["tables"], tmp / "benchmark.png")
        if "generalisation" in result:
            (tmp / "styles.csv").write_text(styles_csv(result["generalisation"]))
            optional(generalisation_figure, result["generalisation"], tmp / "styles.png")
    result["samples"] = samples
    if style_samples is not None:
        result["style_samples"] = style_samples
    return out
