"""Scouting's parameter recovery: styles drawn from the attack-style space, measured on simulated
logs, fitted back by ``feaso scout``'s fit and checked (``studies.scout_recovery``). Prints one
JSON document: per point the true and fitted style, the measures that agree with the logs, the
dimensions the logs cannot identify; over the points, each measure's share of agreement. With
``--progress FILE`` every finished point is kept there, and the same command run again goes on
from where it stopped (a file of other settings is started afresh).

    python perf/scout_recovery.py --points 20 --logs 40 --progress runs/recovery-progress.json
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import json
import sys
import time
from pathlib import Path

import jax

from feaso_jax import compile_cache, files
from feaso_jax.engine.model import load_engine
from feaso_jax.engine.params import EngineParams
from feaso_jax.studies import scout_fit, scout_recovery


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--logs", type=int, default=40, help="simulated logs per style")
    ap.add_argument("--table", type=int, default=1024, help="styles of the reference table")
    ap.add_argument("--iterations", type=int, default=12)
    ap.add_argument("--design", type=int, default=32, help="styles per iteration of the local search")
    ap.add_argument("--matches", type=int, default=8, help="matches per design style")
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--starts", type=int, default=1, help="local searches side by side per fit")
    ap.add_argument("--check-matches", type=int, default=64, help="fresh matches of each check")
    ap.add_argument("--probe-matches", type=int, default=16, help="matches of each dimension's probe")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", type=lambda t: [int(v) for v in t.split(",")], default=None,
                    help="comma-separated indices of the points to measure (default all)")
    ap.add_argument("--progress", type=Path, default=None, help="a file that keeps every finished point, to go on from")
    args = ap.parse_args(argv)
    compile_cache.enable()
    fs = scout_fit.FitSettings(table=args.table, iterations=args.iterations, design=args.design, matches=args.matches, seconds=args.seconds,
                                starts=args.starts, check_matches=args.check_matches, probe_matches=args.probe_matches)
    identity = files.identity([], [args.points, args.logs, repr(fs), args.seed, jax.default_backend()])
    done = (files.kept(args.progress, identity) or {}).get("rows", []) if args.progress else []
    start = time.time()

    def on_point(p, r):
        print(f"point {p}: distance {r['distance']:.3f}, disagree {r['disagree']}, truth disagrees {r['true_disagree']}, "
              f"not identified {r['not_identified']} ({time.time() - start:.0f} s)", file=sys.stderr, flush=True)
        if args.progress:
            done.append(r)
            files.keep(args.progress, identity, {"rows": done})

    out = scout_recovery.recovery(load_engine(EngineParams()), args.points, args.logs, fs, args.seed, on_point, args.only, list(done))
    print(json.dumps({"device": jax.devices()[0].device_kind, "seconds": time.time() - start, **out}, indent=1))


if __name__ == "__main__":
    main()
