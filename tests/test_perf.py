"""The speed benchmarks of perf/ run as their users run them (a subprocess printing JSON)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_step_latency_times_the_engine_and_names_the_phase_of_every_kernel(tmp_path):
    """``perf/step_latency.py --profile`` on the CPU: the match is timed, and the traced decision
    steps' XLA thunks are counted and attributed to ``rollout.step``'s named phases; every phase
    that computes something shows up with its own kernels."""
    r = subprocess.run([sys.executable, str(ROOT / "perf" / "step_latency.py"), "--batch", "16", "--seconds", "1",
                        "--variants", "baseline", "--repeats", "1", "--profile", str(tmp_path), "--profile-steps", "5",
                        "--profile-variants", "baseline"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout)
    (row,) = out["rows"]
    assert row["variant"] == "baseline" and row["batch"] == 16 and row["env_steps_per_s"] > 0 and row["speedup"] == 1.0
    (prof,) = out["profile"]
    phases = prof["phases"]
    for phase in ("decide", "kick", "move", "physics", "fall_and_touch", "judge"):
        assert phases[phase]["kernels_per_decision_step"] > 0, (phase, phases)
    assert abs(sum(p["share"] for p in phases.values()) - 1.0) < 0.01
    # five physics steps per decision step, each more work than the once-per-step phases' smallest
    assert phases["physics"]["kernels_per_decision_step"] > phases["judge"]["kernels_per_decision_step"]
    assert Path(prof["trace"]).is_file()
