"""`feaso score`: the engine's statistics and fitness of real SimSpark and rcssserver logs."""

from __future__ import annotations

import json
import os
import sys

from feaso_jax.cli import arguments as arg

DESCRIPTION = (
    "Score real matches with the engine's statistics and fitness: SimSpark monitor logs and "
    "rcssserver 2D .rcg logs, plain or compressed, single files, archives or directories."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso score match.log.gz --side right",
    "feaso score competition.tar.bz2 --json",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``score`` subcommand's arguments."""
    sc = arg.command(
        sub,
        "score",
        DESCRIPTION,
        EXAMPLES,
        "statistics and fitness of real SimSpark (.log) or rcssserver 2D (.rcg) match logs, "
        "one or many (archives, directories)",
    )
    sc.add_argument(
        "paths",
        nargs="+",
        metavar="PATH",
        help="a SimSpark monitor log or an .rcg game log (plain, .gz or .bz2), a directory of logs "
        "(recursively), or an archive of them (.zip, .tar, .tar.gz/.tgz, .tar.bz2); several logs: "
        "one line per match and the mean with a 95 %% confidence interval",
    )
    sc.add_argument(
        "--side",
        choices=("left", "right"),
        default="left",
        help="the side of the team the fitness is for",
    )
    arg.old_spelling(sc, "--home", "side", choices=("left", "right"))
    arg.switch(sc, "--json", "print the statistics as JSON")
    sc.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax import logs
    from feaso_jax.files import finite
    from feaso_jax.logs import score, sources
    from feaso_jax.studies.significance import mean_ci

    def warn(message):
        print(f"feaso score: warning: {message}", file=sys.stderr)

    explicit = {os.fspath(p) for p in args.paths}  # a bad log named on the command line is an error
    single = None  # one log named alone: the full report, as before archives
    matches, found = [], 0
    for name, rows in sources.match_logs(args.paths, warn):
        found += 1
        try:
            info, frames = logs.read(name, rows)
            stats, dt = score.score_frames(frames, info, args.side, name)
        except logs.LogFormatError as e:
            if name in explicit:
                raise
            warn(f"{e}; skipped")
            continue
        out = score.report(name, info, args.side, stats, dt)
        if not out["counted_seconds"]:
            warn(
                f"{name}: the ball is never in play (play modes "
                f"{', '.join(info.play_modes) or 'none'}); its statistics count nothing and its "
                f"fitness {out['fitness']:.3f} says nothing of the teams"
            )
        matches.append(out)
        if single is None:
            single = len(args.paths) == 1 and name == os.fspath(args.paths[0])
        t = out["teams"]
        if not single and not args.json:
            print(
                f"{name}: {t['home'] or '?'} {out['goals_for']} : {out['goals_against']} "
                f"{t['opponent'] or '?'}, goals against {out['goals_against']}, fitness "
                f"{out['fitness']:.3f}",
                flush=True,
            )
    if not matches:
        raise logs.LogFormatError(
            ", ".join(map(os.fspath, args.paths)),
            None,
            f"none of the {found} match logs could be read (see the warnings)"
            if found
            else "no match logs (.log or .rcg: plain, .gz or .bz2; or archives of them)",
        )
    if single:
        out, t = matches[0], matches[0]["teams"]
        if args.json:
            json.dump(out, sys.stdout, indent=1)
            sys.stdout.write("\n")
            return 0
        print(
            f"{out['file']} ({out['format']}, {out['frames']} frames): {t['home'] or '?'} (home, "
            f"{args.side}) {out['score']['home']} : {out['score']['opponent']} "
            f"{t['opponent'] or '?'}"
        )
        print(f"  players: {out['players']['home']} home, {out['players']['opponent']} opponent")
        print(f"  play modes: {' -> '.join(out['play_modes'])}")
        fg = out["first_goal_against_s"]
        print(
            f"  home possession {100 * out['possession_home']:.1f} %, first goal against "
            f"{'at %.1f s' % fg if fg is not None else 'none'}"
        )
        print(
            "  ball seconds per region: "
            + ", ".join(f"{k} {v:.1f}" for k, v in out["ball_seconds_per_region"].items())
        )
        print(
            f"  fitness f(x) {out['fitness']:.3f} = "
            + " ".join(f"{k} {v:.3f}" for k, v in out["fitness_terms"].items())
        )
        return 0
    keys = ("goals_for", "goals_against", "fitness")
    summary = {"matches": len(matches), "home_side": args.side, "confidence": 0.95}
    for k in keys:  # nan (no interval from one match) is null in JSON
        summary[k] = finite(mean_ci([float(m[k]) for m in matches], 0.95))
    if args.json:
        json.dump({"matches": matches, "summary": summary}, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    print(
        f"{len(matches)} match{'es' if len(matches) > 1 else ''}, home {args.side}: mean per match "
        "[95 % confidence interval]"
    )
    for k in keys:
        s = summary[k]
        ci = (
            f"[{s['low']:.3f}, {s['high']:.3f}]"
            if s["low"] is not None
            else "[no interval from one match]"
        )
        print(f"  {k.replace('_', ' '):13s} {s['mean']:.3f} {ci}")
    return 0
