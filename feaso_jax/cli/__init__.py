"""The ``feaso`` command: argument parsing, progress display and one thin function per
subcommand over ``feaso_jax.studies``."""

from feaso_jax.cli.main import main

__all__ = ["main"]
