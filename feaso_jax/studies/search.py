"""The map of the strategy box: is there a better defence than KKBase, and how much better?

``feaso search`` samples the nine-distance box with a scrambled Sobol sequence (scipy.stats.qmc),
adds KKBase, and races all the points against each opponent on fresh common matches
(``studies.race``: successive halving, then the winner against KKBase on confirmation matches
the race did not select on). It answers, per opponent, with a paired confidence interval on the
fitness and on the goals against, and the number of matches per candidate a difference of that
size needs to be seen (a two-sided paired test at 5 % with 80 % power).

A search directory holds its settings (``search-setup.json``) and each opponent's race progress
(``race-progress-<i>.json``, kept after every round), so ``feaso search --resume DIR`` goes on
from the last finished round of a search that was stopped, and ends with the same answer.
``run`` claims and locks the directory, plays the search and writes its record, report and
figure there (search.json, search.md, search.png).
"""

from __future__ import annotations

import dataclasses
import json
import time
import warnings
from pathlib import Path
from typing import Callable

import jax
import numpy as np
from scipy.stats import qmc

from feaso_jax import files
from feaso_jax.config import Config, EvaluationConfig, RaceConfig, SearchTable, replace
from feaso_jax.engine.policy import StrategySpace
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.errors import UserError
from feaso_jax.evaluation.pfem import engine_for, make_arena, match_mesh
from feaso_jax.studies import provenance, race, run_dir, significance
from feaso_jax.studies.benchmark_report import format_needed
from feaso_jax.studies.figures import optional
from feaso_jax.studies.report_plots import search_figure
from feaso_jax.teams import home_team
from feaso_jax.teams.home import HOME


def sobol_points(space: StrategySpace, n: int, seed: int) -> np.ndarray:
    """``n`` scrambled Sobol points in the box of ``space`` (n, d)."""
    with warnings.catch_warnings():  # balance needs n a power of 2; any n is still a fine sample
        warnings.simplefilter("ignore", UserWarning)
        unit = qmc.Sobol(d=space.dim, scramble=True, seed=seed).random(n)
    return np.asarray(space.lower) + unit * (np.asarray(space.upper) - np.asarray(space.lower))


SETUP = "search-setup.json"
"""The settings of the search in a directory, for ``--resume``."""

FILES = ("search.md", "search.json", "search.png")
"""What a finished search writes in its directory: the report, the record, the figure."""

DEFAULTS = {f.name: f.default for f in dataclasses.fields(SearchTable)}
"""A search's settings (``feaso search``'s flags) and their defaults (``config.SearchTable``,
docs/config.md)."""


def checked(setup: dict, source: str) -> dict:
    """``setup`` if it holds exactly ``DEFAULTS``' settings, each of its type and in its range
    (a search directory's settings file edited by hand, or damaged), else a ``RunError``
    naming the field."""
    from feaso_jax.engine.params import PHYSICS
    from feaso_jax.teams import get_team, home_team

    if not isinstance(setup, dict) or set(setup) != set(DEFAULTS):
        raise run_dir.RunError(f"{source}: expected the settings {', '.join(DEFAULTS)}")

    def need(ok: bool, key: str, what: str):
        if not ok:
            raise run_dir.RunError(f"{source}: field {key!r}: {what}, got {setup[key]!r}")

    def count(key: str, lo: int, hi: int):
        v = setup[key]
        need(
            isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi,
            key,
            f"expected an integer in [{lo}, {hi}]",
        )

    for key, lo, hi in (
        ("points", 1, 10_000_000),
        ("matches", 2, 1_000_000),
        ("eta", 2, 100),
        ("confirm", 2, 1_000_000),
        ("seed", -(2**31), 2**31 - 1),
        ("batch_size", 0, 10_000_000),
    ):
        count(key, lo, hi)
    s = setup["seconds"]
    need(
        isinstance(s, (int, float)) and not isinstance(s, bool) and 0 < s <= 3600,
        "seconds",
        "expected seconds in (0, 3600]",
    )
    need(setup["physics"] in PHYSICS, "physics", f"expected one of {', '.join(PHYSICS)}")
    try:
        home_team(setup["home"]) if isinstance(setup["home"], str) else None
        need(isinstance(setup["home"], str), "home", "expected a team name")
        opponents = setup["opponents"]
        need(
            isinstance(opponents, (list, tuple))
            and opponents
            and all(isinstance(o, str) for o in opponents)
            and len(set(opponents)) == len(opponents),
            "opponents",
            "expected a list of distinct team names",
        )
        for o in opponents:
            get_team(o)
    except UserError as e:
        raise run_dir.RunError(f"{source}: {e}") from None
    return {**setup, "opponents": tuple(setup["opponents"]), "seconds": float(s)}


