"""Scouting (``logs.play_style``, ``studies.scout``, `feaso scout`): the play-style measures are the
same from an engine match and from its SimSpark log; a style is fitted back from the logs of a
known style; the real logs in tests/data are reported, not fitted. Real matches and logs."""

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ENV

from feaso_jax.engine import rollout
from feaso_jax.logs import play_style, simspark_writer
from feaso_jax.studies import scout, scout_fit, scout_recovery
from feaso_jax.teams import get_team, home_side
from feaso_jax.teams.styles import SPACE, imitation

DATA = Path(__file__).parent / "data"


def feaso(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=ENV, timeout=900)


def test_a_match_and_its_simspark_log_give_the_same_measures(engine, tmp_path):
    keys = rollout.match_keys(1, jnp.arange(2))
    h, hp = home_side("base", keys)
    _, frames = jax.device_get(rollout.play_matches(engine, h, get_team("wings"), hp, (), keys, 60.0, record=True))
    direct = np.asarray(play_style.measure_matches(frames, engine.decision_dt, side=1))
    assert np.isfinite(direct[:, [0, 1, 2, 3, 6, 8]]).all()
    for i in range(2):
        simspark_writer.write(tmp_path / f"m{i}.log.gz", jax.tree.map(lambda a: a[i], frames), ("home", "away"))
    measured, names, skipped, seconds = scout.log_measures(((str(p), None) for p in sorted(tmp_path.glob("*.log.gz"))), "right")
    assert not skipped and len(names) == 2 and np.allclose(seconds, 60.0, atol=0.5)
    assert scout.match_seconds(seconds) == 60.0 and scout.match_seconds([300.0, 297.0, 600.0]) == 300.0
    np.testing.assert_allclose(measured, direct, rtol=5e-3, atol=1e-3)  # the log keeps positions to the millimetre
    # the other side, and by the team's name in the log
    left, _, _, _ = scout.log_measures([(str(tmp_path / "m0.log.gz"), None)], "home")
    np.testing.assert_allclose(left[0], np.asarray(play_style.measure_matches(frames, engine.decision_dt, side=0))[0], rtol=5e-3, atol=1e-3)


def test_a_fit_recovers_a_style_that_plays_like_the_logs(engine):
    true = np.asarray(imitation("wings"))
    logs_measures = scout_fit.simulate(engine, true[None], 32, 120.0, 99, 7, 0)[0]  # 32 "logs" of a known style
    fs = scout_fit.FitSettings(table=128, table_matches=2, iterations=5, design=16, matches=4, check_matches=32, probe_matches=4)
    table = scout_fit.reference_table(engine, fs, seed=3)
    assert table["z"].shape == (128, SPACE.dim) and table["measures"].shape == (128, 2, len(play_style.MEASURES))
    fitted = scout_fit.fit(engine, logs_measures, fs, seed=0, table=table)
    seed_distance = scout_fit.distance(scout_fit.simulate(engine, np.asarray(SPACE.x_seed)[None], 32, 120.0, 0, 5, 0),
                                   fitted["target"], fitted["scale"])[0]
    assert fitted["distance"] < min(0.5, seed_distance / 10), (fitted["distance"], seed_distance)  # direct's imitation is far
    assert len(fitted["history"]) == fs.iterations and np.all(np.asarray(SPACE.clip(fitted["style"])) == fitted["style"])
    c = scout.check(engine, logs_measures, fitted["style"], fs)
    assert sum(r["agree"] for r in c["measures"]) >= 8, c["measures"]
    assert all(0 <= r["p"] <= r["holm_p"] <= 1 for r in c["measures"])  # Holm's adjustment only raises a p
    assert len(c["dimensions"]) == SPACE.dim


