"""`feaso scout`: an opponent's match logs to a style of the attack-style space that plays like
it."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.errors import UserError

DESCRIPTION = (
    "Scout a team from its match logs: measure how it plays (positions only: depth, length, width, "
    "possession, pressing, where it has the ball, flank use, speeds, goals) and fit the style of "
    "the attack-style space whose simulated matches against KKBase play the same way (a reference "
    "table of simulated styles finds the region, a trust-region search on common-key designs the "
    "style). Writes DIR/opponent.json (a style file: a team wherever one is named), DIR/scout.md "
    "and DIR/scout.json (each measure: the logs', the model's, and whether they agree; the style "
    "dimensions the logs cannot identify). With logs of the team against another defence too "
    "(--also DEFENCE=LOG), the style must play like the team against both: how it reacts to a "
    "change of defence is fitted too."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso scout rival-logs/ --side RivalTeam --out scouted",
    "feaso scout match1.log.gz match2.log.gz --side right --out scouted --iterations 12",
    "feaso scout vs-kkbase/ --also robust-general=vs-rg/ --side right --out scouted",
    "feaso evolve --config scout_cpu --set 'evaluation.opponents=[\"scouted/opponent.json\"]'",
]
"""Command lines for its --help."""


DESIGN = arg.bounded(
    int,
    lambda v: 4 <= v <= 1024,
    "expected an integer",
    "expected a design of [4, 1024] styles, got {v}",
)
"""``--design``: the styles of one iteration's design, 4 .. 1024."""


def defence(text: str) -> str:
    """A defence logs were played against, as ``FitSettings.homes`` holds it: "base" (KKBase),
    or the path of a strategy file (``arguments.strategy_source``: a shipped strategy's name, a
    run directory's best.json), loaded and validated now."""
    return text if text == "base" else arg.strategy_source(text)[0]


def also(text: str) -> tuple[str, str]:
    """``--also DEFENCE=LOG``: (the defence, ``defence``; a log, directory or archive)."""
    import argparse

    name, eq, path = text.partition("=")
    if not eq or not name or not path:
        raise argparse.ArgumentTypeError(f"expected DEFENCE=LOG, got {text!r}")
    return defence(name), path


