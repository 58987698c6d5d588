"""The argument types and parser pieces every subcommand shares."""

from __future__ import annotations

import argparse
import os
import textwrap
import time

from feaso_jax.errors import UserError


class Help(argparse.RawDescriptionHelpFormatter):
    """Help text with each option's default (where it has one worth telling) and the
    description and examples laid out as written."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (
            "%(default)" in text
            or default is None
            or default is False
            or default == []
            or default == argparse.SUPPRESS
            or not action.option_strings
        ):
            return text
        return f"{text} (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """argparse with bad input reported as one line and exit code 2 (docs/design.md §11)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", Help)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def engine(physics: str):
    """The pitch with the ``physics`` backend (``--physics``)."""
    from feaso_jax.engine.model import load_engine
    from feaso_jax.engine.params import EngineParams

    return load_engine(EngineParams(physics=physics))


def add_physics(p, with_default: bool = True) -> None:
    """``--physics``; without a default, the config's ``evaluation.physics`` unless given."""
    from feaso_jax.engine.params import PHYSICS

    p.add_argument(
        "--physics",
        choices=PHYSICS,
        default=PHYSICS[0] if with_default else None,
        help="the ball's physics: ball (MuJoCo's contact model for the one free body) or mjx "
        "(MJX's full pipeline, the reference engine); the same football"
        + ("" if with_default else " (default: the config's evaluation.physics)"),
    )


def physics_override(args) -> list[str]:
    """``--set`` with ``--physics`` added as ``evaluation.physics`` (the commands whose engine is
    the config's)."""
    return [*args.set, f'evaluation.physics="{args.physics}"'] if args.physics else list(args.set)


def old_spelling(p, flag: str, dest: str, **kwargs) -> None:
    """A flag's earlier spelling, still accepted for a release and left out of ``--help`` (one
    vocabulary: ``--opponent`` one team, ``--opponents`` several, ``--home`` a team, ``--side`` a
    side; ``tests/test_cli.py`` checks every subcommand against it)."""
    p.add_argument(flag, dest=dest, help=argparse.SUPPRESS, default=argparse.SUPPRESS, **kwargs)


def command(sub, name: str, description: str, examples: list[str], help: str, fill: bool = True):
    """The subcommand ``name`` with its one-line ``help`` (the list of ``feaso --help``), its
    ``description`` (wrapped to 100 columns unless ``fill`` is false: laid out as written) and
    its ``examples`` (each a whole command line) for its own --help."""
    return sub.add_parser(
        name,
        help=help,
        description=textwrap.fill(description, 100) if fill else description,
        epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
    )


MAX_COUNT = 10_000_000
"""The most of anything countable a flag may ask for (matches, points): more cannot be held."""


MAX_SECONDS = 3600.0
"""The longest match a flag may ask for, s (as the configs' match_seconds)."""


def bounded(convert, ok, wrong: str, out_of_range: str):
    """An argparse type: ``convert(text)`` (``wrong`` when it fails) that ``ok`` must accept
    (``out_of_range`` otherwise, formatted with the value)."""

    def parse(text):
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{wrong}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(out_of_range.format(v=text))
        return v

    return parse


positive_int = bounded(
    int,
    lambda v: 1 <= v <= MAX_COUNT,
    "expected a positive integer",
    f"expected a positive integer up to {MAX_COUNT}, got {{v}}",
)


index = bounded(
    int,
    lambda v: 0 <= v < 2**31,
    "expected a match index",
    "match index must be in [0, 2^31), got {v}",
)
"""A match index: 0 .. 2^31 - 1 (the jitted keys take an int32)."""
process_id = bounded(
    int,
    lambda v: 0 <= v < 65536,
    "expected a process number",
    "a process number must be in [0, 65536), got {v}",
)
"""A process of a distributed run: 0 .. N - 1."""


