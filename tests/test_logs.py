"""Real SimSpark and rcssserver 2D logs read and scored, a built-in match written as a SimSpark
log and scored back, and bad files refused with one line (and never a crash, under fuzzing)."""

import gzip
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ENV
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from feaso_jax import logs
from feaso_jax.engine import rollout
from feaso_jax.engine.stats import summaries
from feaso_jax.logs import LogFormatError, score, simspark_writer
from feaso_jax.teams import get_team, home_side

DATA = Path(__file__).parent / "data"
DEMO, SCORPIUS, RCG = DATA / "demo.log.gz", DATA / "sparkmonitor.log.gz", DATA / "20210401162330-teamA_4-vs-goalieTeam_0.rcg.gz"


def feaso(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=ENV, timeout=600)


def scored(path, home="left"):
    r = feaso("score", str(path), "--home", home, "--json")  # the old spelling of --side, still accepted
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize(
    "path,sha",
    [
        (DEMO, "c3cb3fbb41c27983f7d8cc44b2ce77d32142ae9b1a05a29e97c64cd6e25c622c"),
        (SCORPIUS, "7dfcec37e08381dab00a1e0b1da6a55860abdbb2197c8f1e6b7902f3d096a792"),
        (RCG, "b8d757fb2c08ce53895d546ca51eb4af78bbf40d368da377bc8c6209e7992ea1"),
    ],
)
def test_the_samples_are_the_real_logs(path, sha):
    assert hashlib.sha256(gzip.decompress(path.read_bytes())).hexdigest() == sha


def test_roboviz_demo_log():
    out = scored(DEMO)
    assert out["format"] == "simspark" and out["frames"] == 27
    assert out["teams"] == {"home": "magmaOffenburg", "opponent": "magmaOpponent"}
    assert out["players"] == {"home": 11, "opponent": 11}
    assert out["play_modes"] == ["BeforeKickOff"] and out["score"] == {"home": 0, "opponent": 0}
    assert out["counted_seconds"] == 0  # the ball never came into play


def test_old_scorpius_log_with_late_agents_and_repeated_full_scenes():
    info, frames = logs.read(SCORPIUS)
    frames = list(frames)
    assert info.frames == 158 and info.field_length == 12.0
    assert info.teams == ["Scorpius", None] and info.players == [{9, 10}, set()]
    assert info.play_modes == ["BeforeKickOff", "PlayOn"]
    assert frames[-1].time == pytest.approx(26.32, abs=0.01)
    assert frames[-1].left[0, 0] == pytest.approx(-2.27, abs=0.01) and frames[-1].left[1, 0] == pytest.approx(-0.58, abs=0.01)
    first_two = next(f for f in frames if len(f.left) == 2)
    assert first_two.left[:, 0] == pytest.approx([-0.80, -0.80], abs=0.01)  # both start at x = -0.8
    assert scored(SCORPIUS)["seconds_per_frame"] == pytest.approx(0.2)


def test_rcg_log_with_four_goals():
    out = scored(RCG)
    assert out["format"] == "rcg" and out["frames"] == 2038
    assert out["teams"] == {"home": "teamA", "opponent": "goalieTeam"} and out["players"] == {"home": 1, "opponent": 1}
    assert out["score"] == {"home": 4, "opponent": 0} and out["goals_for"] == 4
    assert out["play_modes"].count("goal_l") == 4 and out["play_modes"][0] == "kick_off_l"
    right = scored(RCG, "right")  # the goalie's side: four goals against, the first at cycle 436
    assert right["teams"]["home"] == "goalieTeam" and right["goals_against"] == 4
    assert right["first_goal_against_s"] == pytest.approx(43.6)
    assert right["fitness_terms"]["goal_scored"] == -4
    # possession by hand: the nearest connected player to the ball, over frames in play
    info, frames = logs.read(RCG)
    near = [np.min(np.linalg.norm(f.left - f.ball, axis=1), initial=1e6) <= np.min(np.linalg.norm(f.right - f.ball, axis=1), initial=1e6)
            for f in frames if not f.stopped]
    assert out["possession_home"] == pytest.approx(np.mean(near), abs=1e-6)
    assert out["counted_seconds"] == pytest.approx(0.1 * len(near))


@pytest.fixture(scope="module")
def engine_match(engine, tmp_path_factory):
    """A real 60 s match, statue (home) against direct, recorded and written as a SimSpark log."""
    keys = rollout.match_keys(4, jnp.arange(1))
    home, hp = home_side("statue", keys)
    stats, frames = jax.device_get(rollout.play_matches(engine, home, get_team("direct"), hp, (), keys, 60.0, record=True))
    path = tmp_path_factory.mktemp("log") / "match.log.gz"
    simspark_writer.write(path, jax.tree.map(lambda a: a[0], frames), ("statue", "direct"))
    return stats, path


def test_round_trip_engine_match_scores_the_same(engine, engine_match):
    stats, path = engine_match
    engine_row = summaries(stats, engine.decision_dt)[0]
    assert engine_row["goals_against"] >= 1  # the round trip covers goals and the first-goal time
    out = scored(path)
    for key in score.LOG_FIELDS:
        assert out[key] == pytest.approx(engine_row[key], abs=1e-6), key
    assert out["players"] == {"home": 11, "opponent": 11} and out["teams"] == {"home": "statue", "opponent": "direct"}
    assert "Goal_Right" in out["play_modes"] and out["seconds_per_frame"] == pytest.approx(engine.decision_dt)


