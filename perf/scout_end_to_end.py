"""Scouting end to end, on teams treated as unknown: for each team, only its logs against KKBase go
in; the counter that comes out is measured against the real team (docs/scouting.md).

Per team, each step through the command line a user types, and skipped when its output is there
(so a run that was stopped goes on from where it was):

1. ``feaso match --home base --opponent TEAM --matches LOGS --logs DIR/TEAM/logs``: its logs (and
   with ``--also-defence D`` as many against D, in DIR/TEAM/logs-D, on keys of seed + 500);
2. ``feaso scout DIR/TEAM/logs --side right --out DIR/TEAM/scouted`` (``--also D=DIR/TEAM/logs-D``):
   the model;
3. ``feaso evolve --config CONFIG --set evaluation.opponents=[model] --out DIR/TEAM/counter``: the
   counter (``--resume`` when a run was started);
4. KKBase, the counter and each ``--against`` strategy play the same ``--matches`` fresh matches of
   ``--seconds`` against the real team (keys of ``--seed``, none of them a log's): paired
   differences of goals against with 95 % CIs, Holm's correction over every comparison.

Prints one JSON document; DIR/report.json and DIR/report.md hold it too.

    python perf/scout_end_to_end.py --teams direct,swarm,wings,passing,champion --out runs/scout-e2e
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jax

from feaso_jax import compile_cache, files
from feaso_jax.studies import significance
from feaso_jax.studies.match_logs import log_name

MEASURES = ("goals_against", "goals_for", "goal_difference")


def feaso(*args) -> None:
    """One `feaso` command, its output passed through to stderr; a failure stops the study."""
    print("+ feaso " + " ".join(args), file=sys.stderr, flush=True)
    if subprocess.run([sys.executable, "-m", "feaso_jax", *args], stdout=sys.stderr).returncode:  # stdout: the JSON alone
        sys.exit(f"scout_end_to_end: feaso {args[0]} failed (its message above); run again to go on from there")


def counter_of(team: str, out: Path, args) -> Path:
    """Steps 1-3 for ``team``: the counter's run directory."""
    name = team.rpartition(":")[2] if ":" in team else Path(team).stem if team.endswith(".json") else team  # FILE.py:NAME -> NAME
    root = out / name
    logs, scouted, run = root / "logs", root / "scouted", root / "counter"
    if not (scouted / "opponent.json").exists() and not (logs / log_name(args.logs - 1, args.logs)).exists():
        shutil.rmtree(logs, ignore_errors=True)  # a recording that was stopped half-way
        feaso("match", "--home", "base", "--opponent", team, "--matches", str(args.logs), "--seconds", str(args.log_seconds),
              "--seed", str(args.seed), "--logs", str(logs))
    also = []
    for d in args.also_defence:
        more = root / f"logs-{Path(d).stem}"
        also += ["--also", f"{d}={more}"]
        if not (scouted / "opponent.json").exists() and not (more / log_name(args.logs - 1, args.logs)).exists():
            shutil.rmtree(more, ignore_errors=True)
            feaso("match", "--home", d, "--opponent", team, "--matches", str(args.logs), "--seconds", str(args.log_seconds),
                  "--seed", str(args.seed + 500), "--logs", str(more))
    if "scout" not in args.steps:
        return run
    if not (scouted / "opponent.json").exists():
        feaso("scout", str(logs), "--side", "right", "--out", str(scouted), "--seed", str(args.seed), *also, *args.scout)
    if "evolve" not in args.steps:
        return run
    if not finished(run):
        if (run / "run.json").exists():
            feaso("evolve", "--resume", str(run))
        else:
            feaso("evolve", "--config", args.config, "--seed", str(args.seed), "--out", str(run),
                  "--set", f'evaluation.opponents=["{scouted / "opponent.json"}"]', *sum((["--set", s] for s in args.set), []))
    return run


def finished(run: Path) -> bool:
    """Whether the counter's run has ended: its answer raced (front.json, race.json) or its plots
    written. A stopped run has a best.json too (the best so far, kept every generation), so that
    file alone says nothing."""
    return any((run / name).exists() for name in ("front.json", "race.json", "plots"))


def pick_of(run: Path) -> str:
    """The name of the counter run's answer: the raced front's pick (the start itself where no
    front member beat it), or the race's winner of a single-objective run."""
    for file, key in (("front.json", "pick"), ("race.json", "winner")):
        if (run / file).exists():
            return json.loads((run / file).read_text())[key]["name"]
    return "best so far"


