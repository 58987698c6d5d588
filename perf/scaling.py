"""Matches/s and memory of full matches (KKBase vs the training opponent) as the batch grows and
as devices are added; prints one JSON document.

Each point compiles the batched match for its batch, shards the batch over the first ``d``
devices on a 1-D mesh (as ``feaso evolve`` does, padding to a multiple of ``d``), and times the
best of ``--repeats`` runs. Memory is XLA's own account of the compiled kernel (arguments,
outputs and temporaries, per device), divided by a device's share of the batch: the memory per
match. ``speedup`` is the rate
against the first point of the same run (batch ``--batch[0]`` on one device), and
``efficiency`` the rate per device against one device at the same batch; both are ratios
measured in one process, so a noisy machine shifts them less than the raw rates.

    python perf/scaling.py --batch 1 4 16 64 256 --seconds 20             # 2-core CPU
    XLA_FLAGS=--xla_force_host_platform_device_count=2 python perf/scaling.py --devices 1 2
    python perf/scaling.py --batch 64 1024 8192 32768 131072 --seconds 10  # a GPU
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import json

import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding, PartitionSpec
from throughput import _timed  # the sibling benchmark's best-of-N timer (perf/ is on sys.path)

from feaso_jax import compile_cache
from feaso_jax.engine import rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.evaluation import batching
from feaso_jax.evaluation.pfem import match_mesh
from feaso_jax.teams import get_team
from feaso_jax.teams.home import HOME, KKBASE


def point(engine, away, batch: int, devices: int, seconds: float, repeats: int) -> dict:
    padded = batch + (-batch % devices)
    keys = rollout.match_keys(0, jnp.arange(padded))
    hp = jnp.broadcast_to(KKBASE, (padded, KKBASE.shape[0]))
    args = (hp, (), keys)
    mesh = match_mesh(jax.devices()[:devices])
    if mesh is not None:
        args = jax.device_put(args, NamedSharding(mesh, PartitionSpec("matches")))
    compiled, compile_s = batching.compile_matches(engine, HOME, away, *args, seconds)
    _, best = _timed(compiled, compile_s, *args, repeats=repeats)
    mem = compiled.memory_analysis()
    total_bytes = None
    if mem is not None:
        total_bytes = mem.argument_size_in_bytes + mem.output_size_in_bytes + mem.temp_size_in_bytes
    n_physics = engine.steps_for(seconds) * engine.params.decision_steps
    return {
        "batch": batch,
        "devices": devices,
        "padded_batch": padded,
        "run_s": best,
        "compile_s": compile_s,
        "matches_per_s": batch / best,
        "game_seconds_per_s": batch * seconds / best,
        "env_steps_per_s": batch * n_physics / best,
        "kernel_bytes": total_bytes,
        "bytes_per_match": None if total_bytes is None else total_bytes / (padded // devices),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 4, 16, 64, 256], help="matches per call")
    ap.add_argument("--devices", type=int, nargs="+", default=None, help="device counts (default 1 and all)")
    ap.add_argument("--seconds", type=float, default=20.0, help="game time per measured match, s")
    ap.add_argument("--opponent", default="direct")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    compile_cache.enable()
    n_dev = len(jax.devices())
    device_counts = args.devices or sorted({1, n_dev})
    if max(device_counts) > n_dev or min(device_counts) < 1:
        ap.error(f"--devices must be in [1, {n_dev}]")
    engine, away = load_engine(), get_team(args.opponent)
    results = [point(engine, away, b, d, args.seconds, args.repeats) for d in device_counts for b in args.batch]
    base = results[0]["matches_per_s"]
    one = {r["batch"]: r["matches_per_s"] for r in results if r["devices"] == 1}
    for r in results:
        r["speedup"] = r["matches_per_s"] / base
        if r["batch"] in one:
            r["efficiency"] = r["matches_per_s"] / (one[r["batch"]] * r["devices"])
    stats = jax.devices()[0].memory_stats() or {}
    dev = jax.devices()[0]
    print(json.dumps({
        "device": dev.device_kind,
        "platform": dev.platform,
        "device_count": n_dev,
        "jax": jax.__version__,
        "opponent": args.opponent,
        "match_seconds": args.seconds,
        "device_memory_bytes": stats.get("bytes_limit"),
        "peak_bytes_in_use": stats.get("peak_bytes_in_use"),
        "results": results,
    }, indent=1))


if __name__ == "__main__":
    main()
