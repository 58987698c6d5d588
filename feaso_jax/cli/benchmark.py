"""`feaso benchmark`: the paper's section 5.3 protocol (``studies.benchmark``), with the
generalisation benchmark against fresh styles under ``--styles``."""

from __future__ import annotations

import sys
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import output

DESCRIPTION = (
    "The paper's section 5.3 protocol: KKRandom, KKBase and a strategy play the same fresh "
    "matches against each opponent; means with 95 % intervals, paired t-tests with Holm's "
    "correction, and the matches a test would need to see each difference (Tables 10-14)."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso benchmark --strategy robust-direct --config robust_benchmark",
    "feaso benchmark --strategy runs/paper --config paper_benchmark",
    "feaso benchmark --strategy best.json --opponents direct,champion --matches 1000",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``benchmark`` subcommand's arguments."""
    b = arg.command(
        sub,
        "benchmark",
        DESCRIPTION,
        EXAMPLES,
        "KKRandom, KKBase and an evolved strategy on the same fresh matches, with t-tests (paper "
        "Tables 10-14)",
    )
    b.add_argument(
        "--strategy",
        type=arg.strategy_source,
        required=True,
        help="strategy .json file, or a run directory (its best.json)",
    )
    arg.add_config(
        b,
        "TOML with a [benchmark] table, or a shipped one by name (paper_benchmark, "
        "robust_benchmark); default 500 matches vs each opponent",
    )
    arg.add_opponents(b, "comma-separated teams, or all (the five opponents)")
    arg.add_matches(b, "matches per home team against every opponent")
    arg.add_seconds(b, "game time per match, s")
    arg.add_seed(b, "seed of the benchmark's match keys")
    arg.count(
        b,
        "--styles",
        "also the generalisation benchmark: KKBase and the strategy against N fresh styles of "
        "the attack-style space",
    )
    arg.count(
        b,
        "--style-matches",
        "matches per home team against each fresh style (default 32)",
    )
    arg.add_batch_size(b, "matches per device call (default: an opponent's all)")
    arg.add_out(
        b,
        "output directory (default RUN/benchmark for a run directory, else runs/benchmark-<time>)",
    )
    arg.add_physics(b, with_default=False)
    arg.switch(b, "--json", "print benchmark.json instead of the tables")
    arg.add_set(b, "override one config value, e.g. --set benchmark.matches=1000 (repeatable)")
    b.set_defaults(func=run)


FLAGS = ("opponents", "matches", "seconds", "seed", "batch_size", "styles", "style_matches")
"""The flags that set a value of the config's ``[benchmark]`` table (of the same name)."""


def run(args) -> int:
    from feaso_jax import api, files
    from feaso_jax import config as config_mod

    strategy_path, strategy, run_dir = args.strategy
    flags = {k: getattr(args, k) for k in FLAGS if getattr(args, k) is not None}
    if args.matches is not None:
        flags["training_matches"] = 0  # --matches N: N against every opponent
    sets = arg.physics_override(args)
    cfg = (
        config_mod.load(args.config, required=(), overrides=sets)
        if args.config
        else config_mod.from_dict(
            config_mod.apply_overrides({}, sets), "--set" if sets else "<defaults>"
        )
    )
    cfg = config_mod.replace(cfg, "benchmark", "command line", **flags)
    bm = cfg.benchmark
    out = Path(args.out or (run_dir / "benchmark" if run_dir else arg.stamped_dir("benchmark")))
    args.interrupted_hint = (
        f"the same command with --out {out} goes on from the opponents it finished"
    )

    files.writable_output(out)  # refused before the header, as one line

    import jax

    from feaso_jax.studies import benchmark, benchmark_report

    plan = benchmark.opponent_plan(bm)
    styles = [(f"{bm.styles} styles", 2 * bm.styles * bm.style_matches)] if bm.styles else []
    output.status(
        f"benchmark of {strategy_path} on {jax.devices()[0].device_kind}: "
        + ", ".join(f"{o} x {n}" for o, n in plan)
        + f" matches of {bm.seconds:g} s per home team"
        + (
            f", then {bm.styles} fresh styles x {bm.style_matches} for KKBase and the strategy"
            if bm.styles
            else ""
        )
    )
    progress = output.MatchProgress(
        len(benchmark.HOME_TEAMS) * sum(n for _, n in plan) + sum(n for _, n in styles)
    )

    def kept(opponent):
        progress.skip(
            dict(styles)[opponent]
            if opponent in dict(styles)
            else dict(plan)[opponent] * len(benchmark.HOME_TEAMS)
        )
        output.progress(
            f"{opponent}: taken from the interrupted run of this benchmark (.{out.name}.partial)"
        )

    result = api.benchmark(strategy, cfg, out, progress.batches, kept, strategy_path=strategy_path)
    if args.json:
        print((out / "benchmark.json").read_text(), end="")
    else:
        print(benchmark_report.markdown(result), end="")
    written = [n for n in benchmark_report.FILES if (out / n).exists()]
    print(f"wrote {out}: {', '.join(written)}", file=sys.stderr)
    return 0
