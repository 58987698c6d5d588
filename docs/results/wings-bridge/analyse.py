"""The paired differences of a study.py file: per opponent column (the built-ins, and the styles
pooled), each point's goals against minus KKBase's on the same matches, with its 95 % CI, t and
p, its difference to F (the shipped robust-general), and its goals-for difference; then each
point's worst column (the largest t: the opponent it does least well against, relative to KKBase).

    python docs/results/wings-bridge/analyse.py FILE.npz
"""

import sys

import numpy as np
from scipy import stats

d = np.load(sys.argv[1])
names = [str(n) for n in d["names"]]
columns = [k.split(".")[0] for k in d.files if k.endswith(".goals_against")]
worst = {n: -np.inf for n in names[1:]}
for o in columns:
    ga = d[f"{o}.goals_against"].reshape(len(names), -1).astype(float)
    gf = d[f"{o}.goals_for"].reshape(len(names), -1).astype(float)
    print(f"== {o}: {ga.shape[1]} matches per point; KKBase GA {ga[0].mean():.3f} GF {gf[0].mean():.3f}")
    for i, n in enumerate(names[1:], 1):
        dd = ga[i] - ga[0]
        se = dd.std(ddof=1) / np.sqrt(len(dd))
        t, h = dd.mean() / se, stats.t.ppf(0.975, len(dd) - 1) * se
        p = stats.ttest_rel(ga[i], ga[0]).pvalue
        worst[n] = max(worst[n], t)
        print(
            f"  {n:14s} GA {ga[i].mean():.3f} d {dd.mean():+.3f} [{dd.mean() - h:+.3f},{dd.mean() + h:+.3f}]"
            f" t {t:+.2f} p {p:.2g} | vs F {(ga[i] - ga[1]).mean():+.3f} | GF d {(gf[i] - gf[0]).mean():+.3f}"
        )
print("worst column's t per point (the most negative is the best):", {n: round(float(v), 2) for n, v in worst.items()})
