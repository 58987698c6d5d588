"""The answer of a multi-objective run: its front re-measured on fresh matches, its hypervolume
over KKBase's point, and one strategy of it picked by a rule (docs/multi-objective.md).

A run's objectives are pooled estimates of the matches the optimizer selected on, so a front
read from its population is optimistic. ``race_front`` plays KKBase and every member of the
final population's first front on the same fresh matches (``FRONT_STREAM``: common keys, one
batch per contestant, each kept in a progress file as it finishes, so a stopped race goes on
where it stopped), and reports each contestant's measures (``MEASURED``) with their confidence
intervals and paired differences to KKBase. The raced front is the contestants no other
contestant dominates on the raced means of the run's objectives; its hypervolume over KKBase's
raced point (``ea.pareto.hypervolume``) is the area of the objective space the run gained.

``pick`` chooses one contestant by a constraint and an aim ("concede no more than KKBase,
score the most"): the default is the best goal difference among those whose goals against are
no worse than KKBase's, overall and against every opponent that a goals-against objective of
the run names ("goals_against@wings"). The pick is chosen on the same matches it reports, so its
difference to KKBase has a winner's curse: ``feaso benchmark`` on fresh matches measures it.
"""

from __future__ import annotations

import csv
import io
import warnings
from pathlib import Path

import jax
import numpy as np

from feaso_jax import files
from feaso_jax.ea import pareto
from feaso_jax.engine.measures import FRONT_MEASURES, describe, measure_of, split_objective
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.pfem import Arena
from feaso_jax.studies import significance
from feaso_jax.studies.race import play_common

FRONT_STREAM = 0xF407_0000
"""First index of the front race's match keys (seed, FRONT_STREAM, 0, opponent, i): above any
generation number, apart from the race's and the confirmation's streams."""
MEASURED = FRONT_MEASURES
"""What the front race reports per contestant (``engine.measures.MEASURES``), each a mean per match,
and the run's objectives besides (``measured``)."""
DEFAULT_AIM = "goal_difference"


def contestants(
    state, space, objectives: tuple[str, ...], start=(), start_name: str = ""
) -> tuple[np.ndarray, list[str]]:
    """KKBase; a warm-started run's ``start`` (its vector, named ``start_name``): the strategy the
    run set out to improve, so that the race says whether it did and the pick can keep it; then
    the final population's first front by its pooled ``objectives``, distinct, in the order of
    the first objective (best first), each named with its estimates in the run."""
    pop = np.asarray(jax.device_get(state.population), np.float32)
    obj = np.asarray(jax.device_get(state.objectives), np.float64)
    seed = np.asarray(space.x_seed, np.float32)
    strategies, names, seen = [seed], ["KKBase"], {seed.tobytes()}
    start = np.asarray(start, np.float32)
    if start.size and start.tobytes() not in seen:
        seen.add(start.tobytes())
        strategies.append(start)
        names.append(f"start ({start_name or 'the warm start'})")
    members = np.flatnonzero(pareto.front_mask(obj))
    for i in members[np.argsort(-obj[members, 0], kind="stable")]:
        if pop[i].tobytes() not in seen:
            seen.add(pop[i].tobytes())
            strategies.append(pop[i])
            names.append(
                f"front #{len(names)} ("
                + ", ".join(
                    f"{o.replace('_', ' ')} {_signed(o, v) + 0.0:.3f}"
                    for o, v in zip(objectives, obj[i])
                )
                + " in the run)"
            )
    return np.stack(strategies), names


def measured(objectives) -> tuple[str, ...]:
    """The measures a front race of a run with these ``objectives`` reports: ``MEASURED``, then any
    objective not among them (one restricted to an opponent: over its matches against it)."""
    return MEASURED + tuple(o for o in objectives if o not in MEASURED)


def default_no_worse(objectives) -> tuple[str, ...]:
    """The default pick's constraints: goals against, and every goals-against objective of the
    run restricted to one opponent."""
    return ("goals_against",) + tuple(
        o for o in objectives if split_objective(o)[0] == "goals_against" and split_objective(o)[1]
    )


def _column_values(arena: Arena, got: dict, measure: str) -> list:
    """One contestant's matches of ``measure`` from ``play_common``'s (1, columns, matches): all
    of them, or those against the opponent it is restricted to."""
    base, opponent = split_objective(measure)
    if not opponent:
        return got[base][0].reshape(-1).tolist()
    return got[base][0, list(arena.opponent_names).index(opponent)].tolist()


def _identity(arena: Arena, strategies, names, objectives, matches, seed, params) -> str:
    return files.identity(
        strategies,
        [
            arena.home.name,
            list(arena.opponent_names),
            arena.styles,
            arena.seconds,
            repr(arena.engine.params),
            names,
            list(objectives),
            list(measured(objectives)),
            matches,
            seed,
            repr(params),
            "front",
        ],
    )


