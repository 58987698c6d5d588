"""`feaso evolve`: one EA run in a run directory (``studies.evolve``), created and locked here,
its generations and race shown as they go; Ctrl-C stops after the generation in progress."""

from __future__ import annotations

import json
import sys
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
    arg.add_config(
        e,
        "experiment TOML, or a shipped config by name: quick (the default), paper, robust, "
        "robust_cpu, ...",
    )
    arg.add_out(e, "run directory (default runs/<timestamp>)")
    arg.add_seed(e, "run seed (population, operators and every match key; default 0)")
    arg.add_resume(e, "continue the run in DIR from its last good checkpoint")
    arg.switch(e, "--log-json", "print one JSON line per generation on stdout")
    arg.add_set(
        e,
        "override one config value, e.g. --set ea.population=50 (repeatable; recorded in "
        "config.toml)",
    )
    arg.add_physics(e, with_default=False)
    arg.add_processes(e)
    e.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax.evaluation import distributed

    given = args.config or args.out or args.seed is not None or args.set or args.physics
    if args.resume and given:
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
        out = args.out or arg.stamped_dir()
    args.run_dir = out

    def on_generation(row):
        if args.log_json:
            print(json.dumps({k: v for k, v in row.items() if k != "time"}), flush=True)
        speed = output.speed((row["matches_per_s"], row["eta_s"]) if "eta_s" in row else None)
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
    summary = run_mod.state_summary(result.state)
    race = None if result.race is None else evolve.race_line(result.race)
    front = None if result.front is None else evolve.front_line(result.front)
    if args.log_json:  # stdout holds JSON lines only; the sentences below go to stderr
        for key, line in (("race", race), ("front", front)):
            if line is not None:
                print(json.dumps({key: line}), flush=True)
        best, plots = str(Path(out) / "best.json"), [str(p) for p in result.plots]
        done = {"run_dir": str(out), **summary, "best": best, "plots": plots}
        print(json.dumps({"done": done}), flush=True)
    say = sys.stderr if args.log_json else sys.stdout
    print(evolve.done_sentence(out, summary, result.plots), file=say)
    if race is not None:
        print(evolve.race_sentence(race), file=say)
    if front is not None:
        print(evolve.front_sentence(front), file=say)
    return 0
