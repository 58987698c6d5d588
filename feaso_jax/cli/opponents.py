"""`feaso opponents`: the teams, one line each; with ``--profile``, how each opponent attacks."""

from __future__ import annotations

import json
import sys

from feaso_jax.cli import arguments as arg

DESCRIPTION = (
    "List the built-in opponents; with --profile, play each against statue, KKBase and KKRandom "
    "and tabulate how it attacks (kicks, passes, scoring distance, goals)."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso opponents",
    "feaso opponents --profile --matches 128 --seconds 300 --opponents swarm,wings",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``opponents`` subcommand's arguments."""
    o = arg.command(
        sub, "opponents", DESCRIPTION, EXAMPLES, "list the opponent teams, one line each"
    )
    arg.switch(o, "--json", "print the list (or the profile) as JSON")
    arg.switch(
        o,
        "--profile",
        "play each opponent against statue, KKBase and KKRandom and tabulate how it attacks",
    )
    arg.add_matches(o, "matches per row of the profile", 64)
    arg.add_seconds(o, "game time per profile match, s", 120.0)
    arg.add_seed(o, "seed of the profile's matches", 0)
    arg.add_opponents(o, "comma-separated teams to profile (default: the five opponents)")
    arg.old_spelling(o, "--opponent", "one_by_one", type=arg.team_name, action="append")
    arg.add_physics(o)
    o.set_defaults(func=run)


def run(args) -> int:
    from feaso_jax.teams import TEAMS, get_team
    from feaso_jax.teams.opponents import OPPONENTS, TRAINING_OPPONENT

    if args.profile:
        names = args.opponents or getattr(args, "one_by_one", None)
        return _profile_opponents(args, [get_team(n) for n in names] if names else OPPONENTS)

    from feaso_jax.teams.home import HOME
    from feaso_jax.teams.styles import STYLES

    def role(t):
        if t is TRAINING_OPPONENT:
            return "training"
        return (
            "opponent"
            if t in OPPONENTS
            else "home team"
            if t is HOME
            else "style space"
            if t is STYLES
            else "test team"
        )

    rows = []
    for t in TEAMS.values():
        speed, kick_noise = t.skill(t.default_params)
        rows.append(
            {
                "name": t.name,
                "role": role(t),
                "speed": float(speed),
                "kick_noise": float(kick_noise),
                "description": t.description,
            }
        )
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        tag = {
            "training": " (training)",
            "test team": " (test team)",
            "home team": " (the home team)",
        }.get(r["role"], "")
        skill = f"speed x{r['speed']:g}, kick noise x{r['kick_noise']:g}" + (
            " at its seed" if r["role"] == "style space" else ""
        )
        print(f"{r['name']:<{width}}  {r['description']}{tag}; {skill}")
    return 0


def _profile_opponents(args, opponents) -> int:
    import jax

    from feaso_jax.teams import profile

    rows = profile.profile(
        arg.engine(args.physics),
        list(opponents),
        matches=args.matches,
        seconds=args.seconds,
        seed=args.seed,
    )
    if args.json:
        json.dump({"device": jax.devices()[0].device_kind, "rows": rows}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(
            f"{args.matches} matches of {args.seconds:g} s per row on "
            f"{jax.devices()[0].device_kind}; means per match"
        )
        print(profile.markdown(rows))
    return 0
