"""feaso_jax: FEASO (Larik & Haider, Soft Computing 2018) on batched MuJoCo matches in JAX.

The public API (docs/api.md), ``feaso_jax.api`` loaded on first use:

    evolve(config, out, seed)        an EA run into a run directory -> EvolveResult
    benchmark(strategy, config, out) the paper's protocol against KKBase on fresh matches
    search(out, ...)                 the map of the strategy box: Sobol points raced against KKBase
    sweep(config, out)               a grid of EA settings x seeds as one batch, summarised
    play(home, opponent, n, seconds) per-match measures as arrays
    fitness_function(opponents, ...) f(X (n, d), key) -> (n,) for an optimizer of one's own
    home_space(home)                 the box that optimizer searches
    configure_cpu()                  the command's reproducible CPU set-up

Importing the package changes nothing in the process and imports no JAX. The ``feaso`` command
applies the CPU set-up before it plays; a library user who wants the same matches (and speed)
calls it first, before JAX computes anything. Everything not listed in ``__all__`` is private
by convention."""

__all__ = [
    "EvolveResult",
    "benchmark",
    "configure_cpu",
    "evolve",
    "fitness_function",
    "home_space",
    "play",
    "search",
    "sweep",
]

_API = set(__all__) - {"configure_cpu"}
"""What ``feaso_jax.api`` holds (the rest of ``__all__`` is defined here)."""


def __getattr__(name: str):
    if name in _API:
        from feaso_jax import api

        return getattr(api, name)
    raise AttributeError(f"module 'feaso_jax' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)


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
