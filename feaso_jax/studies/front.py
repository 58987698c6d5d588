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
the run names ("goals_against@wings"). A warm-started run's start can be guarded
(``race.replace_start_p``): where it qualifies, another contestant replaces it only by beating it
on the aim with a paired test that Holm's correction over every other contestant keeps below that
level, so that a margin the race cannot tell from noise never replaces the strategy the run set
out to improve. The pick is chosen on the same matches it reports, so its difference to KKBase
has a winner's curse: ``feaso benchmark`` on fresh matches measures it.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import jax
import numpy as np

from feaso_jax import files
from feaso_jax.ea import pareto
from feaso_jax.engine.measures import FRONT_MEASURES, measure_of, split_objective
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
START = "start ("
"""How the name of a warm-started run's start among the contestants begins."""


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
        names.append(f"{START}{start_name or 'the warm start'})")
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
    replace_start_p: float = 1.0,
) -> dict:
    """Play ``strategies`` (k, d; row 0 KKBase) on ``matches`` common fresh matches per opponent
    column of ``arena`` and return the JSON-able record (module doc), picked with ``aim`` and
    the start's guard ``replace_start_p`` (``pick``). ``on_contestant(i, k)`` is called before
    each contestant plays; ``progress``: a file to go on from and (``writes``) to keep each
    finished contestant's matches in."""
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
    return _record(
        arena, strategies, names, objectives, matches, seed, played, aim, replace_start_p
    )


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


def _record(
    arena, strategies, names, objectives, matches, seed, played, aim, replace_start_p
) -> dict:
    reported = measured(objectives)
    per = [{m: np.asarray(p[m], np.float64) for m in reported} for p in played]
    means = np.array([[_signed(o, per[i][o].mean()) for o in objectives] for i in range(len(per))])
    on_front = pareto.front_mask(means)
    start = next((i for i, name in enumerate(names) if name.startswith(START)), None)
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
                "versus_start": {
                    m: significance.compare(per[i][m], per[start][m]) for m in reported
                }
                if start is not None and i != start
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
    record.update(aim=aim, start=start, replace_start_p=replace_start_p)
    record["pick"] = pick(record)
    return record


def pick(
    record: dict,
    aim: str | None = None,
    no_worse=None,
    weights: dict | None = None,
    replace_start_p: float | None = None,
) -> dict:
    """The contestant of a front race ``record`` that the rule chooses: among those whose mean of
    every ``no_worse`` measure (default ``default_no_worse``) is no worse than KKBase's (at most
    for goals against, at least for the others), the best mean of ``aim`` (default the run's
    own, ``race.front_aim``; or, given ``weights`` {measure: weight}, the best weighted sum of
    means, each measure in its own sense). KKBase always qualifies, so there is always an answer.
    Where the record has a start that qualifies and ``replace_start_p`` (default the run's
    ``race.replace_start_p``) is below 1, only the start and the contestants that beat it on
    ``aim`` with a Holm-adjusted paired p below that level qualify (``beats_start``).
    Returns {"index", "name", "rule", "strategy"}; a measure the race did not report, or weights
    with a guarded start (the guard tests one measure), is a ``ValueError``."""
    aim = record.get("aim", DEFAULT_AIM) if aim is None else aim
    level = record.get("replace_start_p", 1.0) if replace_start_p is None else replace_start_p
    no_worse = default_no_worse(record["objectives"]) if no_worse is None else no_worse
    known = measured(record["objectives"])
    for m in [aim, *no_worse, *(weights or {})]:
        if m not in known:
            raise ValueError(f"unknown measure {m!r} (choose from {', '.join(known)})")
    rows = record["contestants"]
    mean = lambda i, m: float(_signed(m, rows[i]["measures"][m]["mean"]))
    ok = [i for i in range(len(rows)) if all(mean(i, m) >= mean(0, m) for m in no_worse)]
    start = record.get("start")
    guarded = start in ok and level < 1.0
    if guarded:
        if weights:
            raise ValueError(
                "the start's guard (race.replace_start_p) tests one aim: give a replace-start "
                "p of 1 with weights"
            )
        beats = beats_start(record, aim, level)
        ok = [i for i in ok if i == start or i in beats]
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
    if guarded:
        rule += (
            f"; another than {rows[start]['name']} only where it beats it on {aim} with Holm "
            f"p < {level:g}"
        )
    return {
        "index": best,
        "name": rows[best]["name"],
        "rule": rule,
        "strategy": rows[best]["strategy"],
    }


def beats_start(record: dict, aim: str, level: float) -> list[int]:
    """The contestants of a front ``record`` whose mean of ``aim`` is better than its start's with
    a paired t-test p (two-sided, on the race's common matches) that Holm's correction over all
    contestants but the start keeps below ``level``; a p that cannot be computed (NaN, or null in
    a front.json) counts as 1."""
    others = [i for i, row in enumerate(record["contestants"]) if row["versus_start"] is not None]
    tests = [record["contestants"][i]["versus_start"][aim] for i in others]
    p = [t["paired"]["p"] for t in tests]
    adjusted = significance.holm([x if x is not None and np.isfinite(x) else 1.0 for x in p])
    return [
        i
        for i, t, q in zip(others, tests, adjusted)
        if q < level and _signed(aim, t["mean_difference"]) > 0
    ]
