"""feaso_jax: FEASO (Larik & Haider, Soft Computing 2018) on batched MuJoCo matches in JAX.

Importing the package changes nothing in the process. The ``feaso`` command applies the CPU
set-up below before it plays; a library user who wants the same matches (and speed) calls it
first, before JAX computes anything."""

__all__ = ["configure_cpu"]


def configure_cpu() -> tuple[str, ...]:
    """The reproducible CPU set-up of the ``feaso`` command, for this process:

    - XLA's CPU flags (``xla_cpu.configure``): no YNNPACK fusions and code for AVX (no fused
      multiply-adds), each unless ``XLA_FLAGS`` already sets it, only with a jaxlib they were
      tested with. They take effect only if no JAX backend has started yet (a warning says so
      otherwise), and they apply to every computation of the process, not only feaso's;
    - JAX's CPU lowering of the threefry hash as straight-line code (``xla_cpu.unroll_threefry``):
      the same random bits, fewer kernels.

    Without it a match gives the same football but runs 1.9-2.9x slower on the CPU, and its
    last bits can depend on how many matches a call plays (docs/engine.md). Returns the flags
    added to ``XLA_FLAGS``."""
    from feaso_jax import xla_cpu

    added = xla_cpu.configure()
    xla_cpu.unroll_threefry()
    return added
