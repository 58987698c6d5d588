"""`feaso search`: the map of the strategy box, Sobol points and KKBase raced on fresh matches
(``api.search``), its races' rounds shown as they go."""

from __future__ import annotations

import sys
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import output
from feaso_jax.errors import UserError

DESCRIPTION = (
    "The map of the strategy box: scrambled Sobol points and the seed (KKBase) raced by "
    "successive halving on fresh common matches against each opponent, the winner confirmed "
    "against KKBase on new matches. --resume continues a stopped search from its races' last "
    "finished rounds."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso search --points 1023 --matches 16 --eta 4 --confirm 2000 --opponents direct",
    "feaso search --home examples/wall_team.py:WALL --points 64 --seconds 120",
    "feaso search --resume runs/search-20261217-013000",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``search`` subcommand's arguments."""
    se = arg.command(
        sub,
        "search",
        DESCRIPTION,
        EXAMPLES,
        "race Sobol points of the strategy box and KKBase on fresh matches: is there a better "
        "defence?",
    )
    arg.count(
        se,
        "--points",
        "Sobol points in the home team's strategy box (its seed, KKBase, is added; default 64)",
    )
    arg.add_home(
        se,
        "the team whose strategy space is searched: koalas (the nine distances, the default) or "
        "PATH.py:NAME",
        arg.evolvable_team,
        None,
    )
    arg.add_opponents(se, "comma-separated teams, or all; each gets its own race (default direct)")
    arg.add_matches(se, "matches per point and opponent in the first round (default 8)")
    arg.count(
        se,
        "--eta",
        "each round keeps the best 1/eta and plays eta times the matches (default 4)",
    )
    arg.count(
        se,
        "--confirm",
        "fresh matches for the winner and KKBase at the end (default 200)",
    )
    arg.add_seconds(se, "game time per match, s (default 300)")
    arg.add_seed(se, "seed of the Sobol scramble and of every match key (default 0)")
    arg.add_batch_size(se, "matches per device call (default: a round at once)")
    arg.add_out(se, "output directory (default runs/search-<time>)")
    arg.add_resume(se, "continue the search in DIR from its races' last finished rounds")
    arg.add_physics(se, with_default=False)  # a resume takes the search's own
    se.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax import api
    from feaso_jax.studies.search import DEFAULTS, markdown

    given = {k: getattr(args, k) for k in DEFAULTS if getattr(args, k) is not None}
    if args.resume and (given or args.out):
        flags = "/".join(
            "--" + k.replace("_", "-") for k in [*given, *(["out"] if args.out else [])]
        )
        raise UserError(f"--resume DIR continues that search with its own settings; drop {flags}")
    out = Path(args.resume or args.out or arg.stamped_dir("search"))
    args.run_dir = out  # where a Ctrl-C says the search goes on from

    def started(setup, device):
        output.status(
            f"search of {setup['points']} Sobol points and KKBase against "
            f"{', '.join(setup['opponents'])} on {device}, dir {out}"
        )

    def round_played(opponent, r, n, m):
        output.progress(
            f"  {opponent}: round {r}, {n} contestants" + (f" x {m} matches" if n > 1 else "")
        )

    result, written = api.search(
        out, bool(args.resume), started, round_played, source="command line", **given
    )
    print(markdown(result).split("\n## ")[0], end="")
    print(
        f"wrote {out}: {', '.join(p.name for p in written)} ({result['wall_seconds']:.0f} s on "
        f"{result['device']})",
        file=sys.stderr,
    )
    return 0
