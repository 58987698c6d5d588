"""Engine variants against the reference engine on the same matches: the same statistics, and how much faster?

Each variant is a set of ``EngineParams`` overrides (``physics=ball``, ``scan_unroll=4``, or
several joined by commas). KKBase plays ``--matches`` matches of ``--seconds`` against
``--opponent`` on the same keys under the reference engine (``--reference``, default MJX's
pipeline) and under each variant (``feaso_jax.studies.equivalence``): per statistic the
variant's mean minus the reference's with its paired CI and Holm-corrected p, and the play time
of both as a ratio measured in the same process. Prints one JSON document.

    python perf/engine_equivalence.py --matches 1024 --seconds 300 --variants physics=ball
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import json

import jax

from feaso_jax import compile_cache
from feaso_jax.engine.model import load_engine
from feaso_jax.engine.params import EngineParams, with_overrides
from feaso_jax.studies import equivalence


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--matches", type=int, default=1024)
    ap.add_argument("--seconds", type=float, default=300.0, help="game time per match, s")
    ap.add_argument("--opponent", default="direct")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batch-size", type=int, default=0, help="matches per device call (0: all)")
    ap.add_argument("--reference", default="physics=mjx", help="the engine the variants are held to")
    ap.add_argument("--variants", nargs="+", default=["physics=ball"])
    ap.add_argument("--alpha", type=float, default=0.01)
    args = ap.parse_args(argv)
    compile_cache.enable()

    try:  # every spec checked before the first match is played
        params = {spec: with_overrides(EngineParams(), spec) for spec in [args.reference, *args.variants]}
    except ValueError as e:
        raise SystemExit(str(e)) from None

    def run(spec):
        engine = load_engine(params[spec])
        stats, play_s = equivalence.play(engine, args.opponent, args.matches, args.seconds, args.seed, args.batch_size)
        env_steps = args.matches * engine.steps_for(args.seconds) * engine.params.decision_steps
        return stats, {"engine": spec, "play_s": play_s, "env_steps_per_s": env_steps / play_s}

    ref_stats, ref = run(args.reference)
    out = {"device": jax.devices()[0].device_kind, "jax": jax.__version__, "matches": args.matches, "seconds": args.seconds,
           "opponent": args.opponent, "reference": ref, "variants": []}
    for spec in args.variants:
        stats, timing = run(spec)
        timing["speedup"] = ref["play_s"] / timing["play_s"]
        out["variants"].append({**timing, **equivalence.compare(ref_stats, stats, args.alpha)})
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
