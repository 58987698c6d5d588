"""`feaso search`: the map of the strategy box, Sobol points and KKBase raced on fresh matches
(``studies.search``)."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from feaso_jax import files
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
    se.add_argument(
        "--points",
        type=arg.positive_int,
        default=None,
        help="Sobol points in the home team's strategy box (its seed, KKBase, is added; default "
        "64)",
    )
    se.add_argument(
        "--home",
        type=arg.evolvable_team,
        default=None,
        help="the team whose strategy space is searched: koalas (the nine distances, the default) "
        "or PATH.py:NAME",
    )
    se.add_argument(
        "--opponents",
        type=arg.opponent_list,
        default=None,
        help="comma-separated teams, or all; each gets its own race (default direct)",
    )
    se.add_argument(
        "--matches",
        type=arg.positive_int,
        default=None,
        help="matches per point and opponent in the first round (default 8)",
    )
    se.add_argument(
        "--eta",
        type=arg.positive_int,
        default=None,
        help="each round keeps the best 1/eta and plays eta times the matches (default 4)",
    )
    se.add_argument(
        "--confirm",
        type=arg.positive_int,
        default=None,
        help="fresh matches for the winner and KKBase at the end (default 200)",
    )
    se.add_argument(
        "--seconds",
        type=arg.positive_float,
        default=None,
        help="game time per match, s (default 300)",
    )
    se.add_argument(
        "--seed",
        type=arg.seed,
        default=None,
        help="seed of the Sobol scramble and of every match key (default 0)",
    )
    se.add_argument(
        "--batch-size",
        type=arg.positive_int,
        default=None,
        help="matches per device call (default: a round at once)",
    )
    se.add_argument(
        "--out", type=arg.path, default=None, help="output directory (default runs/search-<time>)"
    )
    se.add_argument(
        "--resume",
        type=arg.path,
        metavar="DIR",
        default=None,
        help="continue the search in DIR from its races' last finished rounds",
    )
    arg.add_physics(se, with_default=False)  # a resume takes the search's own
    se.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax import config as config_mod
    from feaso_jax.studies import search

    given = [k for k in search.DEFAULTS if getattr(args, k) is not None]
    if args.resume:
        if given or args.out:
            flags = "/".join(
                "--" + k.replace("_", "-") for k in given + (["out"] if args.out else [])
            )
            raise UserError(
                f"--resume DIR continues that search with its own settings; drop {flags}"
            )
        out = Path(args.resume)
        setup = search.open_existing(out)
    else:
        setup = {
            k: getattr(args, k) if getattr(args, k) is not None else v
            for k, v in search.DEFAULTS.items()
        }
        out = Path(args.out or os.path.join("runs", "search-" + time.strftime("%Y%m%d-%H%M%S")))
    rc = config_mod.RaceConfig(
        matches=setup["matches"], eta=setup["eta"], confirm_matches=setup["confirm"]
    )
    config_mod.replace(
        config_mod.Config(race=rc),
        "race",
        str(out / search.SETUP) if args.resume else "command line",
    )
    args.lock = files.lock(out, "search") if args.resume else search.create(out, setup)
    args.run_dir = out

    import jax

    from feaso_jax.evaluation.pfem import match_mesh
    from feaso_jax.files import finite
    from feaso_jax.studies import provenance
    from feaso_jax.studies.figures import optional
    from feaso_jax.studies.report_plots import search_figure
    from feaso_jax.teams import home_team

    device = jax.devices()[0].device_kind
    output.status(
        f"search of {setup['points']} Sobol points and KKBase against "
        f"{', '.join(setup['opponents'])} on {device}, dir {out}"
    )
    t0 = time.perf_counter()
    result = search.search(
        arg.engine(setup["physics"]),
        setup["opponents"],
        setup["points"],
        rc,
        setup["seconds"],
        setup["seed"],
        batch_size=setup["batch_size"],
        mesh=match_mesh(),
        home=setup["home"],
        progress_dir=out,
        on_round=lambda o, r, n, m: output.progress(
            f"  {o}: round {r}, {n} contestants" + (f" x {m} matches" if n > 1 else "")
        ),
    )
    result["device"], result["wall_seconds"] = device, round(time.perf_counter() - t0, 1)
    result["provenance"] = provenance.record()
    files.atomic_write(out / "search.json", json.dumps(finite(result), indent=1) + "\n")
    md = search.markdown(result)
    files.atomic_write(out / "search.md", md)
    optional(search_figure, result["races"], home_team(setup["home"]).space, out / "search.png")
    print(md.split("\n## ")[0], end="")
    # the figure only with matplotlib
    written = [n for n in ("search.md", "search.json", "search.png") if (out / n).exists()]
    print(
        f"wrote {out}: {', '.join(written)} ({result['wall_seconds']:.0f} s on {device})",
        file=sys.stderr,
    )
    return 0
