"""`feaso pick`: one strategy of a multi-objective run's raced front, by a rule."""

from __future__ import annotations

import json
import math

from feaso_jax.cli import arguments as arg
from feaso_jax.errors import UserError

DESCRIPTION = (
    'Choose one strategy of the front a multi-objective run (ea.algorithm = "nsga2") re-measured '
    "on fresh matches (RUN/front.json): among the strategies whose every --no-worse measure is no "
    "worse than KKBase's, the best --aim (or the largest weighted sum of --weight measures). The "
    "default is the run's own pick: the best race.front_aim (goal difference unless the config "
    "named another) that concedes no more than KKBase."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso pick runs/full --out full.json",
    "feaso pick runs/full --aim goals_for --no-worse goals_against --no-worse points",
    "feaso pick runs/full --weight goals_for=1 --weight goals_against=2 --no-worse none",
]
"""Command lines for its --help."""

MEASURE_NAMES = ("goals_against", "goals_for", "goal_difference", "points", "fitness")
"""The measures of a raced front (``studies.front.MEASURED``, without importing it: --help stays
fast)."""


def _measure(text):
    """A measure, or a run's objective restricted to one opponent (MEASURE@OPPONENT)."""
    if text.partition("@")[0] not in MEASURE_NAMES:
        raise ValueError
    return text


def _weight(text):
    name, eq, value = text.partition("=")
    if not eq:
        raise ValueError
    return _measure(name), float(value)


_ANY = lambda v: True
MEASURE = arg.bounded(
    _measure, _ANY, f"expected one of {', '.join(MEASURE_NAMES)}, or MEASURE@OPPONENT", ""
)
CONSTRAINT = arg.bounded(
    lambda t: t if t == "none" else _measure(t),
    _ANY,
    f"expected one of {', '.join(MEASURE_NAMES)} or none",
    "",
)
WEIGHT = arg.bounded(
    _weight,
    lambda v: math.isfinite(v[1]),
    f"expected MEASURE=W with MEASURE one of {', '.join(MEASURE_NAMES)}",
    "expected a finite weight, got {v}",
)

LEVEL = arg.bounded(
    float, lambda v: 0 < v <= 1, "expected a number", "expected a level in (0, 1], got {v}"
)


def add(sub) -> None:
    """The ``pick`` subcommand's arguments."""
    p = arg.command(
        sub, "pick", DESCRIPTION, EXAMPLES, "choose one strategy of a multi-objective run's front"
    )
    p.add_argument(
        "run",
        type=arg.path,
        metavar="RUN",
        help="a finished multi-objective run directory, or its front.json",
    )
    measures = ", ".join(MEASURE_NAMES)
    arg.option(
        p,
        "--aim",
        MEASURE,
        f"the measure to make best ({measures}; goals against is minimised; default the run's "
        "own, race.front_aim)",
    )
    p.add_argument(
        "--no-worse",
        action="append",
        default=None,
        metavar="MEASURE",
        type=CONSTRAINT,
        help="a measure that must be no worse than KKBase's (repeatable; default goals_against, "
        "and each goals_against@OPPONENT objective of the run; none for no constraint)",
    )
    p.add_argument(
        "--weight",
        action="append",
        default=[],
        metavar="MEASURE=W",
        type=WEIGHT,
        help="aim at the largest sum of W x each measure (each in its own sense) instead of --aim "
        "(repeatable)",
    )
    arg.option(
        p,
        "--replace-start-p",
        LEVEL,
        "a warm-started run's start is replaced only by a strategy that beats it on the aim "
        "with a Holm-adjusted paired p below this (1: any better mean; default the run's own, "
        "race.replace_start_p)",
    )
    arg.add_out(p, "write the strategy file here (else it is printed)")
    arg.switch(p, "--json", "print the pick as one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax.files import writable_output
    from feaso_jax.studies import front, front_files
    from feaso_jax.teams.registry import code_team
    from feaso_jax.teams.strategy import save_strategy, strategy_dict

    record = front_files.load(args.run)
    no_worse = args.no_worse and tuple(m for m in args.no_worse if m != "none")
    if args.no_worse and "none" in args.no_worse and len(set(args.no_worse)) > 1:
        raise UserError("--no-worse none drops every constraint; give it alone")
    try:
        chosen = front.pick(
            record, args.aim, no_worse, dict(args.weight) or None, args.replace_start_p
        )
    except ValueError as e:
        raise UserError(f"{args.run}: {e}") from None
    team = code_team(record["home"])
    if args.out:
        writable_output(args.out, empty_dir=False)
        save_strategy(args.out, chosen["strategy"], team)
    row, base = record["contestants"][chosen["index"]], record["contestants"][0]
    if args.json:
        print(
            json.dumps(
                {
                    **chosen,
                    "measures": row["measures"],
                    "versus_kkbase": row["versus_kkbase"],
                    "strategy": strategy_dict(chosen["strategy"], team),
                    "out": args.out and str(args.out),
                }
            )
        )
        return 0
    cells = ", ".join(
        f"{m} {row['measures'][m]['mean']:.3f} (KKBase {base['measures'][m]['mean']:.3f})"
        for m in ("goals_against", "goals_for", "goal_difference")
    )
    print(
        f"picked {chosen['name']}: {chosen['rule']}; {cells} on "
        f"{row['measures']['goals_against']['n']} fresh matches"
    )
    print(
        f"wrote {args.out}"
        if args.out
        else json.dumps(strategy_dict(chosen["strategy"], team), indent=2)
    )
    return 0