def test_recovery_counts_the_points_that_agree_per_point_and_over_the_study(engine):
    fs = scout_fit.FitSettings(table=32, table_matches=1, iterations=1, design=4, matches=2, seconds=60.0,
                               check_matches=8, probe_matches=2)
    out = scout_recovery.recovery(engine, 2, 8, fs, seed=5)
    assert len(out["rows"]) == 2 and all(set(r["p"]) == set(r["agree"]) | set(r["disagree"]) for r in out["rows"])
    assert all(np.isnan(v) or 0 <= v <= 1 for r in out["rows"] for v in [*r["p"].values(), *r["true_p"].values()])
    # Holm over the whole study's measures is stricter per test than over one point's, never looser
    assert out["all_agree"] <= out["all_agree_study"] <= 2 and out["true_all_agree"] <= out["true_all_agree_study"] <= 2
    # 0.001 x 3 tests rejects point 0's first measure; point 1's 0.04 x 2 = 0.08 does not
    assert scout_recovery.agree_over_the_study([{"a": 0.001, "b": 0.5}, {"a": 0.04}]) == 1
    assert scout_recovery.agree_over_the_study([{"a": 0.03}, {"a": 0.04}]) == 2  # each alone would fail at 0.05
    assert scout_recovery.agree_over_the_study([{"a": float("nan")}, {"a": 0.5}]) == 1  # no test, as per point: no agreement
    # a study split between machines: one point measured alone is the same point, measured the same
    part = scout_recovery.recovery(engine, 2, 8, fs, seed=5, only=[1])
    assert part["only"] == [1] and [r["point"] for r in part["rows"]] == [1]
    assert part["rows"][0]["true"] == out["rows"][1]["true"] and part["rows"][0]["fitted"] == out["rows"][1]["fitted"]
    # a study that stopped goes on: the rows it kept are not measured again
    again = scout_recovery.recovery(engine, 2, 8, fs, seed=5, done=[{**out["rows"][0], "distance": -1.0}])
    assert again["rows"][0]["distance"] == -1.0 and again["rows"][1] == out["rows"][1]
    with pytest.raises(ValueError, match=r"must be in \[0, 2\)"):
        scout_recovery.recovery(engine, 2, 8, fs, seed=5, only=[2])


def test_a_counter_that_kept_its_start_has_the_starts_matches(tmp_path):
    """A raced-start run that answered with robust-general: the comparison plays it once, and the
    report names the pick."""
    root = Path(__file__).parent.parent
    team = tmp_path / "e2e" / "direct"
    shutil.copytree(root / "docs" / "results" / "scout-e2e" / "direct" / "scouted", team / "scouted")
    (team / "counter").mkdir()
    shutil.copy(root / "docs" / "results" / "scout-e2e-start-raced" / "seed2" / "direct" / "counter" / "best.json", team / "counter")
    (team / "counter" / "front.json").write_text(json.dumps({"pick": {"name": "start (robust-general)"}}))
    r = subprocess.run([sys.executable, str(root / "perf" / "scout_end_to_end.py"), "--teams", "direct", "--out", str(tmp_path / "e2e"),
                        "--matches", "4", "--seconds", "20"], capture_output=True, text=True, env=ENV, timeout=900)
    assert r.returncode == 0 and "+ feaso" not in r.stderr, r.stderr  # nothing to record, scout or evolve
    (row,) = json.loads(r.stdout)["rows"]
    assert row["pick"] == "start (robust-general)" and row["means"]["counter"] == row["means"]["robust-general"]
    assert "| direct | start (robust-general) |" in (tmp_path / "e2e" / "report.md").read_text()


def test_the_recovery_study_goes_on_where_it_stopped(tmp_path):
    progress = tmp_path / "progress.json"
    tiny = [sys.executable, str(Path(__file__).parent.parent / "perf" / "scout_recovery.py"), "--points", "2", "--logs", "8", "--table", "32",
            "--iterations", "1", "--design", "4", "--matches", "2", "--seconds", "60", "--check-matches", "8",
            "--probe-matches", "2", "--seed", "5", "--progress", str(progress)]
    first = subprocess.run([*tiny, "--only", "1"], capture_output=True, text=True, env=ENV, timeout=900)
    assert first.returncode == 0, first.stderr
    assert [r["point"] for r in json.loads(progress.read_text())["rows"]] == [1]
    whole = subprocess.run(tiny, capture_output=True, text=True, env=ENV, timeout=900)
    assert whole.returncode == 0, whole.stderr
    assert "point 0:" in whole.stderr and "point 1:" not in whole.stderr  # point 1 was kept, not measured again
    out = json.loads(whole.stdout)
    assert [r["point"] for r in out["rows"]] == [0, 1] and out["rows"][1] == json.loads(first.stdout)["rows"][0]


