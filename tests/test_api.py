"""The public API (docs/api.md): what ``import feaso_jax`` exports and leaves alone, and each
function on real matches, runs and files."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np
import pytest

import feaso_jax
from feaso_jax import config
from feaso_jax.errors import UserError

ROOT = Path(__file__).parents[1]


def test_the_package_exports_its_api_and_imports_nothing_heavy():
    """``import feaso_jax`` lists the API, imports no JAX and leaves XLA_FLAGS as it was."""
    code = ("import os, sys; import feaso_jax; "
            "print(sorted(feaso_jax.__all__) == dir(feaso_jax), 'jax' in sys.modules, os.environ.get('XLA_FLAGS'))")
    env = {**os.environ, "XLA_FLAGS": "--xla_dump_to=/nonexistent-untouched"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.stdout.split() == ["True", "False", "--xla_dump_to=/nonexistent-untouched"], r.stderr
    assert {"evolve", "benchmark", "play", "fitness_function", "home_space", "configure_cpu"} <= set(feaso_jax.__all__)
    with pytest.raises(AttributeError):
        _ = feaso_jax.not_there


def test_play_gives_feaso_matchs_matches_as_arrays():
    """``play`` is ``feaso match``: the same keys, so the same goals match by match."""
    got = feaso_jax.play("base", "direct", n=8, seconds=20.0, seed=3)
    assert set(got) >= {"goals_against", "goals_for", "goal_difference", "points", "fitness"}
    assert all(v.shape == (8,) for v in got.values())
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "match", "--matches", "8", "--seconds", "20", "--seed", "3", "--json"],
                       capture_output=True, text=True, cwd=ROOT)
    rows = json.loads(r.stdout)["per_match"]
    assert [m["goals_against"] for m in rows] == got["goals_against"].astype(int).tolist()
    np.testing.assert_allclose([m["fitness"] for m in rows], got["fitness"], rtol=1e-5)
    with pytest.raises(UserError, match="unknown team"):
        feaso_jax.play("base", "nobody")


def test_a_batch_fitness_function_compares_rows_on_the_same_matches():
    f = feaso_jax.fitness_function(opponents=["direct", "wings"], matches=2, seconds=20.0)
    space = feaso_jax.home_space()
    x = np.stack([np.asarray(space.x_seed)] * 2 + [np.asarray(space.lower)])
    a, b = f(x, jax.random.key(0)), f(x, jax.random.PRNGKey(0))
    assert a.shape == (3,) and a[0] == a[1]  # equal rows, equal matches: equal fitness
    np.testing.assert_array_equal(a, b)  # a typed key and a raw one are the same key
    assert not np.array_equal(a, f(x, jax.random.key(1)))  # another key, other matches
    with pytest.raises(UserError, match="the 9 parameters of koalas"):
        f(np.zeros((2, 3)), jax.random.key(0))
    with pytest.raises(config.ConfigError, match="evaluation.opponents"):
        feaso_jax.fitness_function(opponents=["nobody"])


def test_evolve_and_benchmark_from_python(tmp_path):
    """A run from a Config object into a directory, its result object, a resume of the finished
    run (the same answer), and a benchmark of its best."""
    cfg = config.from_dict({"ea": {"generations": 1, "population": 4, "parents": 2, "random_injections": 1},
                            "evaluation": {"opponents": ["direct"], "replicas": 1, "match_seconds": 10.0}})
    result = feaso_jax.evolve(cfg, tmp_path / "run", seed=2)
    assert result.history["bsf"].shape == (2,) and result.history["matches"].tolist() == [5, 8]
    assert (tmp_path / "run" / "best.json").exists() and result.best.team.name == "koalas" and result.race is None
    again = feaso_jax.evolve(out=tmp_path / "run", resume=True)
    np.testing.assert_array_equal(again.best.x, result.best.x)
    with pytest.raises(UserError, match="already holds this run"):
        feaso_jax.evolve(cfg, tmp_path / "run", seed=2)
    record = feaso_jax.benchmark(tmp_path / "run", out=tmp_path / "bench", opponents=("direct",), matches=4, seconds=10.0)
    assert record["strategy_path"] == str(tmp_path / "run" / "best.json")
    assert (tmp_path / "bench" / "benchmark.md").exists() and not (tmp_path / ".bench.partial").exists()
    assert record["tables"][0]["opponent"] == "direct" and record["tables"][0]["matches"] == 4


def test_search_from_python(tmp_path):
    """The map of the box into a new directory: its record and files, its settings checked, and a
    second search into the same directory refused."""
    result, written = feaso_jax.search(tmp_path / "s", points=3, matches=2, eta=2, confirm=4, seconds=10.0, opponents=("direct",))
    assert sorted(p.name for p in written if p.suffix != ".png") == ["search.json", "search.md"]
    race = result["races"]["direct"]
    assert race["config"]["candidates"] == 4 and race["confirmation"]["fitness"]["winner"]["n"] == 4
    with pytest.raises(UserError, match="unknown settings"):
        feaso_jax.search(tmp_path / "t", pointz=3)
    with pytest.raises(UserError):
        feaso_jax.search(tmp_path / "s", points=3, matches=2, eta=2, confirm=4, seconds=10.0)


def test_sweep_from_python(tmp_path):
    """A 2-setting x 1-seed sweep of one generation into a new directory: its hooks, its summary
    record and files, its cells, and a second sweep into the same directory refused."""
    from feaso_jax.studies.sweep import Hooks

    (tmp_path / "s.toml").write_text(
        "[ea]\ngenerations = 1\npopulation = 4\nparents = 2\nrandom_injections = 1\n"
        '[evaluation]\nopponents = ["direct"]\nreplicas = 1\nmatch_seconds = 10.0\n'
        '[sweep]\nseeds = [0]\ndesign = "grid"\nreevaluate_matches = 2\n'
        '[sweep.axes.mutation_rate]\n"ea.mutation_rate" = [0.2, 0.4]\n')
    plans, said, rows = [], [], []
    hooks = Hooks(start=plans.append, say=said.append, generation=rows.append)
    summary, written = feaso_jax.sweep(tmp_path / "s.toml", tmp_path / "sw", hooks=hooks, overrides=["sweep.seeds=[1]"])
    assert plans == [{"settings": 2, "seeds": 1, "runs": 2, "generations": 1, "matches": 16, "device": plans[0]["device"]}]
    assert said[0].startswith("sweep of 2 settings x 1 seeds = 2 runs on ") and said[1].startswith("re-evaluating 2 best")
    assert [(r["generation"], r["runs"], r["matches"]) for r in rows] == [(0, 2, 10), (1, 2, 16)] and rows[-1]["runs_done"] == 2
    assert [p.name for p in written if p.suffix != ".png"] == ["summary.csv", "summary.md", "summary.json"]
    assert summary["axes"] == ["mutation_rate"] and [c["seed"] for c in summary["cells"]] == [1, 1]
    assert json.loads((tmp_path / "sw" / "summary.json").read_text()) == summary
    for cell in ("mutation_rate=0.2", "mutation_rate=0.4"):
        assert (tmp_path / "sw" / "cells" / cell / "seed=1" / "best.json").exists()
    with pytest.raises(UserError, match="already holds this sweep"):
        feaso_jax.sweep(tmp_path / "s.toml", tmp_path / "sw", overrides=["sweep.seeds=[1]"])
    with pytest.raises(UserError, match="keeps its own sweep file"):
        feaso_jax.sweep(tmp_path / "s.toml", tmp_path / "sw", resume=True)


def test_the_pymoo_example_runs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "pymoo_loop.py"), "2", "4", "1", "10"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("generation ") == 2 and "best fitness" in r.stdout and "warning" not in r.stderr.lower()


def test_the_evosax_example_runs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "evosax_loop.py"), "2", "4", "1", "10"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("generation ") == 2 and "best margin over KKBase" in r.stdout and "warning" not in r.stderr.lower()
