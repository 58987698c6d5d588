"""What one decision step of a full match costs, and what bounds it (issue 21).

For each batch size, the full match (policies, kicks, 5 MJX physics steps, referee, statistics)
is compiled once per engine variant and timed in the same process, so the variants' ratios to
the baseline are meaningful on a noisy machine:

    baseline          the engine as shipped (EngineParams(): the ball backend)
    mjx               MJX's full physics pipeline instead (the engine before issue 21)
    unroll<k>         the match's loop unrolled k decision steps per iteration (scan_unroll)
    physics_unroll    the 5 physics steps of a decision step as straight-line code
    a+b               several at once, e.g. mjx+physics_unroll

``--xla-flags`` runs the whole measurement again in a subprocess per flag set (e.g. XLA's
command buffers, CUDA graphs of the loop body, on or off; on the CPU, XLA's own defaults
instead of ``feaso_jax.xla_cpu``'s: "--xla_cpu_experimental_ynn_fusion_type=reduce
--xla_cpu_max_isa=AVX2"), and reports those runs' times as ratios to this process's baseline. ``--profile DIR`` traces a few decision steps of the
baseline with ``jax.profiler`` (a Perfetto trace) and reports, per decision step, how many
device kernels run, which take the time, and to which of ``rollout.step``'s named phases
(decide, kick, move, physics, fall_and_touch, judge, count) they belong. Prints one JSON
document.

    python perf/step_latency.py --batch 24 32768 --seconds 10 --variants baseline unroll4 unroll10 physics_unroll \
        --xla-flags "--xla_gpu_enable_command_buffer=" --profile /tmp/prof
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import collections
import glob
import gzip
import json
import os
import platform
import re
import subprocess
import sys
import time

import jax
import jax.numpy as jnp

from feaso_jax import xla_cpu
from feaso_jax.engine import rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.engine.params import EngineParams, with_overrides
from feaso_jax.evaluation import batching
from feaso_jax.teams import get_team, home_side

VARIANTS = {"baseline": "", "mjx": "physics=mjx", "physics_unroll": "physics_unroll=true"}
"""The named variants as ``params.with_overrides`` specs (``unroll<k>`` is scan_unroll=k)."""


def variant_params(name: str) -> EngineParams:
    """``baseline`` or parts joined by "+": ``mjx`` (MJX's physics pipeline instead of the ball
    backend), ``unroll<k>`` (scan_unroll k), ``physics_unroll``; e.g. ``mjx+physics_unroll``."""
    specs = []
    for part in name.split("+"):
        if part.startswith("unroll") and part[6:].isdigit():
            specs.append(f"scan_unroll={part[6:]}")
        elif part in VARIANTS:
            specs.append(VARIANTS[part])
        else:
            raise SystemExit(f"unknown variant {name!r} (baseline, or mjx, unroll<k>, physics_unroll joined by +)")
    return with_overrides(EngineParams(), ",".join(filter(None, specs)))


def _inputs(batch: int):
    keys = rollout.match_keys(0, jnp.arange(batch))
    home, hp = home_side("base", keys)
    return home, hp, keys


def measure(variant: str, batch: int, seconds: float, repeats: int, opponent: str) -> dict:
    """Compile and time ``batch`` matches of ``seconds`` under ``variant``: the best of
    ``repeats`` runs, as ms per decision step and env-steps (physics steps x matches) per s."""
    engine = load_engine(variant_params(variant))
    home, hp, keys = _inputs(batch)
    compiled, compile_s = batching.compile_matches(engine, home, get_team(opponent), hp, (), keys, seconds)
    jax.block_until_ready(compiled(hp, (), keys))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        stats = jax.block_until_ready(compiled(hp, (), keys))
        best = min(best, time.perf_counter() - t0)
    steps = engine.steps_for(seconds)
    return {"variant": variant, "batch": batch, "compile_s": round(compile_s, 2), "run_s": best,
            "ms_per_decision_step": 1e3 * best / steps,
            "env_steps_per_s": batch * steps * engine.params.decision_steps / best,
            "goals_against_mean": float(jnp.mean(stats.goals[:, 1]))}


def profile(batch: int, steps: int, opponent: str, out_dir: str, variant: str = "baseline") -> dict:
    """Kernels per decision step of ``variant`` at ``batch`` from a Perfetto trace of a match of
    ``steps`` decision steps: their count and the ten names that take the most device time."""
    engine = load_engine(variant_params(variant))
    home, hp, keys = _inputs(batch)
    seconds = steps * engine.decision_dt
    compiled, _ = batching.compile_matches(engine, home, get_team(opponent), hp, (), keys, seconds)
    jax.block_until_ready(compiled(hp, (), keys))
    run_dir = os.path.join(out_dir, f"{variant}-batch{batch}")
    with jax.profiler.trace(run_dir, create_perfetto_trace=True):
        jax.block_until_ready(compiled(hp, (), keys))
    traces = sorted(glob.glob(os.path.join(run_dir, "**", "perfetto_trace.json.gz"), recursive=True))
    if not traces:
        return {"variant": variant, "batch": batch, "error": f"no perfetto trace under {run_dir}"}
    with gzip.open(traces[-1], "rt") as f:
        events = json.load(f)
    events = events["traceEvents"] if isinstance(events, dict) else events
    names = {e["pid"]: e["args"].get("name", "") for e in events if e.get("ph") == "M" and e.get("name") == "process_name"}
    device = {pid for pid, n in names.items() if "/device:" in n and "CPU" not in n.upper()}
    kernels = [e for e in events if e.get("ph") == "X" and e.get("pid") in device and not e.get("name", "").startswith("$")]
    if not device:  # a CPU trace: XLA's thunks (those naming their HLO op) on host threads, less the
        # loops and conditionals, whose time is their body's thunks'
        kernels = [e for e in events if e.get("ph") == "X" and "hlo_op" in e.get("args", {})
                   and not re.match(r"(while|conditional|call)\b", e["args"]["hlo_op"])]
    op_names = _op_names(compiled.as_text())
    by_name, by_phase, count = collections.Counter(), collections.Counter(), collections.Counter()
    for e in kernels:
        by_name[e["name"]] += float(e.get("dur", 0.0))
        phase = _phase(e, op_names)
        by_phase[phase] += float(e.get("dur", 0.0))
        count[phase] += 1
    total = sum(by_name.values())
    return {"variant": variant, "batch": batch, "decision_steps": steps, "trace": traces[-1], "device_processes": sorted(names[p] for p in device),
            "kernels_per_decision_step": len(kernels) / steps, "device_us_per_decision_step": total / steps,
            "phases": {ph: {"kernels_per_decision_step": count[ph] / steps, "share": round(t / max(total, 1e-9), 4)}
                       for ph, t in by_phase.most_common()},
            "top": [{"name": n[:120], "share": round(t / max(total, 1e-9), 4)} for n, t in by_name.most_common(10)]}


PHASES = ("physics", "decide", "kick", "move", "fall_and_touch", "judge", "count")
"""``rollout.step``'s named scopes, the innermost first (``physics`` runs within ``move``)."""