def create(out: Path, setup: dict):
    """Claim a fresh search directory for ``setup`` (its opponents a tuple, as ``open_existing``
    reads them; refusing a directory that holds a search or anything else) and return its lock,
    held while the search writes there."""
    out = Path(out)
    held = files.claim_locked(out, SETUP, lambda: open_existing(out) == setup, "search")
    files.atomic_write(out / SETUP, json.dumps(setup, indent=1) + "\n")
    return held


def open_existing(out: Path) -> dict:
    """The settings of the search in ``out`` (``feaso search --resume``)."""
    f = Path(out) / SETUP
    if not f.is_file():
        raise run_dir.RunError(f"{out}: not a search directory (no {SETUP})")
    try:
        setup = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as e:
        raise run_dir.RunError(f"{f} is unreadable: {type(e).__name__}") from None
    return checked(setup, str(f))


def search(
    engine,
    opponents,
    points: int,
    rc: RaceConfig,
    seconds: float,
    seed: int,
    penalty_fraction: float = 0.5,
    batch_size: int = 0,
    mesh=None,
    on_round=None,
    home: str = HOME.name,
    progress_dir: Path | None = None,
) -> dict:
    """Sobol ``points`` of the ``home`` team's strategy space and its seed (KKBase) raced against
    each opponent alone. Returns a JSON-able record with every opponent's race and its headline
    (difference, CI, p, matches needed). ``progress_dir``: where each race keeps its finished
    rounds and goes on from (``race-progress-<i>.json`` for the i-th opponent)."""
    space = home_team(home).space
    strategies = np.concatenate(
        [
            np.asarray(space.x_seed, np.float32)[None],
            sobol_points(space, points, seed).astype(np.float32),
        ]
    )
    names = ["KKBase"] + [f"sobol {i}" for i in range(points)]
    params = FitnessParams(penalty_fraction)
    out = {
        "home": home,
        "physics": engine.params.physics,
        "points": points,
        "seconds": seconds,
        "seed": seed,
        "races": {},
    }
    for i, opp in enumerate(opponents):
        cfg = EvaluationConfig(
            home=home,
            opponents=(opp,),
            match_seconds=seconds,
            penalty_fraction=penalty_fraction,
            batch_size=batch_size,
        )
        arena = make_arena(engine, cfg, mesh)
        result = race.race(
            arena,
            strategies,
            names,
            rc,
            seed,
            params,
            on_round=None if on_round is None else (lambda r, n, m, o=opp: on_round(o, r, n, m)),
            progress=None
            if progress_dir is None
            else Path(progress_dir) / f"race-progress-{i}.json",
        )
        f = result["confirmation"]["fitness"]
        g = result["confirmation"]["goals_against"]
        result["headline"] = {
            "winner": result["winner"]["name"],
            "fitness_difference": f["mean_difference"],
            "fitness_low": f["difference_low"],
            "fitness_high": f["difference_high"],
            "fitness_p": f["paired"]["p"],
            "goals_against_difference": g["mean_difference"],
            "goals_against_low": g["difference_low"],
            "goals_against_high": g["difference_high"],
            "goals_against_p": g["paired"]["p"],
            "matches": f["winner"]["n"],
            "matches_needed": significance.matches_needed(f["difference_sd"], f["mean_difference"]),
        }
        out["races"][opp] = result
    return out