def compare(team: str, run: Path, args) -> dict:
    """Step 4: every home side on the same fresh matches against the real team; a counter whose
    run answered with its start, one of the ``--against`` strategies, has that one's matches."""
    homes = {"KKBase": "base", **{a: a for a in args.against}, "counter": str(run / "best.json")}
    pick = pick_of(run)
    kept = next((a for a in args.against if pick == f"start ({a})"), None)
    played = {name: feaso_jax.play(home, team, args.matches, args.seconds, args.seed + 1_000_003, batch_size=1000)
              for name, home in homes.items() if not (name == "counter" and kept)}
    if kept:
        played["counter"] = played[kept]
    row = {"team": team, "matches": args.matches, "seconds": args.seconds,
           "means": {name: {m: float(v[m].mean()) for m in MEASURES} for name, v in played.items()},
           "model": json.loads((run.parent / "scouted" / "scout.json").read_text())["check"], "pick": pick, "tests": []}
    for other in ("KKBase", *args.against):
        for m in MEASURES:
            test = significance.compare(played["counter"][m], played[other][m])
            row["tests"].append({"counter_minus": other, "measure": m, "mean": test["mean_difference"],
                                 "low": test["difference_low"], "high": test["difference_high"], "p": test["paired"]["p"]})
    return row


def markdown(rows: list[dict]) -> str:
    lines = ["# Scouting end to end", "",
             "Goals against, goals for and goal difference per match of the counter minus each other home side, on the "
             "same fresh matches against the real team (paired; Holm over every line).", "",
             "| team | the counter (the run's pick) | matches | measure | counter − | difference [95 % CI] | Holm p | agreeing model measures |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        agree = sum(m["agree"] for m in r["model"]["measures"] if m["given"])
        given = sum(m["given"] for m in r["model"]["measures"])
        for t in r["tests"]:
            lines.append(f"| {r['team']} | {r.get('pick', '')} | {r['matches']} | {t['measure']} | {t['counter_minus']} | {t['mean']:+.3f} "
                         f"[{t['low']:+.3f}, {t['high']:+.3f}] | {significance.format_p(t['holm_p'])} | {agree}/{given} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--teams", default="direct,swarm,wings,passing,champion", help="comma-separated teams (names or files)")
    ap.add_argument("--out", type=Path, default=Path("runs/scout-e2e"))
    ap.add_argument("--logs", type=int, default=40, help="logs of each team against KKBase")
    ap.add_argument("--log-seconds", type=float, default=300.0)
    ap.add_argument("--config", default="scout_cpu", help="the counter's evolve config")
    ap.add_argument("--set", action="append", default=[], help="an override of the counter's config (repeatable)")
    ap.add_argument("--scout", nargs=argparse.REMAINDER, default=[], help="what follows goes to feaso scout")
    ap.add_argument("--also-defence", action="append", default=[],
                    help="record as many logs of each team against this defence too and fit the model to both (repeatable)")
    ap.add_argument("--against", default="robust-general", help="comma-separated strategies the counter is compared with too")
    ap.add_argument("--matches", type=int, default=1000, help="fresh matches of the comparison")
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", default="logs,scout,evolve,compare",
                    help="the steps to take (the logs always), say logs,scout on a CPU and the rest on a GPU")
    args = ap.parse_args(argv)
    args.against = [a for a in args.against.split(",") if a]
    compile_cache.enable()
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    start, rows = time.time(), []
    for team in args.teams.split(","):
        run = counter_of(team, args.out, args)
        if "compare" not in args.steps:
            continue
        kept = run.parent / "compare.json"  # each team's comparison kept, so a stopped study keeps what it measured
        same = {"matches": args.matches, "seconds": args.seconds, "seed": args.seed, "against": args.against,
                "counter": hashlib.sha256((run / "best.json").read_bytes()).hexdigest()}  # a new answer is compared again
        row = json.loads(kept.read_text()) if kept.exists() else None
        if row is None or row.get("settings") != same:
            row = {**compare(team, run, args), "settings": same}
            files.atomic_write(kept, json.dumps(files.finite(row), indent=1) + "\n")
        rows.append(row)
        print(f"{team}: compared ({time.time() - start:.0f} s)", file=sys.stderr, flush=True)
    if not rows:
        return
    tests = [t for r in rows for t in r["tests"]]
    for t, p in zip(tests, significance.holm([t["p"] for t in tests])):
        t["holm_p"] = float(p)
    report = {"device": jax.devices()[0].device_kind, "seconds": time.time() - start, "settings": vars(args) | {"out": str(args.out)},
              "rows": rows}
    files.atomic_write(args.out / "report.json", json.dumps(files.finite(report), indent=1) + "\n")
    files.atomic_write(args.out / "report.md", markdown(rows))
    print(json.dumps(files.finite(report), indent=1))


if __name__ == "__main__":
    main()