def _key(name: str) -> str:
    return re.sub(r"[^0-9A-Za-z]", "_", name)


def _op_names(hlo: str) -> dict:
    """Every instruction of the optimized HLO text (its name as a kernel would be named, with
    "." as "_") -> the JAX op name of its metadata (the named scopes it was traced in); one
    that XLA made without metadata (a dot it rewrote, a copy of the loop's state) borrows its
    first operand's that has one (HLO text lists an instruction after its operands, so one pass
    in order follows chains of them: a copy of a bitcast of a fusion)."""
    own = {}
    for m in re.finditer(r"^\s*(?:ROOT )?%?([\w.\-]+) = \S+ [\w\-]+\(([^)]*)\)(.*)$", hlo, re.M):
        meta = re.search(r'op_name="([^"]*)"', m.group(3))
        known = [own[o] for o in map(_key, re.findall(r"%([\w.\-]+)", m.group(2))) if o in own]
        if meta or known:
            own[_key(m.group(1))] = meta.group(1) if meta else known[0]
    return own


def _phase(event: dict, op_names: dict) -> str:
    """The step phase a traced kernel belongs to: the innermost of ``PHASES`` among the named
    scopes of its HLO instruction (found by the kernel's name or its ``hlo_op`` argument), or
    of any op name the trace's own arguments carry; "other" for the loop's own work."""
    args = event.get("args", {})
    texts = [op_names.get(_key(str(n)), "") for n in (event.get("name", ""), args.get("hlo_op", ""))]
    texts += [str(v) for v in args.values()]
    scopes = {part for t in texts for part in re.split(r"[/\s]", t)}
    return next((ph for ph in PHASES if ph in scopes), "other")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[24, 1024])
    ap.add_argument("--seconds", type=float, default=10.0, help="game time per measured match, s")
    ap.add_argument("--variants", nargs="+", default=["baseline", "mjx", "physics_unroll", "unroll4+physics_unroll"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--opponent", default="direct")
    ap.add_argument("--xla-flags", nargs="*", default=[], help="XLA_FLAGS sets to measure in subprocesses")
    ap.add_argument("--profile", default=None, metavar="DIR", help="trace --profile-variants into DIR and count kernels")
    ap.add_argument("--profile-steps", type=int, default=20, help="decision steps of the traced match")
    ap.add_argument("--profile-variants", nargs="+", default=["baseline", "mjx"], help="the variants to trace")
    args = ap.parse_args(argv)
    if "baseline" not in args.variants:
        args.variants.insert(0, "baseline")
    rows = [measure(v, b, args.seconds, args.repeats, args.opponent) for b in args.batch for v in args.variants]
    base = {r["batch"]: r["ms_per_decision_step"] for r in rows if r["variant"] == "baseline"}
    for r in rows:
        r["speedup"] = base[r["batch"]] / r["ms_per_decision_step"]
    flag_runs = []
    ours = set(xla_cpu.flags_for(platform.machine()))  # the subprocess adds them again unless ``flags`` set them
    for flags in args.xla_flags:
        env = {**os.environ, "XLA_FLAGS": " ".join([t for t in os.environ.get("XLA_FLAGS", "").split() if t not in ours] + [flags]).strip()}
        cmd = [sys.executable, __file__, "--batch", *map(str, args.batch), "--seconds", str(args.seconds),
               "--variants", *args.variants, "--repeats", str(args.repeats), "--opponent", args.opponent]
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if r.returncode != 0:
            flag_runs.append({"xla_flags": flags, "error": r.stderr.strip().splitlines()[-1:]})
            continue
        sub = json.loads(r.stdout)["rows"]
        for row in sub:
            row["speedup_vs_this_baseline"] = base[row["batch"]] / row["ms_per_decision_step"]
        flag_runs.append({"xla_flags": flags, "rows": sub})
    dev = jax.devices()[0]
    out = {"device": dev.device_kind, "platform": dev.platform, "jax": jax.__version__,
           "xla_flags": os.environ.get("XLA_FLAGS", ""), "seconds": args.seconds, "opponent": args.opponent, "rows": rows}
    if flag_runs:
        out["xla_flag_runs"] = flag_runs
    if args.profile:
        out["profile"] = [profile(b, args.profile_steps, args.opponent, args.profile, v) for v in args.profile_variants for b in args.batch]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
