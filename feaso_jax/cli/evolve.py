"""`feaso evolve`: one EA run in a run directory (``studies.evolve``), created and locked here,
its generations and race shown as they go; Ctrl-C stops after the generation in progress."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import output
from feaso_jax.errors import UserError

DESCRIPTION = (
    "Evolve the home team's strategy (the paper's GA, an ES or CMA-ES) into a run directory: "
    "checkpoints every generation, history.csv, metrics.jsonl, best.json, plots, and for robust "
    "configs the final race on fresh matches. --resume continues a run from its last good "
    "checkpoint."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso evolve --config paper --out runs/paper",
    "feaso evolve --config robust --seed 1 --out runs/robust-s1",
    "feaso evolve --config quick --set ea.generations=10 --set "
    'evaluation.opponents=\'["direct", "champion"]\'',
    "feaso evolve --resume runs/robust-s1",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``evolve`` subcommand's arguments."""
    e = arg.command(
        sub,
        "evolve",
        DESCRIPTION,
        EXAMPLES,
        "evolve the defensive strategy (the paper's GA, ES or CMA-ES) into a run directory",
    )
    e.add_argument(
        "--config",
        type=arg.config_path,
        default=None,
        help="experiment TOML, or a shipped config by name: quick (the default), paper, robust, "
        "robust_cpu, ...",
    )
    e.add_argument(
        "--out", type=arg.path, default=None, help="run directory (default runs/<timestamp>)"
    )
    e.add_argument(
        "--seed",
        type=arg.seed,
        default=None,
        help="run seed (population, operators and every match key; default 0)",
    )
    e.add_argument(
        "--resume",
        type=arg.path,
        metavar="DIR",
        default=None,
        help="continue the run in DIR from its last good checkpoint",
    )
    e.add_argument(
        "--log-json", action="store_true", help="print one JSON line per generation on stdout"
    )
    e.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="override one config value, e.g. --set ea.population=50 (repeatable; recorded in "
        "config.toml)",
    )
    arg.add_physics(e, with_default=False)
    e.add_argument(
        "--coordinator",
        default=None,
        help="HOST:PORT of process 0 to run as one of several processes (jax.distributed), or "
        "slurm; also $FEASO_COORDINATOR",
    )
    e.add_argument(
        "--num-processes",
        type=arg.positive_int,
        default=None,
        help="how many processes take part (also $FEASO_NUM_PROCESSES)",
    )
    e.add_argument(
        "--process-id",
        type=arg.process_id,
        default=None,
        help="this process, 0 .. N-1 (also $FEASO_PROCESS_ID); 0 writes the run directory",
    )
    e.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax.evaluation import distributed

    if args.resume and (
        args.config or args.out or args.seed is not None or args.set or args.physics
    ):
        raise UserError(
            "--resume DIR continues that run with its own config, seed and directory; "
            "drop --config/--out/--seed/--set/--physics"
        )
    # before anything touches a device (importing the teams does)
    distributed.initialize(
        args.coordinator,
        args.num_processes,
        args.process_id,
        say=lambda message: print(f"feaso evolve: {message}", file=sys.stderr, flush=True),
    )
    import jax

    from feaso_jax import api
    from feaso_jax import config as config_mod
    from feaso_jax.studies import evolve
    from feaso_jax.studies import run_dir as run_mod

    primary = distributed.is_primary()
    if jax.process_count() > 1 and not (args.out or args.resume):
        raise UserError(
            "several processes need the same --out DIR (or --resume DIR) on a shared filesystem"
        )
    if args.resume:
        out, cfg, seed = args.resume, None, 0
        try:
            generations = run_mod.open_existing(out)[0].ea.generations
        except UserError:
            generations = "?"  # api.evolve refuses the directory, on every process alike
    else:
        cfg = config_mod.load(
            args.config or arg.config_path("quick"), overrides=arg.physics_override(args)
        )
        seed, generations = (0 if args.seed is None else args.seed), cfg.ea.generations
        out = args.out or os.path.join("runs", time.strftime("%Y%m%d-%H%M%S"))
    args.run_dir = out

    def on_generation(row):
        if args.log_json:
            print(json.dumps({k: v for k, v in row.items() if k != "time"}), flush=True)
        speed = (
            f"  {row['matches_per_s']:.1f} matches/s  ETA {output.fmt_seconds(row['eta_s'])}"
            if "eta_s" in row
            else ""
        )
        attack = f"  attack {row['attack_goals']:.2f} goals" if "attack_goals" in row else ""
        output.progress(
            f"gen {row['generation']:>3}/{generations}  matches {row['matches']:>6}  BSF "
            f"{row['bsf']:.3f}  ASF {row['asf']:.3f}  KKBase {row['kkbase']:.3f}{attack}{speed}"
        )

    with output.StopAtGeneration("feaso evolve") as stop:
        hooks = evolve.Hooks(
            say=output.status if primary else (lambda msg: None),
            warn=lambda msg: print(f"feaso evolve: warning: {msg}", file=sys.stderr),
            generation=on_generation,
            race_round=lambda r, n, m: output.progress(
                f"race round {r}: {n} contestants"
                + (f" x {m} matches per opponent" if n > 1 else "")
            ),
            front=lambda i, k: output.progress(f"front: contestant {i + 1}/{k} on fresh matches"),
            between=stop.check,
        )
        result = api.evolve(cfg, out, seed, bool(args.resume), hooks)
    if not primary:
        return 0
    race = result.race
    summary = run_mod.state_summary(result.state)
    if args.log_json:  # stdout holds JSON lines only; the sentences below go to stderr
        if race is not None:
            print(json.dumps({"race": evolve.race_line(race)}), flush=True)
        if result.front is not None:
            print(json.dumps({"front": evolve.front_line(result.front)}), flush=True)
        print(
            json.dumps(
                {
                    "done": {
                        "run_dir": str(out),
                        **summary,
                        "best": str(Path(out) / "best.json"),
                        "plots": [str(p) for p in result.plots],
                    }
                }
            ),
            flush=True,
        )
    say = sys.stderr if args.log_json else sys.stdout
    print(
        f"done: {out}  BSF {summary['bsf']:.3f} (KKBase {summary['kkbase']:.3f}) after "
        f"{summary['matches']} matches; best strategy {out}/best.json; plots in {out}/plots "
        f"({len(result.plots)} files)",
        file=say,
    )
    if race is not None:
        line = evolve.race_line(race)
        print(
            f"race: winner {line['winner']}; on {line['matches']} fresh matches fitness "
            f"{line['fitness']:.3f} vs KKBase {line['kkbase_fitness']:.3f}, difference "
            f"{line['difference']:+.3f} [{line['low']:+.3f}, {line['high']:+.3f}], paired p = "
            f"{line['p']:.3g}; goals against {line['goals_against']:.3f} vs "
            f"{line['kkbase_goals_against']:.3f} (race.md)",
            file=say,
        )
    if result.front is not None:
        line = evolve.front_line(result.front)
        print(
            f"front: {line['front']} strategies, hypervolume {line['hypervolume']:.4f} over "
            f"KKBase; picked {line['picked']}: on {line['matches']} fresh matches goals against "
            f"{line['goals_against']:.3f} vs KKBase {line['kkbase_goals_against']:.3f}, goals for "
            f"{line['goals_for']:.3f} vs {line['kkbase_goals_for']:.3f} (front.md; feaso pick "
            "chooses another)",
            file=say,
        )
    return 0
