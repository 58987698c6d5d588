"""`feaso export`: a strategy as a parameter file, a formation table, a librcsc formation, a NumPy
module or a C header."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.errors import UserError

FORMATS = ("paramfile", "formation", "librcsc", "python", "c")
"""``studies.export.FORMATS``, named here so that --help needs no import of the study."""

DESCRIPTION = (
    "Export a strategy in a form a RoboCup 3D agent can use:\n"
    "  paramfile  key<TAB>value lines, as UT Austin Villa's agents load (any team with a strategy "
    "space)\n"
    "  formation  CSV of the eleven role targets on a grid of ball positions (any team with a "
    "strategy space)\n"
    "  librcsc    a DelaunayTriangulation formation file that HELIOS' agents (librcsc) load; "
    "--field 2d\n"
    "             scales it to rcssserver's 105 x 68 m pitch (any team with a strategy space)\n"
    "  python     a NumPy-only module with the strategy and a vectorised role_targets(balls) "
    "(koalas only)\n"
    "  c          a C/C++ header with feaso_role_targets(ball_x, ball_y, targets) (koalas only)\n"
    "Coordinates are metres in the team's own frame (own goal at x = -15) unless --field 2d."
)
"""What the subcommand does (its --help, laid out as written)."""
EXAMPLES = [
    "feaso export robust-direct --format paramfile --out robust-direct.txt",
    "feaso export runs/20250101-120000 --format formation --step 0.5 --out formation.csv",
    "feaso export robust-general --format librcsc --field 2d --out defense-formation.conf",
    "feaso export robust-general --format c --out feaso_koalas.h",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``export`` subcommand's arguments."""
    x = arg.command(
        sub,
        "export",
        DESCRIPTION,
        EXAMPLES,
        "write a strategy for RoboCup agents: a parameter file, a formation table or file, NumPy "
        "or C",
        fill=False,
    )
    x.add_argument(
        "strategy",
        metavar="STRATEGY",
        type=_export_strategy,
        help="a strategy .json file, a run directory (its best.json), base (KKBase), a shipped "
        "strategy (robust-direct), or a team with a strategy space (its seed)",
    )
    x.add_argument("--format", required=True, choices=FORMATS, help=", ".join(FORMATS))
    arg.add_out(x, "file to write (atomically; default: stdout)", metavar="PATH")
    arg.option(x, "--step", _export_step, "grid step of --format formation, m (default 1)")
    x.add_argument(
        "--field",
        choices=("3d", "2d"),
        default=None,
        help="--format librcsc: the SimSpark pitch in the team's frame (3d, the default) or "
        "rcssserver's (2d)",
    )
    x.set_defaults(func=run)


def _export_strategy(text):
    """feaso export's STRATEGY: base (KKBase), a strategy .json file, a run directory (its
    best.json), a shipped strategy's name, or a team with a strategy space (its seed); loaded and
    validated now. Gives (where it came from, the Strategy)."""
    import numpy as np

    from feaso_jax import shipped
    from feaso_jax.teams import TEAMS, get_team, is_file_spec
    from feaso_jax.teams.home import HOME
    from feaso_jax.teams.strategy import Strategy

    if text == "base":
        return "KKBase (the seed of team koalas)", Strategy(HOME, np.asarray(HOME.space.x_seed))
    if is_file_spec(text) or text in TEAMS:
        team = get_team(arg.team_name(text))
        if team.space is None:
            raise argparse.ArgumentTypeError(
                f"team {text!r} declares no strategy space: nothing to export"
            )
        return f"the seed of team {text}", Strategy(team, np.asarray(team.space.x_seed))
    path = shipped.resolve(text, "strategy")
    if text.endswith(".json") or path.exists():
        source, strategy, _ = arg.strategy_source(text)
        return source, strategy
    raise argparse.ArgumentTypeError(
        f"unknown strategy {text!r} (base, a strategy .json file, a run directory, a shipped "
        f"strategy ({', '.join(shipped.names('strategy'))}), or a team with a strategy space)"
    )


def _export_step(text):
    """--step of feaso export: a grid step within ``studies.export``'s bounds, m."""
    from feaso_jax.studies.export import MAX_STEP, MIN_STEP

    return arg.bounded(
        float,
        lambda v: MIN_STEP <= v <= MAX_STEP,
        "expected a grid step in metres",
        f"the grid step must be in [{MIN_STEP:g}, {MAX_STEP:g}] m, got {{v}}",
    )(text)


def run(args) -> int:
    from feaso_jax.files import atomic_write, writable_output
    from feaso_jax.studies import export

    if args.step is not None and args.format != "formation":
        raise UserError("--step applies only to --format formation")
    if args.field is not None and args.format != "librcsc":
        raise UserError("--field applies only to --format librcsc")
    source, strategy = args.strategy
    text = export.export(
        strategy, args.format, 1.0 if args.step is None else args.step, source, args.field or "3d"
    )
    if args.out is None:
        sys.stdout.write(text)
        return 0
    out = writable_output(Path(args.out), empty_dir=False)
    try:
        atomic_write(out, text)
    except OSError as e:
        raise UserError(f"--out {out}: cannot write there: {e.strerror or e}") from None
    print(f"wrote {out}: {args.format} of {source}")
    return 0