def add(sub) -> None:
    """The ``scout`` subcommand's arguments."""
    s = arg.command(
        sub,
        "scout",
        DESCRIPTION,
        EXAMPLES,
        "fit a style of the attack-style space to a team's match logs",
    )
    s.add_argument(
        "paths",
        nargs="+",
        metavar="LOG",
        help="SimSpark or .rcg logs (plain, .gz, .bz2), directories or archives",
    )
    s.add_argument(
        "--side", required=True, help="the scouted team: left, right, or its name in the logs"
    )
    arg.add_out(s, "a new (or empty) directory for the report and opponent.json", required=True)
    s.add_argument(
        "--defence",
        type=defence,
        default="base",
        metavar="DEFENCE",
        help="the defence the LOGs were played against: base (KKBase, the default), a shipped "
        "strategy's name or a strategy file",
    )
    s.add_argument(
        "--also",
        type=also,
        action="append",
        default=[],
        metavar="DEFENCE=LOG",
        help="logs of the same team against another defence (repeatable; one DEFENCE may name "
        "several LOGs): the style is fitted to play like the team against each",
    )
    arg.count(s, "--table", "styles of the reference table (a Sobol sample of the box)", 1024)
    arg.count(s, "--table-matches", "matches of each reference-table style", 4)
    arg.count(s, "--iterations", "iterations of the local search", 12)
    arg.option(s, "--design", DESIGN, "styles played around the centre in each iteration", 32)
    arg.add_matches(s, "simulated matches of each design style", 8)
    arg.add_seconds(
        s, "game time of each simulated match, s (default: the logs' median game time, to 10 s)"
    )
    arg.count(
        s,
        "--starts",
        "local searches side by side, each from another of the response surface's best starts "
        "(the fit is the best of them; a GPU plays them at about the cost of one)",
        1,
    )
    arg.count(s, "--check-matches", "fresh matches of the fitted style for the report", 64)
    arg.add_seed(s, "seed of the simulated matches", 0)
    arg.switch(s, "--json", "print scout.json")
    arg.add_physics(s)
    s.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax import files
    from feaso_jax.logs import sources
    from feaso_jax.studies import scout, scout_fit
    from feaso_jax.studies.figures import optional

    out = Path(args.out)
    files.writable_output(out)

    def warn(message):
        print(f"feaso scout: warning: {message}", file=sys.stderr)

    paths = {args.defence: list(args.paths)}
    for home, path in args.also:
        paths.setdefault(home, []).append(path)
    sets, names, skipped, played = [], [], [], []
    for home, given in paths.items():
        measures, usable, left, seconds = scout.log_measures(
            sources.match_logs(given, warn), args.side, warn
        )
        for name, why in left:
            warn(f"{name}: {why}; skipped")
        if not len(usable):
            raise UserError(
                f"no usable log of side {args.side!r} against {scout.defence_name(home)} among "
                f"{len(left)} ({'see the warnings' if left else 'no match logs found'})"
            )
        sets.append(measures)
        names, skipped, played = names + usable, skipped + left, [*played, *seconds]
    measures = scout.side_by_side(sets)
    engine = arg.engine(args.physics)
    flags = ("table", "table_matches", "iterations", "design", "matches", "check_matches", "starts")
    seconds = args.seconds or scout.match_seconds(played)
    fs = scout_fit.FitSettings(
        **{k: getattr(args, k) for k in flags}, seconds=seconds, homes=tuple(paths)
    )
    print(
        f"{len(names)} logs of {args.side}; a reference table of {fs.table} styles x "
        f"{fs.table_matches} matches of {fs.seconds:g} s ...",
        file=sys.stderr,
    )
    table = scout_fit.reference_table(
        engine,
        fs,
        args.seed,
        on_chunk=lambda done: print(f"reference table: {done}/{fs.table} styles", file=sys.stderr),
    )

    def iteration(i, distance):
        print(f"iteration {i + 1}/{fs.iterations}: distance {distance:.3f}", file=sys.stderr)

    fitted = scout_fit.fit(engine, measures, fs, args.seed, table, on_iteration=iteration)
    checked = scout.check(engine, measures, fitted["style"], fs, args.seed)
    result = {
        "side": args.side,
        "logs": names,
        "skipped": [{"log": n, "reason": r} for n, r in skipped],
        "fit": {
            "style": scout.style_dict(fitted["style"]),
            "distance": fitted["distance"],
            "history": fitted["history"],
            "start": scout.style_dict(fitted["start"]),
            "search": fitted["search"],
            "starts": [scout.style_dict(z) for z in fitted["starts"]],
            "settings": {**dataclasses.asdict(fs), "seed": args.seed},
        },
        "check": checked,
    }
    with files.atomic_directory(out) as tmp:
        (tmp / "opponent.json").write_text(json.dumps(result["fit"]["style"], indent=2) + "\n")
        (tmp / "scout.json").write_text(json.dumps(files.finite(result), indent=1) + "\n")
        (tmp / "scout.md").write_text(scout.markdown({**result, "fit": fitted}, names, skipped))
        optional(scout.figure, checked, tmp / "scout.png")
    if args.json:
        print(json.dumps(files.finite(result), indent=1))
        return 0
    agree = sum(r["agree"] for r in checked["measures"] if r["given"])
    given = sum(r["given"] for r in checked["measures"])
    blind = [d["dimension"] for d in checked["dimensions"] if not d["identified"]]
    print(
        f"wrote {out}/opponent.json: {agree} of {given} measures agree with the logs on "
        f"{fs.check_matches} fresh matches; not identified: {', '.join(blind) or 'none'} (scout.md)"
    )
    return 0
