"""The three runs per team pooled: the mean of the three paired differences (each on its own 1 000
fresh matches), its 95 % CI from the three CIs (independent samples; normal approximation), and
the share of runs whose pick was robust-general itself. python docs/results/scout-e2e-start-raced/pooled.py"""

import json
from pathlib import Path

from scipy.stats import norm

HERE = Path(__file__).parent
SEEDS = (2, 3, 4)
rows = {s: {r["team"]: r for r in json.loads((HERE / f"seed{s}" / "report.json").read_text())["rows"]} for s in SEEDS}
print("| team | other | goals against: counter − other, mean of 3 runs [95 % CI] | p | runs whose pick is robust-general |")
print("| --- | --- | --- | --- | --- |")
for team in rows[SEEDS[0]]:
    kept = sum("start (robust-general)" in (HERE / f"seed{s}" / team / "counter" / "front.md").read_text().split("Picked: **")[1][:30]
               for s in SEEDS)
    for other in ("KKBase", "robust-general"):
        tests = [next(t for t in rows[s][team]["tests"] if t["counter_minus"] == other and t["measure"] == "goals_against")
                 for s in SEEDS]
        mean = sum(t["mean"] for t in tests) / 3
        se = sum(((t["high"] - t["low"]) / (2 * 1.959964)) ** 2 for t in tests) ** 0.5 / 3
        p = 2 * norm.sf(abs(mean) / se) if se > 0 else float("nan")
        print(f"| {team} | {other} | {mean:+.3f} [{mean - 1.96 * se:+.3f}, {mean + 1.96 * se:+.3f}] | {p:.2g} | {kept}/3 |")
