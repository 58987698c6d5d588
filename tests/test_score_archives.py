"""`feaso score` on many matches at once: a .bz2 log, .tar.bz2 and .zip archives, a directory and
several paths, each match scored exactly as its plain file is, with the mean and its 95 %
confidence interval over the matches; a corrupt archive is one line and exit code 2."""

import bz2
import gzip
import io
import json
import tarfile
import zipfile
from pathlib import Path

import numpy as np
import pytest

from feaso_jax.cli import main
from feaso_jax.studies.significance import mean_ci

DATA = Path(__file__).parent / "data"
RCG, DEMO, SCORPIUS = "20210401162330-teamA_4-vs-goalieTeam_0.rcg", "demo.log", "sparkmonitor.log"
KEYS = ("goals_for", "goals_against", "fitness")


def raw(name: str) -> bytes:
    return gzip.decompress((DATA / f"{name}.gz").read_bytes())


def score(capsys, *args):
    code = main(["score", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def scored(capsys, *args):
    """(the JSON report, stderr without the warning every copy of the demo log gets: its ball
    is never in play)."""
    code, out, err = score(capsys, *args, "--json")
    assert code == 0, err
    return json.loads(out), "".join(line for line in err.splitlines(keepends=True) if "demo.log" not in line or "never in play" not in line)


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """The three sample logs as plain files."""
    root = tmp_path_factory.mktemp("plain")
    for name in (RCG, DEMO, SCORPIUS):
        (root / name).write_bytes(raw(name))
    return root


def reference(capsys, plain, name, home="left"):
    out, _ = scored(capsys, plain / name, "--side", home)
    return out


def check(capsys, plain, result, expected, home="left"):
    """Each match of ``result`` is its plain file's report (all but the name), in order, and the
    summary is the mean and t interval over them."""
    names = [name for name, _ in expected]
    assert [m["file"] for m in result["matches"]] == names
    for m, (_, log) in zip(result["matches"], expected):
        assert {k: v for k, v in m.items() if k != "file"} == {k: v for k, v in reference(capsys, plain, log, home).items() if k != "file"}
    s = result["summary"]
    assert s["matches"] == len(names) and s["home_side"] == home and s["confidence"] == 0.95
    for k in KEYS:
        values = [m[k] for m in result["matches"]]
        assert s[k]["mean"] == pytest.approx(np.mean(values)) and s[k]["n"] == len(values)
        ci = mean_ci(values)
        if np.isfinite(ci["low"]):
            assert (s[k]["low"], s[k]["high"]) == pytest.approx((ci["low"], ci["high"]))
            assert s[k]["low"] <= s[k]["mean"] <= s[k]["high"]
        else:
            assert s[k]["low"] is None and s[k]["high"] is None  # nan is null in JSON


def test_a_bz2_log_scores_like_the_plain_file(capsys, plain, tmp_path):
    path = tmp_path / f"{RCG}.bz2"
    path.write_bytes(bz2.compress(raw(RCG)))
    out, _ = scored(capsys, path)
    assert out == {**reference(capsys, plain, RCG), "file": str(path)}  # one log: the report of one log, as before
    code, text, _ = score(capsys, path)
    assert code == 0 and text.startswith(f"{path} (rcg, 2038 frames): teamA (home, left) 4 : 0 goalieTeam\n")


def _tar_member(tar, name, data):
    info = tarfile.TarInfo(name)
    info.size = len(data)
    tar.addfile(info, io.BytesIO(data))


def test_a_tar_bz2_with_two_logs_and_a_readme(capsys, plain, tmp_path):
    path = tmp_path / "round1.tar.bz2"
    with tarfile.open(path, "w:bz2") as tar:
        _tar_member(tar, f"round1/{RCG}.gz", gzip.compress(raw(RCG)))
        _tar_member(tar, "round1/README.txt", b"the first round\n")
        _tar_member(tar, f"round1/{SCORPIUS}", raw(SCORPIUS))
    for home in ("left", "right"):
        result, err = scored(capsys, path, "--side", home)
        check(capsys, plain, result, [(f"{path}:round1/{RCG}.gz", RCG), (f"{path}:round1/{SCORPIUS}", SCORPIUS)], home)
        assert err.strip() == f"feaso score: warning: {path}:round1/README.txt: skipped, not a .log or .rcg log (plain, .gz or .bz2)"
    assert result["summary"]["goals_against"]["mean"] == 2.0  # the goalie's side lets in four in one of two
    code, text, _ = score(capsys, path)  # one line a match, then the summary
    lines = text.splitlines()
    assert code == 0 and len(lines) == 6
    assert lines[0] == f"{path}:round1/{RCG}.gz: teamA 4 : 0 goalieTeam, goals against 0, fitness 4.907"
    assert lines[2] == "2 matches, home left: mean per match [95 % confidence interval]"
    assert lines[3].split()[:3] == ["goals", "for", "2.000"]


def test_a_zip_with_two_logs(capsys, plain, tmp_path):
    path = tmp_path / "logs.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(DEMO, raw(DEMO))
        z.writestr(f"{RCG}.gz", gzip.compress(raw(RCG)))
    result, err = scored(capsys, path)
    check(capsys, plain, result, [(f"{path}:{DEMO}", DEMO), (f"{path}:{RCG}.gz", RCG)])
    assert result["summary"]["goals_for"]["mean"] == 2.0 and err == ""


def test_a_directory_of_logs_recursively_sorted(capsys, plain, tmp_path):
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / f"{DEMO}.bz2").write_bytes(bz2.compress(raw(DEMO)))
    (tmp_path / f"a-{RCG}").write_bytes(raw(RCG))
    (tmp_path / "c.rcg.gz").write_bytes(gzip.compress(raw(RCG)))
    (tmp_path / "notes.txt").write_text("not a log\n")
    result, err = scored(capsys, tmp_path)
    check(capsys, plain, result, [(str(tmp_path / f"a-{RCG}"), RCG), (str(tmp_path / "b" / f"{DEMO}.bz2"), DEMO), (str(tmp_path / "c.rcg.gz"), RCG)])
    assert result["summary"]["goals_for"]["mean"] == pytest.approx(8 / 3)
    assert "notes.txt: skipped" in err and len(err.strip().splitlines()) == 1


def test_several_paths_at_once(capsys, plain, tmp_path):
    archive = tmp_path / "two.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr(f"x/{SCORPIUS}", raw(SCORPIUS))
        z.writestr(f"../{RCG}", raw(RCG))  # a name that climbs out is not read
    result, err = scored(capsys, plain / RCG, archive, plain / DEMO)
    check(capsys, plain, result, [(str(plain / RCG), RCG), (f"{archive}:x/{SCORPIUS}", SCORPIUS), (str(plain / DEMO), DEMO)])
    assert "an absolute or '..' member name" in err


def test_a_bad_log_inside_an_archive_is_skipped_but_named_alone_is_an_error(capsys, plain, tmp_path):
    archive = tmp_path / "mixed.tar"
    with tarfile.open(archive, "w") as tar:
        _tar_member(tar, "bad.log", b"((time 0))(RDS 0 1)((nd))\n")
        _tar_member(tar, DEMO, raw(DEMO))
    result, err = scored(capsys, archive)
    check(capsys, plain, result, [(f"{archive}:{DEMO}", DEMO)])
    assert "bad.log: line 1: a delta (RDS) before any full scene (RSG); skipped" in err
    (tmp_path / "bad.log").write_bytes(b"((time 0))(RDS 0 1)((nd))\n")
    code, _, err = score(capsys, tmp_path / "bad.log", plain / DEMO)
    assert code == 2 and err.strip().splitlines() == [f"feaso score: error: {tmp_path / 'bad.log'}: line 1: a delta (RDS) before any full scene (RSG)"]


@pytest.mark.parametrize("name,cut", [("matches.tar.bz2", 200), ("matches.zip", None)])
def test_a_corrupt_archive_is_one_line_and_exit_2(capsys, tmp_path, name, cut):
    path = tmp_path / name
    if cut:
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w:bz2") as tar:
            _tar_member(tar, DEMO, raw(DEMO))
        path.write_bytes(buf.getvalue()[:cut])
    else:
        path.write_bytes(b"PK\x03\x04" + bytes(range(256)))
    code, out, err = score(capsys, path)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert lines[0].startswith(f"feaso score: error: {path}: not a readable {'tar' if cut else 'zip'} archive (")


def test_a_log_without_play_is_scored_with_a_warning(capsys, tmp_path, plain):
    """A log whose ball is never in play (before the kick-off only) scores fitness 1.000 from
    nothing counted: the number is reported, and a warning says it means nothing; a log with play
    beside it gets none."""
    before = tmp_path / "before-kickoff.log"
    before.write_bytes(b"".join(raw(DEMO).splitlines(keepends=True)[:4]))
    data, err = scored(capsys, before, plain / SCORPIUS)
    rows = {Path(m["file"]).name: m for m in data["matches"]}
    assert rows["before-kickoff.log"]["counted_seconds"] == 0 and rows[SCORPIUS]["counted_seconds"] > 0
    assert f"{before}: the ball is never in play (play modes BeforeKickOff); its statistics count nothing" in err
    assert SCORPIUS + ":" not in err
