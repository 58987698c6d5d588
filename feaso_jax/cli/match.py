"""`feaso match`: N matches of a home team against one opponent in one batch, their mean
statistics (or every match as a SimSpark log with ``--logs``)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import output

DESCRIPTION = (
    "Play N matches of the home team against one opponent in one batch and print their mean "
    "statistics (goals, possession, time in each region, the fitness of Eq. 4)."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso match --home robust-direct --opponent champion --matches 64 --seconds 120",
    "feaso match --home examples/wall_team.py:WALL --opponent direct --json",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``match`` subcommand's arguments."""
    m = arg.command(
        sub,
        "match",
        DESCRIPTION,
        EXAMPLES,
        "play N matches in one batch and report their statistics",
    )
    arg.add_home(
        m,
        "home (left) team: base (KKBase), random (KKRandom), a strategy .json, a shipped "
        "strategy (robust-direct), or any team",
    )
    arg.add_opponent(m, "opponent (right) team (see feaso opponents)")
    arg.add_matches(m, "number of matches", 8)
    arg.add_seconds(m, "game time per match, s", 300.0)
    arg.add_seed(m, "run seed; match i uses key fold_in(seed, i)", 0)
    arg.add_batch_size(m, "matches per device call (default: all)")
    arg.switch(m, "--json", "print the statistics as JSON (format in docs/cli.md)")
    arg.option(
        m,
        "--logs",
        arg.path,
        "also write every match as a SimSpark monitor log DIR/match-<i>.log.gz (a new or "
        "empty directory)",
        metavar="DIR",
    )
    arg.add_physics(m)
    m.set_defaults(func=run)


def run(args) -> int:
    import jax
    import jax.numpy as jnp
    import numpy as np

    from feaso_jax.engine import rollout
    from feaso_jax.engine.stats import summaries
    from feaso_jax.evaluation.batching import play_batches
    from feaso_jax.teams import get_team

    engine = arg.engine(args.physics)
    keys = rollout.match_keys(args.seed, jnp.arange(args.matches))
    home, hp = args.home.home_side(keys)
    played = (engine, home, get_team(args.opponent), hp, (), keys, args.seconds)
    on_batch = output.MatchProgress(args.matches).batches()
    if args.logs:
        from feaso_jax.files import writable_output
        from feaso_jax.studies import match_logs

        writable_output(Path(args.logs), "--logs")
        t0 = time.perf_counter()
        names = (args.home.display_name, args.opponent)
        stats = match_logs.record(*played, args.logs, names, on_batch=on_batch)
        compile_s, wall = 0.0, time.perf_counter() - t0
        print(f"wrote {args.matches} logs into {args.logs}", file=sys.stderr)
    else:
        stats, compile_s, wall = play_batches(*played, args.batch_size or 0, on_batch=on_batch)
    rows = summaries(stats, engine.decision_dt)
    steps = engine.steps_for(args.seconds) * engine.params.decision_steps
    mean = {
        key: float(np.mean([r[key] for r in rows]))
        for key in ("goals_for", "goals_against", "possession_home", "counted_seconds", "fitness")
    }
    firsts = [r["first_goal_against_s"] for r in rows if r["first_goal_against_s"] is not None]
    mean["first_goal_against_s"] = float(np.mean(firsts)) if firsts else None
    mean["matches_with_goal_against"] = len(firsts)
    mean["ball_seconds_per_region"] = {
        k: float(np.mean([r["ball_seconds_per_region"][k] for r in rows]))
        for k in rows[0]["ball_seconds_per_region"]
    }
    out = {
        "home": args.home,
        "opponent": args.opponent,
        "matches": args.matches,
        "seconds": args.seconds,
        "seed": args.seed,
        "physics": args.physics,
        "device": jax.devices()[0].device_kind,
        "compile_seconds": round(compile_s, 3),
        "wall_seconds": round(wall, 3),
        "env_steps_per_second": round(args.matches * steps / wall, 1),
        "mean": mean,
        "per_match": rows,
    }
    if args.json:
        json.dump(out, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(
            f"{args.home} vs {args.opponent}: {args.matches} matches of {args.seconds:g} s on "
            f"{out['device']}"
        )
        print(f"  goals for {mean['goals_for']:.2f}, against {mean['goals_against']:.2f} per match")
        print(
            f"  home possession {100 * mean['possession_home']:.1f} %, fitness f(x) "
            f"{mean['fitness']:.3f}"
        )
        fg = mean["first_goal_against_s"]
        print(
            f"  first goal against at {fg:.1f} s (mean of {len(firsts)})"
            if fg is not None
            else "  no goal against"
        )
        print(
            "  ball seconds per region: "
            + ", ".join(f"{k} {v:.1f}" for k, v in mean["ball_seconds_per_region"].items())
        )
        print(
            f"  compile {compile_s:.1f} s, play {wall:.1f} s ({out['env_steps_per_second']:.0f} "
            "env-steps/s)"
        )
    return 0
