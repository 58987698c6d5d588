"""`feaso sweep`: a grid of EA settings x seeds as one batch (paper section 5.1), its cells'
best re-evaluated on fresh matches, and the summary (``studies.sweep``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import output
from feaso_jax.errors import UserError

DESCRIPTION = (
    "Run a grid (or one-at-a-time design) of EA settings x seeds as one batch of matches (paper "
    "section 5.1), re-evaluate each cell's best against KKBase on fresh matches, and summarise."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso sweep --config sweep_quick --out runs/sweep",
    "feaso sweep --config sweep_paper --set sweep.seeds='[0, 1]'",
    "feaso sweep --resume runs/sweep",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``sweep`` subcommand's arguments."""
    w = arg.command(
        sub,
        "sweep",
        DESCRIPTION,
        EXAMPLES,
        "run a grid of EA settings x seeds as one batch (paper section 5.1) and summarise it",
    )
    arg.add_config(
        w,
        "sweep file: an experiment config plus a [sweep] table, or a shipped one by name "
        "(sweep_quick, sweep_paper)",
    )
    arg.add_out(w, "sweep directory (default runs/sweep-<timestamp>)")
    arg.add_resume(w, "continue the sweep in DIR from its cells' last good checkpoints")
    arg.switch(w, "--log-json", "print one JSON line per generation on stdout")
    arg.add_set(
        w,
        "override one value of the sweep file, e.g. --set sweep.seeds=[0,1] or --set "
        "ea.generations=5 (repeatable; kept in sweep.json, a resume applies it again)",
    )
    w.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax import api
    from feaso_jax.studies import sweep as sweep_mod

    if args.resume and (args.config or args.out or args.set):
        raise UserError(
            "--resume DIR continues that sweep with its own sweep file and settings; drop "
            "--config/--out/--set"
        )
    if not (args.resume or args.config):
        raise UserError(
            "give --config FILE (a sweep file, e.g. experiments/sweep_quick.toml) or --resume DIR"
        )
    root = Path(args.resume or args.out or arg.stamped_dir("sweep"))
    args.run_dir = root  # where a Ctrl-C says the sweep goes on from
    plan = {}

    def on_generation(row):
        if args.log_json:
            print(json.dumps(row), flush=True)
        speed = output.speed((row["matches_per_s"], row["eta_s"]) if "eta_s" in row else None)
        output.progress(
            f"gen {row['generation']:>3}/{plan['generations']}  runs played {row['runs']}, "
            f"finished {row['runs_done']}/{plan['runs']}  matches {row['matches']}/"
            f"{row['total_matches']}  best BSF {row['best_bsf']:.3f}{speed}"
        )

    with output.StopAtGeneration("feaso sweep") as stop:
        hooks = sweep_mod.Hooks(
            start=plan.update,
            say=output.status,
            generation=on_generation,
            between=stop.check,
        )
        summary, _ = api.sweep(
            None if args.resume else args.config, root, bool(args.resume), hooks, args.set
        )
    if args.log_json:
        print(json.dumps({"done": True, "summary": str(root / "summary.json")}), flush=True)
    else:
        print((root / "summary.md").read_text(), end="")
    print(
        f"wrote {root}: summary.md, summary.csv, summary.json, plots/ ({len(summary['axes'])} "
        f"files); each run in {root}/cells/",
        file=sys.stderr,
    )
    return 0
