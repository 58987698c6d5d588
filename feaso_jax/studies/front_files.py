"""The files of a multi-objective run's raced front (``studies.front``): front.json read back,
front.md (every contestant's measures and difference to KKBase) and front.csv (the same with each
strategy's parameters), for `feaso pick` and the run directory."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from feaso_jax.engine.measures import describe
from feaso_jax.studies import significance
from feaso_jax.studies.front import MEASURED, measured


def load(path) -> dict:
    """The front record of a run directory (its front.json) or of a front.json file; a
    ``UserError`` with one line when there is none or it cannot be read."""
    import json

    from feaso_jax import userfiles
    from feaso_jax.errors import UserError

    path = Path(path)
    file = path / "front.json" if path.is_dir() else path
    if path.is_dir() and not file.exists():
        raise UserError(
            f"{path} has no front.json: it is not a finished multi-objective run (ea.algorithm = "
            '"nsga2")'
        )
    try:
        record = json.loads(userfiles.read_text(file, "front file", UserError))
        if (
            not isinstance(record, dict)
            or not isinstance(record["contestants"], list)
            or not record["contestants"]
        ):
            raise ValueError
        for row in record["contestants"]:
            if not isinstance(row["strategy"], list) or not all(
                isinstance(row["measures"][m]["mean"], (int, float)) for m in MEASURED
            ):
                raise ValueError
        if not isinstance(record["home"], str):
            raise ValueError
    except (ValueError, KeyError, TypeError):
        raise UserError(f"{file}: not a front file of `feaso evolve` (front.json)") from None
    return record


def markdown(record: dict) -> str:
    """The front race as Markdown: every contestant's measures and difference to KKBase."""
    n = record["contestants"][0]["measures"]["goals_against"]["n"]
    reported = measured(record["objectives"])
    lines = [
        f"# Front of {len(record['contestants']) - 1} strategies against "
        f"{', '.join(record['opponents'])}",
        "",
        f"Objectives: {', '.join(record['objectives'])}. Re-measured on {n} fresh matches of "
        f"{record['seconds']:g} s per contestant (the run did not select on them); KKBase plays "
        "the same matches.",
        "",
        "| contestant | on the front | " + " | ".join(describe(m) for m in reported) + " |",
        "| --- | --- |" + " --- |" * len(reported),
    ]
    for row in record["contestants"]:
        cells = []
        for m in reported:
            x, v = row["measures"][m], row["versus_kkbase"]
            cells.append(
                f"{x['mean']:.3f}"
                + (
                    ""
                    if v is None
                    else f" ({v[m]['mean_difference']:+.3f}, "
                    f"p {significance.format_p(v[m]['paired']['p'], 'nan')})"
                )
            )
        lines.append(
            f"| {row['name']} | {'yes' if row['on_front'] else ''} | " + " | ".join(cells) + " |"
        )
    hv, p = record["hypervolume"], record["pick"]
    lines += [
        "",
        "Differences to KKBase in brackets, with the paired t-test's p.",
        "",
        f"Hypervolume of the raced front over KKBase's point: **{hv['value']:.4f}** "
        f"({len(hv['front'])} strategies; 0 when no strategy dominates KKBase).",
        "",
        f"Picked: **{p['name']}**, {p['rule']} (chosen on these matches: `feaso benchmark` "
        "measures it afresh).",
        "",
    ]
    return "\n".join(lines)


def csv_text(record: dict, space) -> str:
    """front.csv: one row per contestant: its measures (mean, CI, difference to KKBase, p) and
    its strategy's parameters."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    head, reported = ["name", "on_front", "picked"], measured(record["objectives"])
    for m in reported:
        head += [m, f"{m}_low", f"{m}_high", f"{m}_difference", f"{m}_p"]
    w.writerow(head + list(space.names))
    for i, row in enumerate(record["contestants"]):
        cells = [row["name"], int(row["on_front"]), int(i == record["pick"]["index"])]
        for m in reported:
            x, v = row["measures"][m], (row["versus_kkbase"] or {}).get(m)
            cells += [
                f"{x['mean']:.6g}",
                f"{x['low']:.6g}",
                f"{x['high']:.6g}",
                "" if v is None else f"{v['mean_difference']:.6g}",
                "" if v is None else f"{v['paired']['p']:.3g}",
            ]
        w.writerow(cells + [f"{v:.6g}" for v in row["strategy"]])
    return buf.getvalue()
