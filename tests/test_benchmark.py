"""`feaso benchmark` (paper section 5.3): real processes, real matches, its files and its refusals."""

import csv
import json
import subprocess
import sys
import time

import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ENV

from feaso_jax import config
from feaso_jax.engine import rollout
from feaso_jax.studies import benchmark, significance
from feaso_jax.teams.home import KKBASE
from feaso_jax.teams.strategy import save_strategy


def feaso_benchmark(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax", "benchmark", *args], capture_output=True, text=True, env=ENV, timeout=900)


@pytest.fixture(scope="module")
def base_as_evolved(tmp_path_factory):
    """KKBase's own strategy passed as KKEvolved, benchmarked for real against the training
    opponent: 4 matches of 30 s per home team."""
    tmp = tmp_path_factory.mktemp("bench")
    strategy = tmp / "seed.json"
    save_strategy(strategy, np.asarray(KKBASE))
    out = tmp / "out"
    r = feaso_benchmark("--strategy", str(strategy), "--opponents", "direct", "--matches", "4", "--seconds", "30", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, r


def test_common_random_numbers_kkbase_against_itself_is_identical(base_as_evolved):
    out, _ = base_as_evolved
    with open(out / "matches.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 * 4
    by_team = {t: [r for r in rows if r["team"] == t] for t in benchmark.HOME_TEAMS}
    strip = lambda rs: [{k: v for k, v in r.items() if k != "team"} for r in rs]
    assert strip(by_team["KKEvolved"]) == strip(by_team["KKBase"])  # the same seeds play the same matches
    assert strip(by_team["KKRandom"]) != strip(by_team["KKBase"])   # a different strategy plays differently
    result = json.loads((out / "benchmark.json").read_text())
    (table,) = result["tables"]
    c = next(c for c in table["comparisons"] if (c["a"], c["b"], c["measure"]) == ("KKEvolved", "KKBase", "fitness"))
    assert c["mean_difference"] == 0 and c["paired"]["p"] == 1.0 and c["p_holm"] == 1.0 and c["significant"] is False
    assert c["matches_needed"] is None  # inf: no number of matches shows a difference that is not there


def test_benchmark_writes_its_tables_csv_and_plot(base_as_evolved):
    out, r = base_as_evolved
    assert sorted(p.name for p in out.iterdir()) == ["benchmark.csv", "benchmark.json", "benchmark.md", "benchmark.png", "matches.csv"]
    assert (out / "benchmark.png").read_bytes()[:4] == b"\x89PNG"
    md = (out / "benchmark.md").read_text()
    assert md == r.stdout
    assert "## direct: the training opponent (Tables 10-11), 4 matches per team" in md
    assert "| KKEvolved vs KKBase | goals against |" in md and "| KKEvolved vs KKRandom | goals against |" in md
    assert "| Holm p |" in md and "| matches needed |" in md and "over all 15 paired tests of this benchmark" in md
    result = json.loads((out / "benchmark.json").read_text())
    assert result["config"]["matches"] == 4 and result["config"]["seconds"] == 30.0
    assert result["provenance"]["versions"]["jax"] and result["provenance"]["backend"] == "cpu"
    team = result["tables"][0]["teams"]["KKRandom"]
    assert team["goals_against"]["n"] == 4 and team["goals_against"]["low"] <= team["goals_against"]["mean"] <= team["goals_against"]["high"]
    with open(out / "benchmark.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["team"] for r in rows] == list(benchmark.HOME_TEAMS) and all(r["opponent"] == "direct" for r in rows)
    # the summary is the matches' mean
    with open(out / "matches.csv") as f:
        fit = [float(m["fitness"]) for m in csv.DictReader(f) if m["team"] == "KKRandom"]
    assert float(rows[0]["fitness_mean"]) == pytest.approx(np.mean(fit), rel=1e-6)


def test_an_existing_benchmark_is_not_overwritten(base_as_evolved, tmp_path):
    out, _ = base_as_evolved
    before = (out / "benchmark.json").read_bytes()
    r = feaso_benchmark("--strategy", str(out.parent / "seed.json"), "--out", str(out))
    assert r.returncode == 2 and "is not empty" in r.stderr
    assert (out / "benchmark.json").read_bytes() == before


@pytest.mark.parametrize(
    "content,message",
    [
        ('{"lm_x": 9}', "field 'rm_x': missing"),
        ('{"lm_x": 99, "rm_x": 9, "ld_x": 4, "rd_x": 4, "ld_dy": 3, "rd_dy": 3, "cd_ball": 3, "ls_ball": 3, "rs_ball": 3}', "outside the bounds"),
        ("not json", "not valid JSON"),
    ],
)
def test_a_bad_strategy_is_refused_before_any_match(tmp_path, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    r = feaso_benchmark("--strategy", str(bad), "--out", str(out))
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists() and r.stdout == ""
    assert time.perf_counter() - t0 < 60  # no engine was built, no match compiled


@pytest.mark.parametrize(
    "args,message",
    [
        (["--opponents", "direct,nobody"], "unknown team 'nobody'"),
        (["--opponents", "direct,direct"], "lists a team twice"),
        (["--matches", "0"], "expected a positive integer"),
    ],
)
def test_bad_flags_give_one_line(tmp_path, args, message):
    good = tmp_path / "seed.json"
    save_strategy(good, np.asarray(KKBASE))
    r = feaso_benchmark("--strategy", str(good), "--out", str(tmp_path / "out"), *args)
    assert r.returncode == 2 and message in r.stderr and not (tmp_path / "out").exists()


def test_a_run_directory_without_best_json_is_refused(tmp_path):
    r = feaso_benchmark("--strategy", str(tmp_path))
    assert r.returncode == 2 and "best.json: no such strategy file" in r.stderr


def test_benchmark_config_unknown_key_and_bad_value(tmp_path):
    good = tmp_path / "seed.json"
    save_strategy(good, np.asarray(KKBASE))
    for text, message in (("[benchmark]\nmatchs = 10\n", "unknown key benchmark.matchs"),
                          ("[benchmark]\nmatches = 1\n", "benchmark.matches: must be >= 2"),
                          ('[benchmark]\ntraining_opponent = "x"\n', "benchmark.training_opponent")):
        cfg = tmp_path / "b.toml"
        cfg.write_text(text)
        r = feaso_benchmark("--strategy", str(good), "--config", str(cfg), "--out", str(tmp_path / "out"))
        assert r.returncode == 2 and message in r.stderr and str(cfg) in r.stderr


def synthetic_samples():
    """10 matches per home team on common seeds: KKEvolved concedes one goal fewer than KKBase
    in 4 of them (paired p = 0.037), KKRandom differs from KKBase by a zero-mean +-1; the fitness
    and the other measures are the same for all three."""
    base = np.array([1, 0, 2, 1, 0, 1, 3, 0, 1, 2], float)
    goals = {"KKBase": base, "KKEvolved": base + [-1, 0, -1, 0, -1, 0, -1, 0, 0, 0], "KKRandom": base + [1, -1, 0, 0, 1, -1, 0, 0, 1, -1]}
    same = np.linspace(0.0, 0.9, 10)
    other = {"first_goal_against_s": np.where(base > 0, 60.0, np.nan), "possession_against": same, "out_of_danger": same,
             "fitness": same, "goals_for": same, "goal_difference": same, "points": same}
    return {team: {"goals_against": g, **other} for team, g in goals.items()}


def test_significant_is_the_holm_corrected_paired_p():
    """Two opponents' tables, 30 comparisons in all: KKEvolved vs KKBase has a raw paired p
    below 0.05 but is not significant once Holm's correction covers the whole run."""
    tables = [benchmark.summarise(synthetic_samples(), 0.95, 0.05) for _ in ("direct", "champion")]
    corrected = benchmark.holm_correct(tables, 0.05)
    comparisons = [c for t in corrected for c in t["comparisons"]]
    raw = [c["paired"]["p"] for c in comparisons]
    assert [c["p_holm"] for c in comparisons] == pytest.approx(significance.holm(raw).tolist())
    assert all(c["significant"] == (c["p_holm"] < 0.05) for c in comparisons)
    c = next(c for c in comparisons if (c["a"], c["b"], c["measure"]) == ("KKEvolved", "KKBase", "goals_against"))
    assert c["paired"]["p"] < 0.05 <= c["p_holm"] and c["significant"] is False
    assert c["p_holm"] == pytest.approx(min(1.0, 30 * c["paired"]["p"]))  # the smallest p of 30 (tied with its copy)
    d = synthetic_samples()["KKEvolved"]["goals_against"] - synthetic_samples()["KKBase"]["goals_against"]
    assert c["matches_needed"] == significance.matches_needed(d.std(ddof=1), d.mean()) > 10
    assert "p_holm" not in tables[0]["comparisons"][0]  # the input tables are left as they were


def test_paper_protocol_config():
    bm = config.load("experiments/paper_benchmark.toml", required=()).benchmark
    assert benchmark.opponent_plan(bm) == [("direct", 40), ("swarm", 10), ("wings", 10), ("passing", 10), ("champion", 10)]
    assert config.Config().benchmark.matches == 500


def test_benchmark_keys_are_fresh_and_independent_of_the_other_opponents():
    """No benchmark match replays an EA match (any generation, slot, replica, opponent), and the
    matches against one opponent do not depend on which others are benchmarked."""
    bench = {tuple(k) for o in ("direct", "champion") for k in np.asarray(benchmark.match_keys(0, o, 64)).tolist()}
    assert len(bench) == 128
    g, s, r = jnp.meshgrid(jnp.arange(30), jnp.arange(16), jnp.arange(8), indexing="ij")
    ea = {tuple(k) for k in np.asarray(rollout.match_keys(0, g, s, r, 0).reshape(-1, 2)).tolist()}
    assert not bench & ea
    plan = benchmark.opponent_plan(config.BenchmarkConfig(opponents=("swarm", "direct"), matches=5, training_matches=7))
    assert plan == [("direct", 7), ("swarm", 5)]


def test_every_built_in_team_has_its_own_key_number_by_name():
    """Match keys number the teams by name (``registry.KEY_INDEX``), not by their place in a
    list: adding a team cannot move another's benchmark matches. Team files number above."""
    from feaso_jax.teams import TEAMS, team_index
    from feaso_jax.teams.registry import KEY_INDEX

    assert set(KEY_INDEX) == set(TEAMS) and len(set(KEY_INDEX.values())) == len(KEY_INDEX)
    assert max(KEY_INDEX.values()) < 1000 <= team_index("examples/wall_team.py:WALL")
    assert [team_index(n) for n in ("direct", "champion", "koalas")] == [0, 4, 7]  # the numbers every benchmark so far used
