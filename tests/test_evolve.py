"""`feaso evolve` as a user runs it: real processes, real checkpoints, a SIGKILL, a damaged file."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ENV

from feaso_jax import config


def cmd(*args):
    return [sys.executable, "-m", "feaso_jax", "evolve", *args]


def evolve(*args):
    return subprocess.run(cmd(*args), capture_output=True, text=True, env=ENV, timeout=900)


def test_run_directory_contents(reference):
    out, r = reference
    *lines, done = [json.loads(l) for l in r.stdout.splitlines()]  # --log-json: JSON lines only, the done record last
    assert [l["generation"] for l in lines] == [0, 1, 2, 3] and done["done"]["run_dir"] == str(out)
    assert done["done"]["generation"] == 3 and done["done"]["best"] == str(out / "best.json")
    assert all(b >= a for a, b in zip([l["bsf"] for l in lines], [l["bsf"] for l in lines][1:]))  # BSF never drops
    assert lines[-1]["matches"] == (4 + 1) * 2 + 3 * 3 * 2  # init (+ KKBase) and 3 generations of 3 candidates
    header, *rows = (out / "history.csv").read_text().splitlines()
    assert header.split(",")[:5] == ["generation", "matches", "bsf", "asf", "kkbase"] and len(rows) == 4
    assert len(header.split(",")) == 5 + 4  # one fitness column per individual
    from feaso_jax.teams.strategy import load_strategy

    assert load_strategy(out / "best.json").x.shape == (9,)
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["best_vs_seed.png", "bsf_asf.png", "formation.png", "population.png"]
    assert config.load(out / "config.toml").ea.population == 4  # the resolved config reloads


def test_same_seed_is_bit_identical_and_other_seeds_differ(reference, tiny, tmp_path):
    out, _ = reference
    again = evolve("--config", str(tiny), "--out", str(tmp_path / "again"), "--seed", "3")
    other = evolve("--config", str(tiny), "--out", str(tmp_path / "other"), "--seed", "4")
    assert again.returncode == 0 and other.returncode == 0, again.stderr + other.stderr
    assert (tmp_path / "again" / "history.csv").read_bytes() == (out / "history.csv").read_bytes()
    assert (tmp_path / "again" / "best.json").read_bytes() == (out / "best.json").read_bytes()
    assert (tmp_path / "other" / "history.csv").read_bytes() != (out / "history.csv").read_bytes()


def test_sigkill_mid_generation_then_resume_is_identical(tiny, tmp_path):
    # 300 s matches: a generation of the tiny config lasts about a second on the 2-core CPU, so
    # the kill lands inside generation 2 (with 30 s matches the engine played two more
    # generations in the half second before the kill)
    args = ("--config", str(tiny), "--set", "evaluation.match_seconds=300.0", "--seed", "3")
    out = tmp_path / "whole"
    assert evolve(*args, "--out", str(out)).returncode == 0
    run = tmp_path / "killed"
    p = subprocess.Popen(cmd(*args, "--out", str(run)), env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 600
    while not (run / "checkpoints" / "1.sha256").exists():
        assert p.poll() is None and time.time() < deadline, "the run ended before generation 1 was saved"
        time.sleep(0.02)
    time.sleep(0.2)  # generation 2 is being played
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (run / "checkpoints" / "3.sha256").exists()
    r = evolve("--resume", str(run))
    assert r.returncode == 0, r.stderr
    assert (run / "history.csv").read_bytes() == (out / "history.csv").read_bytes()
    assert (run / "best.json").read_bytes() == (out / "best.json").read_bytes()


def test_truncated_latest_checkpoint_falls_back_to_the_previous(reference, tmp_path):
    import shutil

    out, _ = reference
    run = tmp_path / "damaged"
    shutil.copytree(out, run)
    latest = run / "checkpoints" / "3"
    victim = max((f for f in latest.rglob("*") if f.is_file()), key=lambda f: f.stat().st_size)
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    r = evolve("--resume", str(run))
    assert r.returncode == 0, r.stderr
    assert "warning: checkpoint 3" in r.stderr and "damaged" in r.stderr
    assert (run / "checkpoints" / "damaged-3").is_dir()
    assert (run / "history.csv").read_bytes() == (out / "history.csv").read_bytes()  # generation 3 replayed


def test_bad_input_one_line_exit_2_nothing_overwritten(reference, tiny, tmp_path):
    out, _ = reference
    before = (out / "history.csv").read_bytes()
    cases = [
        (("--config", str(tmp_path / "missing.toml")), "no such config file"),
        (("--config", str(tiny), "--out", str(out), "--seed", "9"), "already holds a different run"),
        (("--config", str(tiny), "--out", str(out), "--seed", "3"), "already holds this run; continue it with --resume"),
        (("--resume", str(tmp_path)), "not a run directory"),
        (("--resume", str(out), "--seed", "4"), "--resume DIR continues that run with its own config"),
    ]
    for args, msg in cases:
        r = evolve(*args)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.splitlines()
        assert len(lines) == 1 and msg in lines[0], (args, r.stderr)
    assert (out / "history.csv").read_bytes() == before


@pytest.mark.parametrize(
    "patch, message",
    [
        ("[ea]\ngenerations = 3\nfoo = 1\n[evaluation]\nopponents = ['direct']\n", "unknown key ea.foo"),
        ("[ea]\npopulation = 4\n[evaluation]\nopponents = ['direct']\n", "missing key ea.generations"),
        ("[ea]\ngenerations = 3\npopulation = 4\nparents = 6\n[evaluation]\nopponents = ['direct']\n", "ea.parents: r must be in [2, population=4]"),
        ("[ea]\ngenerations = 3\nmutation_rate = 1.5\n[evaluation]\nopponents = ['direct']\n", "ea.mutation_rate: k must be in [0, 1]"),
        ("[ea]\ngenerations = 3\n[evaluation]\nopponents = ['rcss']\n", "unknown team 'rcss'"),
        ("[ea]\ngenerations = 'many'\n[evaluation]\nopponents = ['direct']\n", "ea.generations: expected an integer"),
        ("[run]\nx = 1\n", "unknown table [run]"),
        ("[ea\n", "not valid TOML"),
    ],
)
def test_config_errors_name_the_file_and_key(tmp_path, patch, message):
    path = tmp_path / "bad.toml"
    path.write_text(patch)
    with pytest.raises(config.ConfigError) as e:
        config.load(path)
    assert message in str(e.value) and str(path) in str(e.value)


def test_config_error_from_the_command_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[ea]\ngenerations = 3\nparents = 3\n[evaluation]\nopponents = ['direct']\n")
    r = evolve("--config", str(path), "--out", str(tmp_path / "run"))
    assert r.returncode == 2 and f"{path}: ea.parents: r must be even" in r.stderr
    assert not (tmp_path / "run").exists()


def test_shipped_experiments_load():
    paper = config.load(Path("experiments") / "paper.toml")
    assert (paper.ea.generations, paper.ea.parents, paper.ea.mutation_rate, paper.ea.random_injections) == (25, 6, 0.3, 2)
    assert (paper.ea.population, paper.ea.sigma, paper.evaluation.replicas, paper.evaluation.match_seconds) == (10, 2.0, 3, 300.0)
    assert paper.evaluation.opponents == ("direct",)
    from feaso_jax.studies import sweep_file

    for path in Path("experiments").glob("*.toml"):  # benchmark configs hold only [benchmark]
        if path.stem.startswith("sweep_"):  # an experiment config plus [sweep]
            assert sweep_file.load(path).settings
        else:
            config.load(path, required=() if path.stem.endswith("_benchmark") else config.REQUIRED)
