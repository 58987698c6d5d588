"""`feaso formation`: the home team's role targets for some ball positions (paper Fig. 3)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.errors import UserError

DESCRIPTION = (
    "Plot where the home team's eleven roles stand for some ball positions (paper Fig. 3)."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso formation --home robust-direct --out robust.png",
    "feaso formation --ball -10,5 --ball 6,0",
]
"""Command lines for its --help."""


FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
"""The figure formats ``--out`` may name (matplotlib's, chosen by the suffix)."""


def add(sub) -> None:
    """The ``formation`` subcommand's arguments."""
    f = arg.command(
        sub,
        "formation",
        DESCRIPTION,
        EXAMPLES,
        "plot the home team's role targets for some ball positions (paper Fig. 3)",
    )
    arg.add_home(
        f, "base (KKBase), a strategy .json file, or a team with a strategy space (PATH.py:NAME)"
    )
    arg.option(
        f,
        "--ball",
        _ball_point,
        "ball position X,Y in m (repeat; default 3 positions)",
        action="append",
    )
    arg.add_out(f, "PNG file to write", default="formation.png")
    f.set_defaults(func=run)


def _ball_point(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a ball position X,Y in metres, got {text!r}"
        ) from None
    from feaso_jax.engine.field import FIELD

    if abs(x) > FIELD.half_length or abs(y) > FIELD.half_width:
        raise argparse.ArgumentTypeError(f"ball position {text!r} is off the 30 x 20 m field")
    return (x, y)


def run(args) -> int:
    from feaso_jax.studies.plots import formation_figure
    from feaso_jax.teams import get_team
    from feaso_jax.teams.home import HOME

    if args.home.strategy is not None:
        team, x, title = args.home.strategy.team, args.home.strategy.x, os.path.basename(args.home)
    elif args.home == "base":
        team, x, title = HOME, HOME.space.x_seed, "KKBase"
    elif args.home != "random" and get_team(args.home).space is not None:
        team = get_team(args.home)
        team, x, title = team, team.default_params, f"{team.name} (its seed)"
    else:
        raise UserError(
            "--home must be base, a strategy .json file or a team with a strategy space, got "
            f"{args.home!r}"
        )
    from feaso_jax.files import writable_output

    if Path(args.out).suffix.lower() not in FIGURE_SUFFIXES:
        raise UserError(f"--out {args.out}: expected a figure file ({', '.join(FIGURE_SUFFIXES)})")
    writable_output(Path(args.out), empty_dir=False)
    formation_figure(
        team, x, args.ball or [(-10.0, 5.0), (-3.0, -4.0), (6.0, 0.0)], args.out, title=title
    )
    print(f"wrote {args.out}")
    return 0
