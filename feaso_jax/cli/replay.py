"""`feaso replay`: one match of ``feaso match`` as a SimSpark monitor log or a GIF."""

from __future__ import annotations

from pathlib import Path

from feaso_jax.cli import arguments as arg
from feaso_jax.errors import UserError

DESCRIPTION = (
    "Play one match (match --match of `feaso match --seed K`) and write it as a SimSpark monitor "
    "log for RoboViz, or as a GIF."
)
"""What the subcommand does (its --help)."""

EXAMPLES = [
    "feaso replay --home robust-direct --opponent champion --out match.log.gz",
    "feaso replay --seconds 60 --out match.gif",
]
"""Command lines for its --help."""


def add(sub) -> None:
    """The ``replay`` subcommand's arguments."""
    r = arg.command(
        sub,
        "replay",
        DESCRIPTION,
        EXAMPLES,
        "play one match and write it as a SimSpark log (RoboViz) or a GIF",
    )
    arg.add_home(r, "base (KKBase), random (KKRandom), a strategy .json file or a scripted team")
    arg.add_opponent(r, "opponent (right) team")
    arg.add_seed(r, "the match is match --match of `feaso match --seed K`", 0)
    arg.option(r, "--match", arg.index, "index of the match under that seed", 0)
    arg.add_seconds(r, "game time, s", 300.0)
    arg.add_out(r, "FILE.log or FILE.log.gz (SimSpark monitor log) or FILE.gif", required=True)
    arg.add_physics(r)
    r.set_defaults(func=run)


def run(args) -> int:
    import jax
    import jax.numpy as jnp

    from feaso_jax.engine import rollout
    from feaso_jax.evaluation import batching
    from feaso_jax.logs import simspark_writer
    from feaso_jax.studies.plots import replay_gif
    from feaso_jax.teams import get_team

    out = Path(args.out)
    kind = (
        "gif"
        if out.suffix == ".gif"
        else "log"
        if out.suffix == ".log" or out.name.endswith(".log.gz")
        else None
    )
    if kind is None:
        raise UserError(f"--out {out}: expected a .log, .log.gz or .gif file")
    from feaso_jax.files import writable_output

    writable_output(out, empty_dir=False)
    engine = arg.engine(args.physics)
    # match i of `feaso match --seed K`, played in a whole SIMD vector of copies (batching.LANES) as
    # every match of `feaso match` is, so that it is the very same match on the CPU too
    keys = jnp.repeat(
        rollout.match_keys(args.seed, jnp.arange(args.match, args.match + 1)),
        batching.LANES,
        axis=0,
    )
    home, hp = args.home.home_side(keys)
    stats, frames = jax.device_get(
        rollout.play_matches(
            engine, home, get_team(args.opponent), hp, (), keys, args.seconds, record=True
        )
    )
    frames = jax.tree.map(lambda a: a[0], frames)
    names = (args.home.display_name, args.opponent)
    if kind == "gif":
        replay_gif(frames, out, title=f"{names[0]} vs {names[1]}")
    else:
        simspark_writer.write(out, frames, names)
    g = stats.goals[0]
    print(
        f"wrote {out}: {names[0]} {int(g[0])} : {int(g[1])} {names[1]}, {args.seconds:g} s (seed "
        f"{args.seed}, match {args.match})"
    )
    return 0