def test_replay_writes_a_log_and_a_gif_of_the_same_match(engine, engine_match, tmp_path):
    """`feaso replay` of the fixture's match (statue vs direct, seed 4, 60 s): its log scores
    like the engine, and its GIF is written."""
    stats, _ = engine_match
    engine_row = summaries(stats, engine.decision_dt)[0]
    args = ["replay", "--home", "statue", "--opponent", "direct", "--seconds", "60", "--seed", "4"]
    r = feaso(*args, "--out", str(tmp_path / "m.log"))
    assert r.returncode == 0, r.stderr
    out = scored(tmp_path / "m.log")
    assert out["frames"] == 600 and out["goals_against"] == engine_row["goals_against"]
    assert out["possession_home"] == pytest.approx(engine_row["possession_home"], abs=1e-6)
    r = feaso(*args, "--out", str(tmp_path / "m.gif"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "m.gif").read_bytes()[:6] == b"GIF89a"
    r = feaso("replay", "--out", str(tmp_path / "m.mp4"))
    assert r.returncode == 2 and "expected a .log, .log.gz or .gif" in r.stderr


def _cut_in_line_2(text: bytes) -> bytes:
    return text[: text.index(b"\n") + 500]


def _bad(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda t: _bad(t, "cut.log", _cut_in_line_2(gzip.decompress(DEMO.read_bytes()))), "line 2: 4 unclosed"),
        (lambda t: _bad(t, "cut.rcg", b"ULG5\n(playmode 1 kick_off_l)\n(show 5 ((b) 0 0 0 0) ((l 1) 0 0x1 1 2 0 0 0 0\n"), "line 3: "),
        (lambda t: _bad(t, "old.rcg", b"ULG3\n"), "rcg version 3 is not supported"),
        (lambda t: _bad(t, "x.png", b"\x89PNG\r\n\x1a\n\0\0\0IHDR"), "line 1: neither"),
        (lambda t: _bad(t, "half.gz", DEMO.read_bytes()[:5000]), "cannot read"),
        (lambda t: _bad(t, "delta.log", b"((time 0))(RDS 0 1)((nd))\n"), "line 1: a delta (RDS) before any full scene"),
        (lambda t: t / "missing.log", "no such file"),
    ],
)
def test_bad_files_give_one_line_with_the_line_number(tmp_path, make, message):
    r = feaso("score", str(make(tmp_path)))
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


SEEDS = [gzip.decompress(p.read_bytes()).decode().splitlines(keepends=True)[:3] for p in (SCORPIUS, RCG)]


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.integers(0, 1), cut=st.integers(0, 2000), junk=st.binary(max_size=40), pos=st.integers(0, 100_000))
def test_fuzzed_logs_never_crash_the_readers(tmp_path_factory, which, cut, junk, pos):
    """Any mangling of a real log's opening lines (cut, bytes spliced in) is read or refused
    with a LogFormatError, never another exception."""
    text = "".join(SEEDS[which]).encode()
    pos = pos % (len(text) + 1)
    data = text[:pos] + junk + text[pos + cut:]
    path = tmp_path_factory.mktemp("fuzz") / "f.log"
    path.write_bytes(data)
    try:
        info, frames = logs.read(path)
        stats, dt = score.score_frames(frames, info, "left", path)
        assert np.isfinite(dt)
    except LogFormatError as e:
        assert str(path) in str(e) and "\n" not in str(e)


def test_feaso_match_writes_every_match_as_a_log_that_score_and_replay_agree_with(tmp_path):
    """``feaso match --logs DIR``: one gzip monitor log per match, whose goals ``feaso score``
    reads back as the match reported them, and match i's log is the one ``feaso replay --match
    i`` writes alone (the same match, frame by frame). A team name with a space or parentheses
    stays one atom of the log."""
    logs_dir = tmp_path / "logs"
    r = feaso("match", "--opponent", "examples/heldout_teams.py:COUNTER", "--matches", "6", "--seconds", "120", "--seed", "2",
              "--logs", str(logs_dir), "--json")
    assert r.returncode == 0, r.stderr
    per_match = json.loads(r.stdout)["per_match"]
    files = sorted(logs_dir.iterdir())
    assert [f.name for f in files] == [f"match-{i:03d}.log.gz" for i in range(6)]
    s = feaso("score", str(logs_dir), "--json")
    assert s.returncode == 0, s.stderr
    got = [(m["goals_for"], m["goals_against"]) for m in json.loads(s.stdout)["matches"]]
    assert got == [(m["goals_for"], m["goals_against"]) for m in per_match] and sum(g[1] for g in got) > 0
    alone = tmp_path / "alone.log.gz"
    r = feaso("replay", "--opponent", "examples/heldout_teams.py:COUNTER", "--seconds", "120", "--seed", "2", "--match", "3",
              "--out", str(alone))
    assert r.returncode == 0, r.stderr
    assert gzip.decompress(alone.read_bytes()) == gzip.decompress(files[3].read_bytes())
    assert simspark_writer.team_atom('my "team" (B)') == "my__team___B_"
    again = feaso("match", "--matches", "1", "--seconds", "5", "--logs", str(logs_dir))
    assert again.returncode == 2 and "--logs" in again.stderr and "not empty" in again.stderr
