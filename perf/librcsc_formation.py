"""librcsc itself reads `feaso export --format librcsc`: compile librcsc's formation parser and
Delaunay interpolation (from a librcsc source tree, helios-base/librcsc; needs g++, gcc and the
Boost headers) with ``perf/librcsc_positions.cpp``, load the exported 3D and 2D files with
``rcsc::FormationParser::parse`` and compare the positions librcsc gives for random balls with
the JAX policy's. Prints JSON: per field, librcsc's role names and the distance of its positions
from the policy's (mean, 95th percentile, worst), m in the team's 3D frame.

    python perf/librcsc_formation.py --librcsc ~/src/librcsc --strategy robust-general
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent


def build(librcsc: Path, out: Path) -> Path:
    """The driver linked with librcsc's formation and geometry sources (no configure step)."""
    tri = out / "triangle.o"
    subprocess.run(["gcc", "-c", "-O1", "-w", "-DTRILIBRARY", "-DREDUCED", "-DCDT_ONLY", "-DVOID=int", "-DREAL=double",
                    str(librcsc / "rcsc/geom/triangle/triangle.c"), "-o", str(tri)], check=True)
    formation, geom = ([p for p in sorted((librcsc / "rcsc" / part).glob("*.cpp")) if not p.name.startswith("test")]
                       for part in ("formation", "geom"))
    binary = out / "positions"
    subprocess.run(["g++", "-std=c++17", "-O1", "-w", f"-I{librcsc}", *map(str, formation + geom),
                    str(HERE / "librcsc_positions.cpp"), str(tri), "-o", str(binary)], check=True)
    return binary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--librcsc", type=Path, required=True, help="a librcsc source tree (its rcsc/ folder)")
    ap.add_argument("--strategy", default="robust-general")
    ap.add_argument("--balls", type=int, default=1000)
    args = ap.parse_args(argv)
    from feaso_jax.cli import main as feaso
    from feaso_jax.studies.export import formation_targets_on
    from feaso_jax.teams.strategy import named_strategy

    strategy = named_strategy(args.strategy)[1]
    balls = np.random.default_rng(0).uniform([-15, -10], [15, 10], (args.balls, 2))
    truth = formation_targets_on(strategy, balls)
    result = {"strategy": args.strategy, "balls": args.balls, "fields": {}}
    with tempfile.TemporaryDirectory() as tmp:
        binary = build(args.librcsc, Path(tmp))
        for field, scale in (("3d", np.array([1.0, 1.0])), ("2d", np.array([52.5 / 15, -34.0 / 10]))):
            conf = Path(tmp) / f"{field}.conf"
            with contextlib.redirect_stdout(sys.stderr):  # stdout: the JSON alone
                if feaso(["export", args.strategy, "--format", "librcsc", "--field", field, "--out", str(conf)]):
                    return 1
            r = subprocess.run([str(binary), str(conf)], input="\n".join(f"{x} {y}" for x, y in balls * scale),
                               capture_output=True, text=True, check=True)
            got = np.array([[float(v) for v in line.split()] for line in r.stdout.splitlines()]).reshape(-1, 11, 2) / scale
            error = np.linalg.norm(got - truth, axis=-1)
            result["fields"][field] = {"roles": r.stderr.strip().split(","), "mean_m": float(error.mean()),
                                       "p95_m": float(np.percentile(error, 95)), "max_m": float(error.max())}
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
