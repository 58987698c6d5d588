"""The `feaso` command."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


class _Parser(argparse.ArgumentParser):
    """argparse with bad input reported as one line and exit code 2 (design.md §11)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def _positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return v


def _team_name(text):
    from feaso_jax.teams import TEAMS

    if text not in TEAMS:
        raise argparse.ArgumentTypeError(f"unknown team {text!r} (choose from {', '.join(sorted(TEAMS))})")
    return text


class _HomeSpec(str):
    """A ``--home`` value; ``strategy`` holds the loaded vector when it names a strategy file."""

    strategy = None


def _home_spec(text):
    """base | random | PATH.json (a strategy file, loaded and validated now) | a scripted team."""
    from feaso_jax.strategy import StrategyFileError, load_strategy
    from feaso_jax.teams import TEAMS

    spec = _HomeSpec(text)
    if text in ("base", "random") or text in TEAMS:
        return spec
    if text.endswith(".json") or os.path.exists(text):
        try:
            spec.strategy = load_strategy(text)
        except StrategyFileError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return spec
    raise argparse.ArgumentTypeError(
        f"unknown home {text!r} (base, random, a strategy .json file, or one of {', '.join(sorted(TEAMS))})"
    )


def _home_team(spec: _HomeSpec, keys):
    """The home team and its per-match parameters for ``spec`` (see ``_home_spec``)."""
    import jax
    import jax.numpy as jnp

    from feaso_jax.teams import TEAMS, home

    n = keys.shape[0]
    if spec in TEAMS:
        return TEAMS[spec], ()
    if spec == "random":  # KKRandom: a new draw per match, from that match's own key
        return home.HOME, jax.vmap(lambda k: home.random_strategies(jax.random.fold_in(k, 1), 1)[0])(keys)
    x = home.SEED if spec == "base" else jnp.asarray(spec.strategy)
    return home.HOME, jnp.broadcast_to(x, (n, x.shape[0]))


def _progress(done, total, t0, stream=sys.stderr):
    if stream.isatty():
        rate = done / max(time.perf_counter() - t0, 1e-9)
        stream.write(f"\r{done}/{total} matches, {rate:.1f} matches/s")
        stream.flush()
        if done == total:
            stream.write("\n")


def cmd_match(args) -> int:
    import jax
    import jax.numpy as jnp
    import numpy as np

    from feaso_jax.engine import rollout
    from feaso_jax.engine.model import load_engine
    from feaso_jax.stats import summaries
    from feaso_jax.teams import get_team

    engine = load_engine()
    away = get_team(args.opponent)
    batch = min(args.batch_size or args.matches, args.matches)
    all_keys = rollout.match_keys(args.seed, jnp.arange(args.matches))
    home, all_hp = _home_team(args.home, all_keys)
    compiled, compile_s = None, 0.0
    rows, t0 = [], time.perf_counter()
    for start in range(0, args.matches, batch):
        # pad the last chunk with copies of its last match so one compiled kernel serves all
        idx = jnp.minimum(jnp.arange(start, start + batch), args.matches - 1)
        keys, hp = all_keys[idx], jax.tree.map(lambda a: a[idx], all_hp)
        n = min(batch, args.matches - start)
        if compiled is None:
            compiled, compile_s = rollout.compile_matches(engine, home, away, hp, (), keys, args.seconds)
            t0 = time.perf_counter()
        stats = jax.block_until_ready(compiled(hp, (), keys))
        rows += summaries(stats, engine.decision_dt)[:n]
        _progress(len(rows), args.matches, t0)
    wall = time.perf_counter() - t0
    steps = engine.steps_for(args.seconds) * engine.params.decision_steps
    mean = {
        key: float(np.mean([r[key] for r in rows]))
        for key in ("goals_for", "goals_against", "possession_home", "counted_seconds", "fitness")
    }
    firsts = [r["first_goal_against_s"] for r in rows if r["first_goal_against_s"] is not None]
    mean["first_goal_against_s"] = float(np.mean(firsts)) if firsts else None
    mean["matches_with_goal_against"] = len(firsts)
    mean["ball_seconds_per_region"] = {
        k: float(np.mean([r["ball_seconds_per_region"][k] for r in rows])) for k in rows[0]["ball_seconds_per_region"]
    }
    out = {
        "home": args.home,
        "opponent": args.opponent,
        "matches": args.matches,
        "seconds": args.seconds,
        "seed": args.seed,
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
        print(f"{args.home} vs {args.opponent}: {args.matches} matches of {args.seconds:g} s on {out['device']}")
        print(f"  goals for {mean['goals_for']:.2f}, against {mean['goals_against']:.2f} per match")
        print(f"  home possession {100 * mean['possession_home']:.1f} %, fitness f(x) {mean['fitness']:.3f}")
        fg = mean["first_goal_against_s"]
        print(f"  first goal against at {fg:.1f} s (mean of {len(firsts)})" if fg is not None else "  no goal against")
        print("  ball seconds per region: " + ", ".join(f"{k} {v:.1f}" for k, v in mean["ball_seconds_per_region"].items()))
        print(f"  compile {compile_s:.1f} s, play {wall:.1f} s ({out['env_steps_per_second']:.0f} env-steps/s)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="feaso", description="FEASO on a batched MuJoCo MJX soccer engine")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    m = sub.add_parser("match", help="play N matches in one batch and report their statistics")
    m.add_argument(
        "--home", type=_home_spec, default="base", help="home (left) team: base (KKBase), random (KKRandom), a strategy .json, or a scripted team"
    )
    m.add_argument("--opponent", type=_team_name, default="chaser", help="opponent (right) team")
    m.add_argument("--matches", type=_positive_int, default=8, help="number of matches")
    m.add_argument("--seconds", type=_positive_float, default=300.0, help="game time per match, s")
    m.add_argument("--seed", type=int, default=0, help="run seed; match i uses key fold_in(seed, i)")
    m.add_argument("--batch-size", type=_positive_int, default=None, help="matches per device call (default: all)")
    m.add_argument("--json", action="store_true", help="print the statistics as JSON (format in README)")
    m.set_defaults(func=cmd_match)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from feaso_jax import compile_cache

    compile_cache.enable()
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
