"""Bit identity across a refactor: small runs of every optimizer and the co-evolution, a race and
a benchmark, each reduced to digests of what a user keeps (the history, the best strategy, the
race's rounds and confirmation, the benchmark's per-match rows).

Record the digests before a change and compare after it:

    python perf/bit_identity.py --out runs/identity-before > before.json
    python perf/bit_identity.py --out runs/identity-after --compare before.json

The second prints the same JSON and exits 1 naming every digest that differs. Timings are left
out of every digest: only results count.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

SHORT = ["--set", "race.confirm_matches=8"]
CASES = {
    # name: the `feaso` command after its subcommand's output flag is added
    "quick": ["evolve", "--config", "quick", "--set", "ea.generations=2", "--set", "evaluation.match_seconds=40"],
    "paper": ["evolve", "--config", "paper", "--set", "ea.generations=1", "--set", "evaluation.match_seconds=40"],
    "robust_cpu": ["evolve", "--config", "robust_cpu", "--set", "ea.generations=1", "--set", "evaluation.match_seconds=40",
                   "--set", "race.candidates=4", "--set", "race.matches=2", *SHORT],
    "es": ["evolve", "--config", "paper_es", "--set", "ea.generations=2", "--set", "evaluation.match_seconds=40"],
    "cmaes": ["evolve", "--config", "quick", "--set", 'ea.algorithm="cmaes"', "--set", "ea.generations=2",
              "--set", "evaluation.match_seconds=40", "--set", "race.candidates=3", "--set", "race.matches=2", *SHORT],
    "nsga2": ["evolve", "--config", "quick", "--set", 'ea.algorithm="nsga2"', "--set", "ea.generations=2",
              "--set", "nsga2.population=8", "--set", "evaluation.match_seconds=40"],
    "adversary": ["evolve", "--config", "robust_general", "--set", "ea.generations=1", "--set", "ea.population=6",
                  "--set", "ea.parents=2", "--set", "ea.random_injections=1", "--set", "evaluation.styles=2",
                  "--set", "evaluation.replicas=1", "--set", "evaluation.match_seconds=30", "--set", "adversary.population=4",
                  "--set", "adversary.defences=2", "--set", "adversary.replicas=1", "--set", "adversary.report_matches=2",
                  "--set", "race.candidates=3", "--set", "race.matches=2", *SHORT],
    "benchmark": ["benchmark", "--strategy", "robust-general-fitness", "--opponents", "direct,wings", "--matches", "12",
                  "--seconds", "40"],
}
KEPT = ("history.csv", "best.json", "race.json", "matches.csv", "front.csv")
TIMINGS = {"seconds_wall", "wall_seconds", "elapsed", "elapsed_s", "time", "started", "finished", "duration"}


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def digests(directory: Path) -> dict[str, str]:
    """sha256 of each kept file of a run or benchmark directory (JSON without its timings)."""
    out = {}
    for name in KEPT:
        path = directory / name
        if not path.exists():
            continue
        data = path.read_bytes()
        if name.endswith(".json"):
            data = json.dumps(_without_timings(json.loads(data)), sort_keys=True).encode()
        out[name] = hashlib.sha256(data).hexdigest()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="a directory for the runs (replaced)")
    ap.add_argument("--compare", type=Path, help="digests recorded before: exit 1 if any differ")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated cases")
    args = ap.parse_args(argv)
    shutil.rmtree(args.out, ignore_errors=True)
    result = {}
    for name in args.cases.split(","):
        where = args.out / name
        command = [sys.executable, "-m", "feaso_jax", *CASES[name], "--out", str(where), "--seed", "0"]
        if subprocess.run(command, stdout=subprocess.DEVNULL).returncode:
            sys.exit(f"bit_identity: case {name} failed: {' '.join(command)}")
        result[name] = digests(where)
        print(f"{name}: {len(result[name])} files", file=sys.stderr, flush=True)
    print(json.dumps(result, indent=1))
    if args.compare:
        before = json.loads(args.compare.read_text())
        differ = [f"{c}/{f}" for c in result for f in set(result[c]) | set(before.get(c, {}))
                  if result[c].get(f) != before.get(c, {}).get(f)]
        if differ:
            print("differ: " + ", ".join(sorted(differ)), file=sys.stderr)
            return 1
        print(f"all {sum(map(len, result.values()))} digests identical", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
