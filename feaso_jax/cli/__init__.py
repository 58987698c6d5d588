"""The ``feaso`` command: one module per subcommand (its arguments, ``add``, and ``run``, which
calls ``feaso_jax.studies`` and prints), the argument types they share (``arguments``), what
they print while they work (``output``) and the entry point (``main``).

Importing the command is the first thing ``feaso`` does, so a Ctrl-C from here on ends it with
one line and exit code 130 (before, an interrupt while the command's modules were importing was
Python's traceback); ``main`` then installs the handler that says how to go on."""

import os
import signal
import sys


def _interrupted_while_starting(signum, frame):
    print("feaso: interrupted", file=sys.stderr, flush=True)
    os._exit(130)


signal.signal(signal.SIGINT, _interrupted_while_starting)

# after the handler: the import is the window it covers
from feaso_jax.cli.main import main  # noqa: E402

__all__ = ["main"]