positive_float = bounded(
    float,
    lambda v: 0 < v <= MAX_SECONDS,
    "expected a positive number",
    f"expected a positive number of seconds up to {MAX_SECONDS:g}, got {{v}}",
)


seed = bounded(
    int,
    lambda v: -(2**31) <= v < 2**31,
    "expected an integer seed",
    "seed must be in [-2^31, 2^31), got {v}",
)
"""A run seed: an integer that fits the int32 the jitted match keys take."""


def path(text):
    """A file or directory argument (--out, --resume, --logs): any path but the empty one, which
    would otherwise quietly mean the default."""
    if not text:
        raise argparse.ArgumentTypeError("expected a path, got ''")
    return text


def checked_by(find):
    """An argparse type that accepts a team name ``find`` (a ``teams`` lookup) accepts, loading and
    tracing a team file now; its one-line error otherwise."""

    def check(text):
        try:
            find(text)
        except UserError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return text

    return check


def team_name(text):
    """A built-in team or PATH.py:NAME, a team from a file (loaded and traced now)."""
    from feaso_jax.teams import get_team

    return checked_by(get_team)(text)


def evolvable_team(text):
    """A team that declares a strategy space (``teams.home_team``), loaded and traced now."""
    from feaso_jax.teams import home_team

    return checked_by(home_team)(text)


class HomeSpec(str):
    """A ``--home`` value; ``strategy`` holds the loaded ``Strategy`` when it names a strategy
    file."""

    strategy = None

    def home_side(self, keys):
        """The home team and its per-match parameters (``teams.home_side``) for ``keys``."""
        from feaso_jax.teams import home_side

        if self.strategy is not None:
            return home_side("file", keys, self.strategy.x, self.strategy.team)
        return home_side(str(self), keys)

    @property
    def display_name(self) -> str:
        """KKEvolved (a strategy file), KKBase, KKRandom, or the scripted team's name."""
        if self.strategy is not None:
            return "KKEvolved"
        return {"base": "KKBase", "random": "KKRandom"}.get(str(self), str(self))


def home_spec(text):
    """base | random | PATH.json (a strategy file, loaded and validated now) | a shipped
    strategy's name | a built-in team | PATH.py:NAME (a team from a file, loaded and traced now)."""
    from feaso_jax import shipped
    from feaso_jax.teams import TEAMS, is_file_spec
    from feaso_jax.teams.strategy import StrategyFileError, load_strategy

    spec = HomeSpec(text)
    if text in ("base", "random") or text in TEAMS:
        return spec
    if is_file_spec(text):
        team_name(text)
        return spec
    path = shipped.resolve(text, "strategy")
    if text.endswith(".json") or path.exists():
        try:
            spec.strategy = load_strategy(path)
        except StrategyFileError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return spec
    raise argparse.ArgumentTypeError(
        f"unknown home {text!r} (base, random, a strategy .json file, a shipped strategy "
        f"({', '.join(shipped.names('strategy'))}), PATH.py:NAME for a team file, or one of "
        f"{', '.join(sorted(TEAMS))})"
    )


def config_path(text):
    """--config: a TOML file, or the name of a shipped config (``feaso_jax.shipped``: paper,
    robust, quick, ...)."""
    from feaso_jax import shipped

    return str(shipped.resolve(text, "config"))


def strategy_source(text):
    """--strategy: a strategy .json file, a run directory (its best.json), or a shipped strategy
    by name (``feaso_jax.shipped``), loaded and validated while the arguments are parsed, before
    any match is played."""
    from feaso_jax.teams.strategy import StrategyFileError, named_strategy

    try:
        file, strategy, run_dir = named_strategy(text)
        return str(file), strategy, run_dir
    except StrategyFileError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def opponent_list(text):
    """--opponents: "all" (the five opponents) or a comma-separated list of team names."""
    from feaso_jax.teams.opponents import OPPONENTS

    if text == "all":
        return tuple(t.name for t in OPPONENTS)
    names = tuple(n.strip() for n in text.split(","))
    for n in names:
        team_name(n)
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"lists a team twice: {text!r}")
    return names


