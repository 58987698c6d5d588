"""The ``feaso`` command: the parser of every subcommand, and the one place where a user's
mistake becomes one line and exit code 2, Ctrl-C a line saying how to go on, and a closed pipe
a quiet end (docs/design.md §11)."""

from __future__ import annotations

import argparse
import os
import sys

from feaso_jax.cli import arguments as arg
from feaso_jax.cli import (
    benchmark,
    evolve,
    export,
    formation,
    match,
    opponents,
    output,
    pick,
    replay,
    score,
    scout,
    search,
    sweep,
)
from feaso_jax.errors import UserError

SUBCOMMANDS = (
    match,
    opponents,
    evolve,
    pick,
    sweep,
    benchmark,
    search,
    score,
    scout,
    replay,
    formation,
    export,
)
"""The subcommands in the order ``feaso --help`` lists them: each a module of this package with
``add(sub)`` (its arguments, ``func`` its ``run(args) -> exit code``)."""


def build_parser() -> argparse.ArgumentParser:
    parser = arg.Parser(prog="feaso", description="FEASO on a batched MuJoCo MJX soccer engine")
    from feaso_jax.studies.provenance import version

    parser.add_argument("--version", action="version", version=f"feaso {version() or 'unknown'}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=arg.Parser)
    for module in SUBCOMMANDS:
        module.add(sub)
    return parser


def main(argv=None) -> int:
    """Run one subcommand. A user's mistake (``errors.UserError``) is one line and exit code 2;
    Ctrl-C ends with a line saying how to continue (exit 130); a closed stdout (``| head``)
    ends quietly; a write the system refuses (a full disk, ``ulimit -f``) is one line and exit
    code 1, the file it was writing left as it was (``files.atomic_output``)."""
    from feaso_jax import xla_cpu

    interrupts = output.Interrupts("feaso")
    # a Ctrl-C until the arguments are read ends at once (``feaso_jax.cli``'s handler): parsing a
    # team name imports JAX, and an interrupt raised inside its native modules' import aborts or
    # crashes the process
    try:
        # XLA's CPU flags, before any JAX backend starts (feaso_jax.configure_cpu)
        xla_cpu.configure()
        args = build_parser().parse_args(argv)
        xla_cpu.unroll_threefry()  # and the threefry lowering, before anything is lowered
    # the handler above replaced by the caller's (main called from Python)
    except KeyboardInterrupt:
        print("feaso: interrupted", file=sys.stderr, flush=True)
        os._exit(130)
    # an argument's path the system cannot even look at (a name over 255 bytes)
    except OSError as e:
        print(f"feaso: error: {_system_refusal(e)}", file=sys.stderr)
        return 2
    from feaso_jax import compile_cache

    prog = interrupts.prog = f"feaso {args.command}"
    # from here a Ctrl-C is a KeyboardInterrupt, and the line says how to go on
    interrupts.install()
    try:
        with output.warnings_as_lines(prog):
            compile_cache.enable()
            code = args.func(args)
            sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
        return code
    except UserError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        interrupts.handled = True
        where = getattr(args, "run_dir", None)
        hint = getattr(args, "interrupted_hint", None) or (
            f"continue with feaso {args.command} --resume {where}" if where else None
        )
        print(f"{prog}: interrupted" + (f"; {hint}" if hint else ""), file=sys.stderr, flush=True)
        sys.stdout.flush()
        # at once: tearing JAX down in the middle of a compile can crash the interpreter
        os._exit(130)
    except BrokenPipeError:
        # the reader went away: point stdout at nothing so the interpreter's final flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    # the machine refused (a full disk, a file size limit): outputs are whole or absent
    except OSError as e:
        print(f"{prog}: error: {_system_refusal(e)}", file=sys.stderr)
        return 1


def _system_refusal(e: OSError) -> str:
    """What the system refused, and on which path: ``File name too long: PATH``."""
    return f"{e.strerror or e}" + (f": {e.filename}" if e.filename else "")


if __name__ == "__main__":
    sys.exit(main())