def race_front(
    arena: Arena,
    strategies,
    names: list[str],
    objectives: tuple[str, ...],
    matches: int,
    seed: int,
    params: FitnessParams,
    progress: Path | None = None,
    writes: bool = True,
    on_contestant=None,
    aim: str = DEFAULT_AIM,
) -> dict:
    """Play ``strategies`` (k, d; row 0 KKBase) on ``matches`` common fresh matches per opponent
    column of ``arena`` and return the JSON-able record (module doc), picked with ``aim``
    (``pick``). ``on_contestant(i, k)`` is called before each contestant plays; ``progress``: a
    file to go on from and (``writes``) to keep each finished contestant's matches in."""
    strategies = np.asarray(strategies, np.float32)
    if not np.array_equal(strategies[0], np.asarray(arena.home.space.x_seed, np.float32)):
        raise ValueError(
            "row 0 of a front race must be the home team's seed (KKBase), the reference"
        )
    identity = _identity(arena, strategies, names, objectives, matches, seed, params)
    reported = measured(objectives)
    base = tuple(dict.fromkeys(split_objective(m)[0] for m in reported))  # the measures played
    played = _load(progress, identity, reported)
    for i in range(len(strategies)):
        if i < len(played):
            continue
        if on_contestant is not None:
            on_contestant(i, len(strategies))
        got = play_common(
            arena, strategies[i : i + 1], matches, FRONT_STREAM, 0, seed, params, base
        )
        played.append({m: _column_values(arena, got, m) for m in reported})
        if progress is not None and writes:
            files.keep(progress, identity, {"played": played})
    return _record(arena, strategies, names, objectives, matches, seed, played, aim)


def _load(progress: Path | None, identity: str, reported) -> list:
    if progress is None:
        return []
    try:
        saved = files.kept(Path(progress), identity)
        return [] if saved is None else [{m: list(p[m]) for m in reported} for p in saved["played"]]
    except (ValueError, KeyError, TypeError) as e:
        warnings.warn(
            f"{progress} is unreadable ({type(e).__name__}); the front race starts again",
            stacklevel=2,
        )
        return []


def _signed(measure: str, value):
    return measure_of(measure).maximised(np.asarray(value))


def _record(arena, strategies, names, objectives, matches, seed, played, aim) -> dict:
    reported = measured(objectives)
    per = [{m: np.asarray(p[m], np.float64) for m in reported} for p in played]
    means = np.array([[_signed(o, per[i][o].mean()) for o in objectives] for i in range(len(per))])
    on_front = pareto.front_mask(means)
    rows = []
    for i, name in enumerate(names):
        rows.append(
            {
                "name": name,
                "strategy": strategies[i].tolist(),
                "on_front": bool(on_front[i]),
                "measures": {m: significance.mean_ci(per[i][m]) for m in reported},
                "versus_kkbase": {m: significance.compare(per[i][m], per[0][m]) for m in reported}
                if i
                else None,
            }
        )
    front = [i for i in range(len(names)) if on_front[i] and i]
    record = {
        "home": arena.home.name,
        "objectives": list(objectives),
        "opponents": list(arena.opponent_names),
        "styles": arena.styles,
        "seconds": arena.seconds,
        "seed": seed,
        "matches_per_opponent": matches,
        "matches_played": int(len(names) * arena.columns * matches),
        "contestants": rows,
        "hypervolume": {
            "reference": "KKBase",
            "value": pareto.hypervolume(means[front], means[0]) if front else 0.0,
            "front": [names[i] for i in front],
        },
    }
    record["aim"] = aim
    record["pick"] = pick(record)
    return record


def pick(record: dict, aim: str | None = None, no_worse=None, weights: dict | None = None) -> dict:
    """The contestant of a front race ``record`` that the rule chooses: among those whose mean of
    every ``no_worse`` measure (default ``default_no_worse``) is no worse than KKBase's (at most
    for goals against, at least for the others), the best mean of ``aim`` (default the run's
    own, ``race.front_aim``; or, given ``weights`` {measure: weight}, the best weighted sum of
    means, each measure in its own sense). KKBase always qualifies, so there is always an answer.
    Returns {"index", "name", "rule", "strategy"}; a measure the race did not report is a
    ``ValueError``."""
    aim = record.get("aim", DEFAULT_AIM) if aim is None else aim
    no_worse = default_no_worse(record["objectives"]) if no_worse is None else no_worse
    known = measured(record["objectives"])
    for m in [aim, *no_worse, *(weights or {})]:
        if m not in known:
            raise ValueError(f"unknown measure {m!r} (choose from {', '.join(known)})")
    rows = record["contestants"]
    mean = lambda i, m: float(_signed(m, rows[i]["measures"][m]["mean"]))
    ok = [i for i in range(len(rows)) if all(mean(i, m) >= mean(0, m) for m in no_worse)]
    score = (
        (lambda i: sum(w * mean(i, m) for m, w in weights.items()))
        if weights
        else (lambda i: mean(i, aim))
    )
    best = max(ok, key=lambda i: (score(i), -i))
    aim_text = (
        ("the largest " + " + ".join(f"{w:g} x {m}" for m, w in weights.items()))
        if weights
        else f"the best {aim}"
    )
    rule = aim_text + (f" with {', '.join(no_worse)} no worse than KKBase's" if no_worse else "")
    return {
        "index": best,
        "name": rows[best]["name"],
        "rule": rule,
        "strategy": rows[best]["strategy"],
    }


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
