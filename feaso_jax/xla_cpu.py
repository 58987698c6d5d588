"""XLA's CPU code generation set up for matches: the same result at every call size, and faster.

Two things made a match's last bits depend on how many matches its call played (jaxlib 0.10.2,
2-core x86-64 CPU), and in a chaotic game one last bit grows into another match (5 of the first
64 of 30-s matches ended differently between calls of 64 and 256):

- XLA hands an element-wise + reduce fusion above some size to the YNNPACK library
  (``__ynn_fusion`` in the optimized HLO), which sums in another order than XLA's own loops:
  the sums over 2 or 3 coordinates and over the ball's 35 contacts changed at 64 matches.
- LLVM contracts ``a*b + c`` into one fused multiply-add in some of the generated loops and not
  in others, which ones depending on the sizes (a call of 16 differed from one of 32).

The flags of ``flags_for`` turn both off: no YNNPACK fusions, and code for AVX (no FMA
instructions). Every match of a call padded to whole SIMD vectors (``evaluation.batching.LANES``) is
then bit-identical, frame by frame, at every call size from 16 to 1 024 (``tests/test_rollout.py``),
and the full match runs about 2x faster at 256 and 1 024 matches per call than with the library (its
call overhead outweighed its work on arrays of 2, 3 or 35 numbers); the FMA-free code costs 5-10 %
of that (``docs/engine.md``, throughput).

XLA reads ``XLA_FLAGS`` once, when the first backend starts, so the ``feaso`` command sets them
before anything else (``feaso_jax.configure_cpu`` for a library user; importing the package sets
nothing): each flag unless the user set it, only with a jaxlib they were tested with (XLA
aborts on a flag it does not know), the ISA flag only on x86-64. They change nothing on a GPU.

A third setting is JAX's, not XLA's: ``unroll_threefry`` (the same set-up) lowers the threefry
hash behind every random draw as straight-line code on the CPU too.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings

YNN_OFF = "--xla_cpu_experimental_ynn_fusion_type="
"""No YNNPACK fusions (the flag's value lists the fusion kinds given to the library: none;
jaxlib 0.10.2's default is ``reduce``, which ``=reduce`` restores)."""

NO_FMA = "--xla_cpu_max_isa=AVX"
"""Generate code for AVX at most: AVX2's fused multiply-add instructions never appear."""

TESTED_JAXLIB = ("0.10.2", "0.11.2")
"""jaxlib versions whose XLA knows these flags (an unknown flag in XLA_FLAGS aborts the process)
and under which they make a match the same at every call size (``tests/test_rollout.py``): the
bottom and the top of the dependency range."""


def flags_for(machine: str) -> tuple[str, ...]:
    """The flags for a CPU of this architecture (``platform.machine()``)."""
    return (YNN_OFF, NO_FMA) if machine.lower() in ("x86_64", "amd64") else (YNN_OFF,)


def configure(environ=os.environ, machine: str | None = None) -> tuple[str, ...]:
    """Add to ``environ["XLA_FLAGS"]`` each of this machine's flags whose setting the user has not
    chosen; returns the flags added (none with an untested jaxlib). A CPU backend already
    running keeps its settings, with a warning."""
    try:
        import jaxlib

        if jaxlib.__version__ not in TESTED_JAXLIB:
            return ()
    except (ImportError, AttributeError):
        return ()
    present = environ.get("XLA_FLAGS", "")
    added = tuple(
        f for f in flags_for(machine or platform.machine()) if f.split("=")[0] not in present
    )
    if not added:
        return ()
    environ["XLA_FLAGS"] = " ".join([present, *added]).strip()
    # no backend can have started, and importing JAX here would cost every process 2-3 s
    if "jax" not in sys.modules:
        return added
    from jax._src import xla_bridge

    if xla_bridge.backends_are_initialized():
        warnings.warn(
            "JAX's backends started before feaso_jax.configure_cpu(), so XLA's CPU code keeps its "
            "defaults: matches are slower and bit-identical only at the same call size (call it "
            "before using JAX)",
            stacklevel=3,
        )
    return added


def unroll_threefry() -> bool:
    """Lower JAX's threefry-2x32 hash for the CPU as straight-line code, JAX's own rule for every
    other platform, instead of its CPU rule: a loop over the hash's five groups of rounds. The
    bits are the same (the same hash: ``tests/test_rollout.py`` compares draws with plain JAX's),
    so every match is too; what changes is the code. A decision step draws from six keys (the
    step's split, the kick's direction and power, the falls and get-up times), and each loop
    brought its own loop thunks and copies of its state: the 2-core CPU ran 1 031 thunks per
    decision step with them and 415 without (``perf/step_latency.py --profile``, jax 0.10.2,
    docs/engine.md). Returns whether the rule was registered (False where this JAX no longer
    has it: then draws keep JAX's CPU loop, the same bits, slower)."""
    try:  # JAX's internals as of jax 0.10.2: a JAX that moved them keeps its own CPU rule
        from jax._src.random.threefry2x32 import _threefry2x32_lowering_rule as straight_line
        from jax.extend.core.primitives import threefry2x32_p
        from jax.interpreters import mlir
    except ImportError:
        return False
    mlir.register_lowering(threefry2x32_p, straight_line, platform="cpu")
    return True
