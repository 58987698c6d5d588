"""`feaso sweep`: a grid of EA settings x seeds as one batch (paper section 5.1), its cells'
best re-evaluated on fresh matches, and the summary (``studies.sweep``)."""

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
from feaso_jax.studies.progress import Rate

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
    if args.resume:
        root = Path(args.resume)
        sw = sweep_mod.open_existing(root)
        args.lock = files.lock(root, "sweep", sweep_mod.SweepError)  # one process per sweep
    else:
        sw = sweep_mod.load(args.config, args.set)
        root = Path(args.out or os.path.join("runs", "sweep-" + time.strftime("%Y%m%d-%H%M%S")))
        args.lock = sweep_mod.create(root, sw)
    args.run_dir = root

    import jax

    from feaso_jax.evaluation.pfem import match_mesh
    from feaso_jax.studies import sweep_report

    mesh = match_mesh()
    # a damaged cell's checkpoint: a warning line
    cells, arenas = sweep_mod.open_cells(root, sw, mesh)
    device = f"{jax.devices()[0].device_kind} x {len(jax.devices())}"
    total = sum(sweep_mod.matches_total(c) for c in cells)
    generations = max(c.run.cfg.ea.generations for c in cells)
    output.status(
        f"sweep of {len(sw.settings)} settings x {len(sw.seeds)} seeds = {len(cells)} runs on "
        f"{device}: {total} matches, dir {root}"
    )
    rate, t0 = Rate(), time.perf_counter()  # timed from the end of the first batch (its compile)
    with output.StopAtGeneration("feaso sweep") as stop:
        while not all(c.run.done for c in cells):
            stop.check()
            g, played = sweep_mod.play_generation(root, sw, cells, arenas)
            done = sum(sweep_mod.matches_done(c) for c in cells)
            rate_eta = rate.update(done, total - done)
            best = max(float(c.run.state.history.best_fitness) for c in played)
            row = {
                "generation": g,
                "runs": len(played),
                "runs_done": sum(c.run.done for c in cells),
                "matches": done,
                "total_matches": total,
                "best_bsf": best,
            }
            if rate_eta:
                row["matches_per_s"], row["eta_s"] = round(rate_eta[0], 3), round(rate_eta[1], 1)
            if args.log_json:
                print(json.dumps(row), flush=True)
            speed = output.speed(rate_eta)
            output.progress(
                f"gen {g:>3}/{generations}  runs played {len(played)}, finished "
                f"{row['runs_done']}/{len(cells)}  matches {done}/{total}  best BSF "
                f"{best:.3f}{speed}"
            )
    if sw.reevaluate_matches:
        output.status(
            f"re-evaluating {len(cells)} best strategies and KKBase on {sw.reevaluate_matches} "
            "fresh matches per opponent ..."
        )
    fresh = sweep_mod.reevaluate(sw, cells, arenas)
    sweep_report.write(root, sw, cells, fresh, time.perf_counter() - t0, device)
    if args.log_json:
        print(json.dumps({"done": True, "summary": str(root / "summary.json")}), flush=True)
    else:
        print((root / "summary.md").read_text(), end="")
    print(
        f"wrote {root}: summary.md, summary.csv, summary.json, plots/ ({len(sw.axes)} files); each "
        f"run in {root}/cells/",
        file=sys.stderr,
    )
    return 0