def markdown(result: dict) -> str:
    lines = [
        f"# Search of {result['points']} Sobol points and KKBase ({result['seconds']:g} s matches, "
        f"seed {result['seed']})",
        "",
        "Winner of each opponent's race against KKBase on fresh confirmation matches (paired, 95 % "
        "CI):",
        "",
        "| opponent | winner | matches | fitness difference | p | goals against difference | p | "
        "matches needed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for opp, r in result["races"].items():
        h = r["headline"]
        lines.append(
            f"| {opp} | {h['winner']} | {h['matches']} | {h['fitness_difference']:+.3f} "
            f"[{h['fitness_low']:+.3f}, {h['fitness_high']:+.3f}] | "
            f"{significance.format_p(h['fitness_p'], 'nan')} | "
            f"{h['goals_against_difference']:+.3f} [{h['goals_against_low']:+.3f}, "
            f"{h['goals_against_high']:+.3f}] | "
            f"{significance.format_p(h['goals_against_p'], 'nan')} | "
            f"{format_needed(h['matches_needed'])} |"
        )
    lines += ["", "![each winner against KKBase, and the winners' strategies](search.png)", ""]
    for opp, r in result["races"].items():
        lines += [f"## {opp}", "", race.markdown(r)]
    return "\n".join(lines)


def run(
    out: Path,
    setup: dict | None,
    resume: bool = False,
    source: str = "search()",
    on_start: Callable[[dict, str], None] | None = None,
    on_round: Callable[[str, int, int, int], None] | None = None,
) -> tuple[dict, list[Path]]:
    """The search of ``setup`` (every one of ``DEFAULTS``' settings; ``source`` names where they
    came from in an error) in the new directory ``out``, or with ``resume`` the search already in
    ``out`` with its own settings (``setup`` is then not used), from its races' last finished
    rounds. The directory is claimed (a fresh search) and locked while the search plays;
    ``on_start(setup, device)`` is told the settings and the device kind once it is held,
    ``on_round(opponent, round, contestants, matches each)`` of every round. Writes ``FILES``
    (``write``) and returns the record (with its device, wall time and provenance) and the files
    written."""
    out = Path(out)
    if resume:
        setup = open_existing(out)
    rc = RaceConfig(matches=setup["matches"], eta=setup["eta"], confirm_matches=setup["confirm"])
    replace(Config(race=rc), "race", str(out / SETUP) if resume else source)
    held = files.lock(out, "search") if resume else create(out, setup)
    try:
        device = jax.devices()[0].device_kind
        if on_start is not None:
            on_start(setup, device)
        t0 = time.perf_counter()
        result = search(
            engine_for(EvaluationConfig(physics=setup["physics"])),
            setup["opponents"],
            setup["points"],
            rc,
            setup["seconds"],
            setup["seed"],
            batch_size=setup["batch_size"],
            mesh=match_mesh(),
            home=setup["home"],
            progress_dir=out,
            on_round=on_round,
        )
        result["device"], result["wall_seconds"] = device, round(time.perf_counter() - t0, 1)
        result["provenance"] = provenance.record()
        write(out, result)
    finally:
        held.close()
    return result, [out / name for name in FILES if (out / name).exists()]


def write(out: Path, result: dict) -> None:
    """``result``'s record (search.json), report (search.md) and, where matplotlib is installed,
    figure (search.png) in ``out``, each file whole or not written."""
    out = Path(out)
    files.atomic_write(out / "search.json", json.dumps(files.finite(result), indent=1) + "\n")
    files.atomic_write(out / "search.md", markdown(result))
    optional(search_figure, result["races"], home_team(result["home"]).space, out / "search.png")
