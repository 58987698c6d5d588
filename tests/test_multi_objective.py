"""Multi-objective evolution as a user runs it: `feaso evolve` with NSGA-II on ``koalas-full``,
its raced front, a resume that gives the same front, `feaso pick`; real processes and matches."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import ENV

from feaso_jax.engine.measures import objective_values, per_match
from feaso_jax.engine.stats import FitnessParams, MatchStats
from feaso_jax.studies import front

TINY = """
[ea]
algorithm = "nsga2"
generations = 3

[evaluation]
home = "koalas-full"
opponents = ["direct", "wings"]
replicas = 1
match_seconds = 30.0
common_keys = true

[nsga2]
population = 4
objectives = ["goals_against", "goals_for", "goals_against@wings"]
start = "robust-general"

[race]
confirm_matches = 4
front_aim = "goals_against"
replace_start_p = 0.5
"""


def feaso(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=ENV, timeout=900)


def evolve(*args):
    return feaso("evolve", *args)


def pick(*args):
    return feaso("pick", *args)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mo")
    (tmp / "tiny.toml").write_text(TINY)
    out = tmp / "whole"
    r = evolve("--config", str(tmp / "tiny.toml"), "--out", str(out), "--seed", "5", "--log-json")
    assert r.returncode == 0, r.stderr
    return out, r


def test_a_run_writes_its_raced_front_and_its_pick(run):
    out, r = run
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert [row["generation"] for row in lines[:4]] == [0, 1, 2, 3]
    assert lines[3]["matches"] == 4 * 2 + 3 * 8 * 2  # X_seed and 3 in generation 0, then 4 offspring + 4 survivors
    assert "front" in lines[4] and "done" in lines[5]
    record = json.loads((out / "front.json").read_text())
    rows = record["contestants"]
    assert record["home"] == "koalas-full"
    assert record["objectives"] == ["goals_against", "goals_for", "goals_against@wings"]
    assert rows[0]["name"] == "KKBase" and rows[0]["versus_kkbase"] is None and len(rows) >= 3
    # the warm start races too: the strategy the run set out to improve, KKBase's attack with it
    from feaso_jax.teams.full import with_attack
    from feaso_jax.teams.strategy import named_strategy

    assert rows[1]["name"] == "start (robust-general)"
    np.testing.assert_allclose(rows[1]["strategy"], with_attack(named_strategy("robust-general")[1].x), rtol=1e-6)
    assert all(r["measures"]["goals_against"]["n"] == 2 * 4 for r in rows)  # 4 fresh matches per opponent
    assert all(r["measures"]["goals_against@wings"]["n"] == 4 for r in rows)  # those against wings
    assert "goals against per match against wings" in (out / "front.md").read_text()
    # the run's pick (race.front_aim): the fewest goals against of the contestants that concede no
    # more than KKBase overall and against the objective's opponent, the start among them
    # (race.replace_start_p): where the start qualifies, only the contestants that beat it on
    # goals against with a Holm p below 0.5 may replace it
    assert record["aim"] == "goals_against" and record["replace_start_p"] == 0.5
    guarded = ga_no_worse(rows, 1)
    assert record["pick"]["rule"] == "the best goals_against with goals_against, goals_against@wings no worse than KKBase's" + (
        "; another than start (robust-general) only where it beats it on goals_against with Holm p < 0.5" if guarded else "")
    ga = lambda i, m: rows[i]["measures"][m]["mean"]
    assert all(ga(record["pick"]["index"], m) <= ga(0, m) for m in ("goals_against", "goals_against@wings"))
    eligible = [i for i in range(len(rows)) if ga_no_worse(rows, i)
                and (not guarded or i in [1, *front.beats_start(record, "goals_against", 0.5)])]
    assert ga(record["pick"]["index"], "goals_against") == min(ga(i, "goals_against") for i in eligible)
    for row in rows:  # goal difference is goals for - goals against, match by match
        m = row["measures"]
        assert m["goal_difference"]["mean"] == pytest.approx(m["goals_for"]["mean"] - m["goals_against"]["mean"])
    # the raced front: no contestant dominates a member on the raced means
    F = np.array([[-r["measures"][m]["mean"] if m.startswith("goals_against") else r["measures"][m]["mean"]
                   for m in record["objectives"]] for r in rows])
    assert [r["on_front"] for r in rows] == front_mask(F)
    assert record["hypervolume"]["value"] >= 0.0
    # every contestant but the start has its paired test against it
    assert record["start"] == 1
    assert [r["versus_start"] is None for r in rows] == [i == 1 for i in range(len(rows))]
    assert rows[0]["versus_start"]["goals_against"]["mean_difference"] == pytest.approx(ga(0, "goals_against") - ga(1, "goals_against"))
    best = json.loads((out / "best.json").read_text())
    assert best["team"] == "koalas-full" and len(best) == 21
    assert [best[k] for k in list(best)[1:]] == pytest.approx(rows[record["pick"]["index"]]["strategy"], rel=1e-6)
    csv_rows = (out / "front.csv").read_text().splitlines()
    assert len(csv_rows) == len(rows) + 1 and csv_rows[0].startswith("name,on_front,picked,goals_against")
    assert "Hypervolume" in (out / "front.md").read_text()
    assert (out / "plots" / "front.png").stat().st_size > 1000


def front_mask(F):
    return [not any(np.all(G >= f) and np.any(G > f) for G in F) for f in F]


def test_a_resumed_run_has_the_same_history_and_front(run, tmp_path):
    out, _ = run
    cut = tmp_path / "cut"
    shutil.copytree(out, cut)
    for step in ("2", "3"):  # as if it crashed in generation 2
        shutil.rmtree(cut / "checkpoints" / step)
        (cut / "checkpoints" / f"{step}.sha256").unlink()
    for name in ("front.json", "front.csv", "front.md", "front-progress.json", "best.json"):
        (cut / name).unlink()
    r = evolve("--resume", str(cut))
    assert r.returncode == 0, r.stderr
    for name in ("history.csv", "front.json", "front.csv", "best.json"):
        assert (cut / name).read_bytes() == (out / name).read_bytes(), name
    # a front race stopped after its first contestant goes on from there, to the same front
    part = tmp_path / "part"
    shutil.copytree(out, part)
    progress = json.loads((part / "front-progress.json").read_text())
    progress["played"] = progress["played"][:1]
    (part / "front-progress.json").write_text(json.dumps(progress))
    (part / "front.json").unlink()
    r = evolve("--resume", str(part))
    assert r.returncode == 0, r.stderr
    assert "contestant 1/" not in r.stdout + r.stderr and "contestant 2/" in r.stdout + r.stderr
    assert (part / "front.json").read_bytes() == (out / "front.json").read_bytes()


def ga_no_worse(rows, i):
    """Whether contestant ``i`` concedes no more than KKBase overall and against wings."""
    return all(rows[i]["measures"][m]["mean"] <= rows[0]["measures"][m]["mean"] for m in ("goals_against", "goals_against@wings"))


def test_pick_by_a_rule_writes_a_strategy_file(run, tmp_path):
    out, _ = run
    record = json.loads((out / "front.json").read_text())
    rows = record["contestants"]
    # the rules below unguarded (--replace-start-p 1); the run's own guard (0.5) after them
    r = pick(str(out), "--aim", "goals_for", "--no-worse", "none", "--out", str(tmp_path / "p.json"), "--replace-start-p", "1")
    assert r.returncode == 0, r.stderr
    most = max(range(len(rows)), key=lambda i: (rows[i]["measures"]["goals_for"]["mean"], -i))
    assert json.loads((tmp_path / "p.json").read_text())["team"] == "koalas-full"
    assert rows[most]["name"] in r.stdout
    r = pick(str(out), "--json", "--weight", "goals_for=1", "--weight", "goals_against=3", "--replace-start-p", "1")
    got = json.loads(r.stdout)
    score = lambda i: rows[i]["measures"]["goals_for"]["mean"] - 3 * rows[i]["measures"]["goals_against"]["mean"]
    ok = [i for i in range(len(rows)) if rows[i]["measures"]["goals_against"]["mean"] <= rows[0]["measures"]["goals_against"]["mean"]]
    assert got["index"] == max(ok, key=lambda i: (score(i), -i))
    r = pick(str(out), "--json", "--no-worse", "goals_against@wings", "--replace-start-p", "1")
    got = json.loads(r.stdout)
    assert got["rule"].startswith("the best goals_against with goals_against@wings no worse than KKBase's")  # the run's aim
    ok = [i for i in range(len(rows)) if rows[i]["measures"]["goals_against@wings"]["mean"] <= rows[0]["measures"]["goals_against@wings"]["mean"]]
    assert got["index"] == max(ok, key=lambda i: (-rows[i]["measures"]["goals_against"]["mean"], -i))
    r = pick(str(out), "--weight", "goals_for=1")  # the run's guard tests one measure
    assert (r.returncode, "tests one aim" in r.stderr) == ((2, True) if ga_no_worse(rows, 1) else (0, False)), r.stderr
    # the start's guard from the command line: the start, or a contestant the paired tests let past it
    r = pick(str(out), "--json", "--replace-start-p", "0.05")
    got, guarded = json.loads(r.stdout), ga_no_worse(rows, 1)
    assert got["index"] in ([1] + front.beats_start(record, "goals_against", 0.05) if guarded else range(len(rows)))
    assert ("Holm p < 0.05" in got["rule"]) == guarded
    for args, message in (((str(tmp_path),), "has no front.json"), ((str(out), "--aim", "possession"), "expected one of"),
                          ((str(out), "--replace-start-p", "0"), "expected a level in (0, 1], got 0"),
                          ((str(out), "--aim", "goals_for@direct"), "unknown measure 'goals_for@direct'"),
                          ((str(out), "--no-worse", "none", "--no-worse", "points"), "give it alone")):
        r = pick(*args)
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_objectives_are_the_measures_in_the_sense_an_optimizer_maximises():
    stats = MatchStats.zeros()
    import jax

    stats = jax.tree.map(lambda a: np.stack([a] * 3), stats)
    stats.goals = np.array([[2, 1], [0, 3], [1, 1]], np.int32)
    v = np.asarray(objective_values(stats, ("goals_against", "goals_for", "goal_difference", "points")))
    m = per_match(stats, FitnessParams())
    np.testing.assert_array_equal(v[:, 0], -m["goals_against"])
    np.testing.assert_array_equal(v[:, 1:], np.stack([m["goals_for"], m["goal_difference"], m["points"]], axis=1))


def test_picks_measures_are_the_front_races():
    from feaso_jax.cli.pick import MEASURE_NAMES
    from feaso_jax.engine.measures import OBJECTIVES

    assert MEASURE_NAMES == front.MEASURED and set(front.MEASURED) <= set(OBJECTIVES)
    assert front.measured(("goals_against", "possession_against")) == (*front.MEASURED, "possession_against")


def test_pick_keeps_to_its_constraint():
    def row(name, ga, gf):
        return {"name": name, "strategy": [0.0], "measures": {m: {"mean": v} for m, v in
                (("goals_against", ga), ("goals_for", gf), ("goal_difference", gf - ga), ("points", 1.0), ("fitness", 0.0))}}

    record = {"objectives": ["goals_against", "goals_for"],
              "contestants": [row("KKBase", 1.0, 1.0), row("a", 1.2, 2.5), row("b", 0.9, 1.4), row("c", 0.5, 0.6)]}
    assert front.pick(record)["name"] == "b"  # a scores most but concedes more than KKBase
    assert front.pick(record, no_worse=())["name"] == "a"
    assert front.pick(record, "goals_against")["name"] == "c"
    assert front.pick({**record, "contestants": record["contestants"][:2]})["name"] == "KKBase"
    with pytest.raises(ValueError, match="unknown measure"):
        front.pick(record, "possession")


def test_a_guarded_start_is_replaced_only_by_a_significant_win():
    from feaso_jax.studies import significance

    rng = np.random.default_rng(0)
    kk = rng.poisson(1.0, 400).astype(float)
    per = {"KKBase": kk, "start (rg)": np.maximum(kk - rng.binomial(1, 0.2, 400), 0)}
    per["noise"] = np.maximum(per["start (rg)"] - rng.binomial(1, 0.01, 400), 0)  # 0.01 fewer: noise
    per["clear"] = np.maximum(per["start (rg)"] - rng.binomial(1, 0.3, 400), 0)

    def record(names):
        rows = [{"name": n, "strategy": [float(i)],
                 "measures": {m: {"mean": float(per[n].mean() if m == "goals_against" else 0.0)} for m in front.MEASURED},
                 "versus_start": None if n == "start (rg)" else {"goals_against": significance.compare(per[n], per["start (rg)"])}}
                for i, n in enumerate(names)]
        return {"objectives": ["goals_against", "goals_for"], "contestants": rows, "aim": "goals_against",
                "start": names.index("start (rg)"), "replace_start_p": 0.05}

    r = record(["KKBase", "start (rg)", "noise"])
    assert front.pick(r)["name"] == "start (rg)"  # 0.01 fewer goals is no reason to leave the start
    assert "beats it on goals_against with Holm p < 0.05" in front.pick(r)["rule"]
    assert front.pick(r, replace_start_p=1.0)["name"] == "noise"  # the unguarded rule: any better mean
    per["same"] = per["start (rg)"]  # no test (p NaN; null in a front.json): never a win
    r = record(["KKBase", "start (rg)", "noise", "clear", "same"])
    assert front.beats_start(r, "goals_against", 0.05) == [3] and front.pick(r)["name"] == "clear"
    r["contestants"][4]["versus_start"]["goals_against"]["paired"]["p"] = None
    assert front.beats_start(r, "goals_against", 0.05) == [3]
    with pytest.raises(ValueError, match="tests one aim"):
        front.pick(r, weights={"goals_against": 1.0})
    assert front.pick(r, weights={"goals_against": 1.0}, replace_start_p=1.0)["name"] == "clear"
    # a start that concedes more than KKBase is not guarded: the ordinary rule picks
    per["start (rg)"] = kk + 1
    r = record(["KKBase", "start (rg)", "noise"])
    assert front.pick(r)["name"] == "noise" and "Holm" not in front.pick(r)["rule"]


def test_a_warm_start_joins_the_first_population(tmp_path):
    from feaso_jax import config
    from feaso_jax.ea import nsga2
    from feaso_jax.evolution.step import optimizer_of
    from feaso_jax.teams import home_team
    from feaso_jax.teams.full import SPACE, with_attack
    from feaso_jax.teams.strategy import named_strategy, save_strategy

    data = {"ea": {"algorithm": "nsga2", "generations": 1}, "evaluation": {"home": "koalas-full", "opponents": ["direct"]},
            "nsga2": {"population": 6, "start": "robust-general"}}
    cfg = config.from_dict(data)
    import jax

    first = np.asarray(nsga2.ask_initial(optimizer_of(cfg)[1], jax.random.PRNGKey(0)))
    general = named_strategy("robust-general")[1].x
    np.testing.assert_array_equal(first[0], np.asarray(SPACE.x_seed))
    np.testing.assert_allclose(first[1], with_attack(general))  # its defence, KKBase's attack
    np.testing.assert_array_equal(first[1, 9:], np.asarray(SPACE.x_seed)[9:])
    spread = np.abs(first[2:] - first[1]).mean(0) / (np.asarray(SPACE.hi) - np.asarray(SPACE.lo))
    assert 0.02 < spread.mean() < 0.2  # the rest of the population drawn around the start
    full = tmp_path / "full.json"
    save_strategy(full, first[2], home_team(cfg.evaluation.home))
    for home, start, message in (("koalas", str(full), "a strategy of team 'koalas-full', not of 'koalas'"),
                                 ("koalas-full", str(tmp_path / "missing.json"), "no such strategy file")):
        bad = {**data, "evaluation": {"home": home, "opponents": ["direct"]}, "nsga2": {"population": 6, "start": start}}
        with pytest.raises(config.ConfigError, match=f"nsga2.start: .*{message}"):
            config.from_dict(bad)



def test_an_objective_restricted_to_one_opponent_is_the_mean_of_its_matches_alone():
    """match_objectives' "goals_against@wings": the optimizer's mean over all of a candidate's
    matches (columns x replicas) equals its mean over the wings column; the plain measure's is
    the mean over every column."""
    import jax

    from feaso_jax import config
    from feaso_jax.ea import nsga2
    from feaso_jax.evaluation import pfem

    cfg = config.from_dict({"evaluation": {"opponents": ["direct", "wings"], "replicas": 3, "styles": 2}})
    n, columns = 2, 4  # two candidates; direct, wings and two styles
    goals = np.random.default_rng(0).integers(0, 4, (n * columns * 3, 2)).astype(np.int32)
    stats = jax.tree.map(lambda a: np.stack([a] * len(goals)), MatchStats.zeros())
    stats.goals = goals
    names = ("goals_against", "goals_against@wings", "goals_for@direct")
    v = np.asarray(pfem.match_objectives(cfg.evaluation, names, stats, n))
    against = goals[:, 1].reshape(n, columns, 3)
    estimate = np.asarray(nsga2._samples(v)).mean(-1)  # what NSGA-II pools: the mean of every sample
    np.testing.assert_allclose(estimate[:, 0], -against.mean((1, 2)), rtol=1e-6)
    np.testing.assert_allclose(estimate[:, 1], -against[:, 1].mean(-1), rtol=1e-6)
    np.testing.assert_allclose(estimate[:, 2], goals[:, 0].reshape(n, columns, 3)[:, 0].mean(-1), rtol=1e-6)
    bad = {"evaluation": {"opponents": ["direct"]}, "ea": {"algorithm": "nsga2"}, "nsga2": {"objectives": ["goals_for", "goals_against@wings"]}}
    with pytest.raises(config.ConfigError, match="nsga2.objectives: 'goals_against@wings' names 'wings', which is not one of"):
        config.from_dict(bad)
    bad["nsga2"]["objectives"] = ["goals_for", "possession@direct"]
    with pytest.raises(config.ConfigError, match="unknown objective 'possession@direct'"):
        config.from_dict(bad)