def test_more_starts_never_fit_worse_on_the_fits_fresh_matches(engine):
    fs = scout_fit.FitSettings(table=32, table_matches=1, iterations=2, design=4, matches=2, seconds=60.0, check_matches=8)
    logs = scout_fit.simulate(engine, np.asarray(imitation("passing"))[None], 8, 60.0, 99, 7, 0)[0]
    table = scout_fit.reference_table(engine, fs, seed=3)
    one = scout_fit.fit(engine, logs, fs, seed=0, table=table)
    three = scout_fit.fit(engine, logs, dataclasses.replace(fs, starts=3), seed=0, table=table)
    # the first search is the single search, and its finalists are among the three searches'
    np.testing.assert_array_equal(three["starts"][0], one["start"])
    assert three["starts"].shape == (3, SPACE.dim) and three["search"] in (0, 1, 2)
    assert three["distance"] <= one["distance"]
    np.testing.assert_array_equal(three["start"], three["starts"][three["search"]])


def test_the_distance_has_a_floor_for_a_measure_the_logs_show_constant():
    logs = np.ones((40, 3))
    logs[:, 1] = np.arange(40)  # one measure spreads, two are constant (a team that never scores)
    table = {"measures": np.stack([np.full((8, 4), v) + np.arange(4) * 0.5 for v in range(3)], -1)}
    scale = scout_fit.scales(logs, table)
    assert scale[1] == np.std(np.arange(40), ddof=1) and scale[0] == scale[2] == 0.25 * np.std(np.arange(4) * 0.5, ddof=1)
    assert scout._welch_p(np.zeros(5), np.zeros(9)) == 1.0 and scout._welch_p(np.zeros(5), np.ones(9)) == 0.0


def test_scout_writes_a_style_file_that_names_a_team(tmp_path):
    lg = tmp_path / "logs"
    r = feaso("match", "--home", "base", "--opponent", "swarm", "--matches", "6", "--seconds", "70", "--logs", str(lg))
    assert r.returncode == 0, r.stderr
    out = tmp_path / "scouted"
    vs_rg = tmp_path / "vs-rg"  # the same team against another defence
    r = feaso("match", "--home", "robust-general", "--opponent", "swarm", "--matches", "4", "--seconds", "70", "--logs", str(vs_rg))
    assert r.returncode == 0, r.stderr
    r = feaso("scout", str(lg), str(DATA), "--side", "right", "--out", str(out), "--table", "16", "--table-matches", "1",
              "--iterations", "2", "--design", "6", "--matches", "2", "--seconds", "60", "--check-matches", "6", "--starts", "2",
              "--also", f"robust-general={vs_rg}")
    assert r.returncode == 0, r.stderr
    assert "sparkmonitor.log.gz: the right side has 0 players" in r.stderr and "demo.log.gz: too short" in r.stderr
    style = json.loads((out / "opponent.json").read_text())
    assert style["team"] == "styles" and set(style) == {"team", *SPACE.names}
    report = json.loads((out / "scout.json").read_text())
    assert len(report["logs"]) == 10 and {s["log"] for s in report["skipped"]} >= {str(DATA / "demo.log.gz")}
    fit = report["fit"]
    assert fit["settings"]["starts"] == 2 and len(fit["starts"]) == 2 and fit["start"] == fit["starts"][fit["search"]]
    # every measure against KKBase, then each against robust-general as a measure of its own
    assert [m["measure"] for m in report["check"]["measures"]] == [*play_style.MEASURES, *(f"{m}@robust-general" for m in play_style.MEASURES)]
    assert [(d["defence"], d["logs"]) for d in report["check"]["defences"]] == [("KKBase", 6), ("robust-general", 4)]
    assert fit["settings"]["homes"][0] == "base" and fit["settings"]["homes"][1].endswith("robust-general.json")
    md = (out / "scout.md").read_text()
    assert "Against KKBase (6 logs), robust-general (4 logs)" in md and "| goals@robust-general |" in md
    assert "Not identified by these logs" in md and (out / "scout.png").stat().st_size > 1000
    r = feaso("match", "--opponent", str(out / "opponent.json"), "--matches", "2", "--seconds", "20")
    assert r.returncode == 0, r.stderr  # the style plays wherever a team is named