def option(p, flag: str, kind, help: str, default=None, **more):
    """The option ``flag`` with one value, read by ``kind`` (an argparse type: a function of the
    text), ``default`` where it is not given; ``more``: any other ``add_argument`` keyword
    (``metavar``, ``required``, ``choices``, ``action``)."""
    return p.add_argument(flag, type=kind, default=default, help=help, **more)


def count(p, flag: str, help: str, default=None):
    """The option ``flag`` with a number of things (matches, points, rounds): a positive integer
    (``positive_int``), ``default`` where it is not given."""
    return option(p, flag, positive_int, help, default)


def switch(p, flag: str, help: str):
    """The option ``flag`` without a value: true where it is given (``--json``, ``--log-json``)."""
    return p.add_argument(flag, action="store_true", help=help)


def add_config(p, help: str):
    """``--config``: a TOML file or a shipped config's name (``config_path``); none unless
    given."""
    return option(p, "--config", config_path, help)


def add_set(p, help: str):
    """``--set TABLE.KEY=VALUE``, repeatable: one config value overridden each time, in the order
    given (``[]`` unless given)."""
    return p.add_argument(
        "--set", action="append", default=[], metavar="TABLE.KEY=VALUE", help=help
    )


def stamped_dir(kind: str = "") -> str:
    """The default output directory of a command: ``runs/<kind>-<time>`` (``runs/<time>`` without
    a kind), the local time to the second."""
    return os.path.join("runs", (f"{kind}-" if kind else "") + time.strftime("%Y%m%d-%H%M%S"))


def add_out(p, help: str, **more):
    """``--out``: where the results go (``path``); none unless given, or as ``more`` says
    (``default``, ``required``, ``metavar``)."""
    return option(p, "--out", path, help, **more)


def add_resume(p, help: str):
    """``--resume DIR``: the directory of a stopped run, sweep or search to go on with."""
    return option(p, "--resume", path, help, metavar="DIR")


def add_seed(p, help: str, default=None):
    """``--seed``: an integer seed of the int32 the match keys take (``seed``)."""
    return option(p, "--seed", seed, help, default)


def add_seconds(p, help: str, default=None):
    """``--seconds``: the game time of a match, s (``positive_float``)."""
    return option(p, "--seconds", positive_float, help, default)


def add_matches(p, help: str, default=None):
    """``--matches``: a number of matches (``positive_int``)."""
    return count(p, "--matches", help, default)


def add_batch_size(p, help: str):
    """``--batch-size``: matches per device call (``positive_int``); none unless given, each
    command's own batch."""
    return count(p, "--batch-size", help)


def add_opponents(p, help: str):
    """``--opponents``: several teams, comma-separated, or all (``opponent_list``); none unless
    given."""
    return option(p, "--opponents", opponent_list, help)


def add_opponent(p, help: str):
    """``--opponent``: one team (``team_name``), direct unless given."""
    return option(p, "--opponent", team_name, help, "direct")


def add_home(p, help: str, kind=home_spec, default="base"):
    """``--home``: the home team, read by ``kind`` (``home_spec``: KKBase unless given; or
    ``evolvable_team``, a team with a strategy space)."""
    return option(p, "--home", kind, help, default)


def add_processes(p) -> None:
    """``--coordinator``, ``--num-processes`` and ``--process-id``: this process as one of several
    that play one run together (``jax.distributed``; each also an environment variable)."""
    p.add_argument(
        "--coordinator",
        default=None,
        help="HOST:PORT of process 0 to run as one of several processes (jax.distributed), or "
        "slurm; also $FEASO_COORDINATOR",
    )
    count(p, "--num-processes", "how many processes take part (also $FEASO_NUM_PROCESSES)")
    option(
        p,
        "--process-id",
        process_id,
        "this process, 0 .. N-1 (also $FEASO_PROCESS_ID); 0 writes the run directory",
    )
