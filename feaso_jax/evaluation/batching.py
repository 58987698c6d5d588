"""Matches in device calls: how many per call, padded to whole SIMD vectors, compiled once per
shape, sharded over a device mesh, and every result on every process (``play_batches``, the
one batching routine: the EA's generations, the benchmark, the landscape, ``feaso match``).

The engine (``engine.rollout``) plays the matches it is given as one jitted, vmapped call; what
a call holds is decided here, so that a match's result depends on neither (``LANES``).
"""

from __future__ import annotations

import time
import warnings

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from feaso_jax.engine import rollout
from feaso_jax.engine.model import Engine
from feaso_jax.engine.policy import Team
from feaso_jax.engine.stats import invalid_warning


def compile_matches(
    engine: Engine, home: Team, away: Team, home_params, away_params, keys, seconds: float
):
    """Compile the batched match ahead of time for these shapes (and shardings), once per process.

    Returns (compiled function of (home_params, away_params, keys), seconds spent compiling now:
    0 when this process compiled it before); with the persistent cache on
    (``feaso_jax.compile_cache``) a second process loads it.
    """
    t0 = time.perf_counter()
    fn = rollout.batched(engine, home, away, engine.steps_for(seconds), False)
    leaves, tree = jax.tree.flatten((home_params, away_params, keys))
    signature = (
        fn,
        tree,
        tuple((a.shape, str(a.dtype), getattr(a, "sharding", None)) for a in leaves),
    )
    if signature not in _COMPILED:
        if len(_COMPILED) >= 64:
            _COMPILED.pop(next(iter(_COMPILED)))
        _COMPILED[signature] = fn.lower(home_params, away_params, keys).compile()
    return _COMPILED[signature], time.perf_counter() - t0


_COMPILED: dict = {}
"""Compiled batched matches by (jitted match, argument shapes, dtypes and shardings), oldest
first."""


LANES = 16
"""Every device's share of a call is padded to a multiple of this many matches. XLA's CPU code
runs an elementwise loop in SIMD vectors (up to 16 float32 lanes with AVX-512) and the last
(size mod width) elements in scalar code, which rounds differently in the last bit (fused
multiply-adds in one and not the other); a match in that scalar tail of a batch of 6 and in a
vector of a batch of 24 could then end one possession count apart (seen in tests/test_sweep.py
before this padding). With whole vectors only and ``feaso_jax.xla_cpu``'s flags, a match's
result is the same in a call of any size, alone, packed with other runs, or on any number of
devices (tests/test_rollout.py: calls of 16, 64 and 256, frame by frame); it never depends on
the other matches of its call."""


CPU_CALL_LIMIT = 1024
"""The most matches one device call plays on a CPU. With jax 0.10.2's XLA on the 2-core CPU a
single call of ~3 000 short matches never returns (every Eigen worker idle, the host waiting in
``block_until_ready``), while 2 600 finish; throughput is already at its best near 1 024 (the
throughput table), so every CPU call is cut to this size, which costs nothing."""


def call_size(batch_size: int, total: int, devices=None) -> int:
    """The matches per device call for ``total`` matches asked in calls of ``batch_size`` (0: all
    at once), at most ``CPU_CALL_LIMIT`` per CPU device."""
    size = min(batch_size or total, total)
    devices = jax.devices() if devices is None else devices
    limit = CPU_CALL_LIMIT * len(devices)
    if devices[0].platform == "cpu" and size > limit:
        # as few calls as the limit allows, of equal size (little padding)
        calls = -(-total // limit)
        size = -(-total // calls)
    return max(size, 1)


def play_batches(
    engine: Engine,
    home: Team,
    away: Team,
    home_params,
    away_params,
    keys,
    seconds: float,
    batch_size: int = 0,
    mesh: Mesh | None = None,
    on_batch=None,
):
    """The one batching routine: ``len(keys)`` matches (per-match parameters of each side with a
    leading batch axis, or ``()``) in device calls of at most ``batch_size`` (0: all at once; on a
    CPU at most ``CPU_CALL_LIMIT`` per device), compiled once. Every call is padded to
    whole ``LANES`` per device, and the last to the call size, with copies of the last
    match, whose results are dropped: a match's result does not depend on how many were asked
    for, on the other matches or on the device. Over a ``mesh`` each call's matches are sharded
    on ``"matches"`` and every process gets every result.

    ``on_batch(done, total)`` is called after each device call (a progress display). A side
    whose policy gave non-finite decisions is a warning (``stats.invalid_warning``). Returns
    (``MatchStats`` on the host with a leading axis of ``len(keys)``, compile seconds, play
    seconds after the compile)."""
    total = int(keys.shape[0])
    devices = jax.devices()[:1] if mesh is None else list(mesh.devices.flat)
    chunk = call_size(batch_size, total, devices)
    chunk += -chunk % (len(devices) * LANES)
    inputs = jax.tree.map(lambda a: np.asarray(jax.device_get(a)), (home_params, away_params, keys))
    compiled, compile_s, parts = None, 0.0, []
    t0 = time.perf_counter()
    for start in range(0, total, chunk):
        idx = np.minimum(np.arange(start, start + chunk), total - 1)
        hp, ap, k = _on_devices(mesh, jax.tree.map(lambda a: a[idx], inputs))
        if compiled is None:
            compiled, compile_s = compile_matches(engine, home, away, hp, ap, k, seconds)
            t0 = time.perf_counter()
        n = min(chunk, total - start)
        parts.append(jax.tree.map(lambda a: a[:n], _on_host(compiled(hp, ap, k))))
        if on_batch is not None:
            on_batch(start + n, total)
    stats = jax.tree.map(lambda *a: np.concatenate(a), *parts)
    invalid = invalid_warning(stats, home.name, away.name)
    if invalid:
        warnings.warn(invalid, stacklevel=2)
    return stats, compile_s, time.perf_counter() - t0


def _on_devices(mesh: Mesh | None, tree):
    """Host arrays as device arrays: on the default device, or sharded on ``mesh``'s
    ``"matches"`` axis (every process holds the same host arrays and puts its own shards)."""
    if mesh is None:
        return jax.device_put(tree)
    sharding = NamedSharding(mesh, PartitionSpec("matches"))
    return jax.tree.map(
        lambda a: jax.make_array_from_callback(a.shape, sharding, lambda i, a=a: a[i]), tree
    )


def _on_host(tree):
    """Device results as host arrays, all of them on every process."""
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        return jax.tree.map(np.asarray, multihost_utils.process_allgather(tree, tiled=True))
    return jax.tree.map(np.asarray, jax.device_get(tree))