def test_no_usable_log_is_one_line_and_exit_2(tmp_path):
    r = feaso("scout", str(DATA), "--side", "right", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and not (tmp_path / "x").exists()
    errors = [line for line in r.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "no usable log of side 'right'" in errors[0], r.stderr
    assert "Traceback" not in r.stderr and "goalieTeam_0.rcg.gz: the right side has 1 player" in r.stderr
    r = feaso("scout", str(DATA / "sparkmonitor.log.gz"), "--side", "Nobody", "--out", str(tmp_path / "y"))
    assert r.returncode == 2 and "team 'Nobody' does not play in it" in r.stderr
    for also, message in (("robust-general", "expected DEFENCE=LOG, got 'robust-general'"), ("nowhere.json=x", "nowhere.json")):
        r = feaso("scout", str(DATA), "--side", "right", "--out", str(tmp_path / "z"), "--also", also)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr



def test_the_end_to_end_study_goes_on_where_it_stopped(tmp_path):
    """perf/scout_end_to_end.py at a tiny size: logs, a scout, a counter and the comparison; run
    again, it plays nothing and reports the same."""
    tiny = ["--teams", "direct", "--out", str(tmp_path / "e2e"), "--logs", "3", "--log-seconds", "70", "--matches", "6",
            "--seconds", "20", "--also-defence", "robust-general"]
    for s in ("ea.generations=1", "ea.population=4", "ea.parents=2", "ea.random_injections=1", "evaluation.replicas=1",
              "evaluation.styles=1", "evaluation.match_seconds=20", "race.candidates=2", "race.matches=2", "race.confirm_matches=4"):
        tiny += ["--set", s]
    tiny += ["--scout", "--table", "16", "--table-matches", "1", "--iterations", "2", "--design", "8", "--matches", "2",
             "--check-matches", "4"]
    script = [sys.executable, str(Path(__file__).parent.parent / "perf" / "scout_end_to_end.py"), *tiny]
    first = subprocess.run(script, capture_output=True, text=True, env=ENV, timeout=900)
    assert first.returncode == 0, first.stderr
    report = json.loads(first.stdout)
    (row,) = report["rows"]
    assert row["team"] == "direct" and row["matches"] == 6 and len(row["tests"]) == 6  # 3 measures x (KKBase, robust-general)
    assert all(0 <= t["p"] <= t["holm_p"] <= 1 for t in row["tests"])
    # the model is fitted to the team's logs against KKBase and against robust-general
    assert len(list((tmp_path / "e2e" / "direct" / "logs-robust-general").glob("*.log.gz"))) == 3
    assert [d["logs"] for d in row["model"]["defences"]] == [3, 3]
    assert (tmp_path / "e2e" / "report.md").read_text().count("| direct |") == 6
    race = json.loads((tmp_path / "e2e" / "direct" / "counter" / "race.json").read_text())
    assert row["pick"] == race["winner"]["name"] and f"| direct | {row['pick']} |" in (tmp_path / "e2e" / "report.md").read_text()
    again = subprocess.run(script, capture_output=True, text=True, env=ENV, timeout=900)
    assert again.returncode == 0 and "+ feaso" not in again.stderr, again.stderr  # every step was there
    assert json.loads(again.stdout)["rows"] == report["rows"]
    # a counter run that stopped before its race has a best.json (the best so far): it is resumed
    (tmp_path / "e2e" / "direct" / "counter" / "race.json").unlink()
    shutil.rmtree(tmp_path / "e2e" / "direct" / "counter" / "plots")
    again = subprocess.run(script, capture_output=True, text=True, env=ENV, timeout=900)
    assert again.returncode == 0 and "+ feaso evolve --resume" in again.stderr, again.stderr
    assert json.loads(again.stdout)["rows"] == report["rows"]
