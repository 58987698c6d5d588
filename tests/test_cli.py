"""`feaso match` as a user runs it: a real process, JSON on stdout, one-line errors."""

import json
import os
import subprocess
import sys

import pytest

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}


def feaso(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax.cli", *args], capture_output=True, text=True, env=ENV, timeout=600)


def test_match_json_output():
    r = feaso("match", "--home", "statue", "--opponent", "chaser", "--matches", "3", "--seconds", "20", "--seed", "5", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["matches"] == 3 and len(out["per_match"]) == 3
    assert {"compile_seconds", "wall_seconds", "env_steps_per_second", "device", "mean"} <= out.keys()
    row = out["per_match"][0]
    assert set(row["ball_seconds_per_region"]) == {"LeftRegion1", "LeftRegion2", "RightRegion2", "RightRegion1"}
    assert sum(row["ball_seconds_per_region"].values()) == pytest.approx(row["counted_seconds"], abs=1e-6)
    assert out["mean"]["goals_for"] == 0.0  # a statue never scores
    # the same seed gives the same matches, in chunks too
    again = json.loads(feaso("match", "--home", "statue", "--opponent", "chaser", "--matches", "3", "--seconds", "20", "--seed", "5", "--batch-size", "2", "--json").stdout)
    assert again["per_match"] == out["per_match"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--home", "nobody"], "unknown team 'nobody'"),
        (["--opponent", "x"], "unknown team 'x'"),
        (["--matches", "-3"], "expected a positive integer"),
        (["--matches", "many"], "expected a positive integer"),
        (["--seconds", "0"], "expected a positive number"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(args, message):
    r = feaso("match", *args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr
