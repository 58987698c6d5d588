"""The five whole-team scouted counters against a general defence, on the e2e record's own fresh
matches (feaso_jax.play, seed 1 000 003, 1 000 x 300 s): KKBase and each counter are replayed
(their means must equal the record's), the general defence is new. With no arguments it is the
robust-general shipped on 2026-12-21 (now robust-general-shallow) into result.json:

    python docs/results/scout-e2e-full/against-new-robust-general/compare.py \
        [STRATEGY] [OUT.json]          # from the repository root
"""

import json
import sys

import numpy as np
from scipy import stats

import feaso_jax

feaso_jax.configure_cpu()
R = "docs/results/scout-e2e-full"  # run from the repository root
GENERAL = sys.argv[1] if len(sys.argv) > 1 else "strategies/robust-general-shallow.json"
OUT = sys.argv[2] if len(sys.argv) > 2 else f"{R}/against-new-robust-general/result.json"
out = {}
for team in ["direct", "swarm", "wings", "passing", "champion"]:
    rec = json.load(open(f"{R}/{team}/compare.json"))
    homes = {
        "KKBase": "base",
        "counter": f"{R}/{team}/counter/best.json",
        "robust-general": GENERAL,
    }
    played = {k: feaso_jax.play(h, team, 1000, 300.0, 1_000_003) for k, h in homes.items()}
    row = {
        "replayed_equal": {
            k: bool(
                np.isclose(np.mean(played[k]["goals_against"]), rec["means"][k]["goals_against"])
            )
            for k in ("KKBase", "counter")
        }
    }
    row["means"] = {
        k: {m: float(np.mean(v[m])) for m in ("goals_against", "goals_for")}
        for k, v in played.items()
    }
    for a, b in (("counter", "robust-general"), ("robust-general", "KKBase")):
        for m in ("goals_against", "goals_for"):
            d = np.asarray(played[a][m], float) - np.asarray(played[b][m], float)
            h = stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
            row[f"{a} - {b} {m}"] = {
                "mean": float(d.mean()),
                "low": float(d.mean() - h),
                "high": float(d.mean() + h),
                "p": float(stats.ttest_rel(played[a][m], played[b][m]).pvalue),
            }
    out[team] = row
    print(team, json.dumps(row), flush=True)
json.dump(out, open(OUT, "w"), indent=1)
