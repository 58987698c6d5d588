"""The ``feaso`` command: one module per subcommand (its arguments, ``add``, and ``run``, which
calls ``feaso_jax.studies`` and prints), the argument types they share (``arguments``), what
they print while they work (``output``) and the entry point (``main``)."""

from feaso_jax.cli.main import main

__all__ = ["main"]
