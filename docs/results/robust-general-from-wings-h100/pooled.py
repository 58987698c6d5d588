"""The confirmation of the from-wings run's pick (issue 34, not shipped): its goals against per built-in, paired with
KKBase, pooled over the benchmarks of seeds 43 and 44 (2 000 matches per built-in), and against
the earlier robust-general on seed 44's matches. The rule was fixed before seed 44 ran: each
built-in's pooled paired p below 0.0056, Pocock's boundary for two looks at an overall alpha of
0.01 (seed 43 alone was the first look).

    python docs/results/robust-general-from-wings-h100/pooled.py extract \
        runs/bench_s43 runs/bench_s44 runs/bench_rg_s44          # matches.csv -> goals.npz
    python docs/results/robust-general-from-wings-h100/pooled.py       # the table, from goals.npz
"""

import csv
import sys
from pathlib import Path

import numpy as np
from scipy import stats

HERE = Path(__file__).parent
NPZ = HERE / "goals.npz"
LOOKS = ("s43", "s44", "rg_s44")
"""The three benchmarks: the candidate on seeds 43 and 44, robust-general on seed 44."""
OPPONENTS = ("direct", "swarm", "wings", "passing", "champion")
BOUNDARY = 0.0056


def extract(dirs):
    """Each benchmark's goals against per match, by opponent and home team, into goals.npz."""
    out = {}
    for look, d in zip(LOOKS, dirs, strict=True):
        for row in csv.DictReader(open(Path(d) / "matches.csv")):
            out.setdefault(f"{look}/{row['opponent']}/{row['team']}", []).append(
                int(row["goals_against"])
            )
    np.savez_compressed(NPZ, **{k: np.array(v, np.int8) for k, v in out.items()})


def paired(d):
    t = stats.ttest_1samp(d, 0.0)
    half = stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
    return f"{d.mean():+.3f} [{d.mean() - half:+.3f}, {d.mean() + half:+.3f}] | {t.pvalue:.2g}"


def main():
    g = np.load(NPZ)
    print(
        "| built-in | pooled seeds 43+44, candidate - KKBase [95 % CI] | p | met | "
        "seed 44, candidate - robust-general [95 % CI] | p |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for o in OPPONENTS:
        d = np.concatenate([g[f"{s}/{o}/KKEvolved"] - g[f"{s}/{o}/KKBase"] for s in LOOKS[:2]])
        p = stats.ttest_1samp(d, 0.0).pvalue
        met = "yes" if d.mean() < 0 and p < BOUNDARY else "no"
        vs = (g[f"s44/{o}/KKEvolved"] - g[f"rg_s44/{o}/KKEvolved"]).astype(float)
        print(f"| {o} | {paired(d.astype(float))} | {met} | {paired(vs)} |")


if __name__ == "__main__":
    extract(sys.argv[2:]) if sys.argv[1:2] == ["extract"] else main()
