"""Issue 18 as a hostile or careless user would find it: no batch size hangs, a run directory
that cannot be corrupted, every output path checked before any work, one line for bad input,
Ctrl-C and a closed pipe ending quietly. Real processes, real files."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ENV

from feaso_jax import config, files
from feaso_jax.evaluation import batching
from feaso_jax.studies import checkpoints, run_dir


def feaso(*args, env=None, timeout=900):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=env or ENV, timeout=timeout)


def one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def test_cpu_calls_are_bounded():
    import jax

    assert batching.call_size(0, 4096, jax.devices()[:1]) == batching.CPU_CALL_LIMIT
    assert batching.call_size(0, 3088, jax.devices()[:1]) == 772  # 4 equal calls (784 with the LANES padding)
    assert batching.call_size(100, 5000, jax.devices()[:1]) == 100
    assert batching.call_size(0, 10, jax.devices()[:1]) == 10


def test_4096_matches_in_one_command():
    """The batch that wedged XLA's CPU pool (3 088 matches in one call) now plays in bounded calls."""
    r = feaso("match", "--home", "base", "--opponent", "direct", "--matches", "4096", "--seconds", "1", timeout=600)
    assert r.returncode == 0, r.stderr
    assert "4096 matches of 1 s" in r.stdout


def test_one_writer_per_run_directory_and_ctrl_c_is_resumable(tiny, tmp_path):
    """Two `feaso evolve --out D` at once: one runs, the other is refused before writing; a
    --resume of the live run is refused; Ctrl-C ends it with one line naming --resume; --resume
    then finishes it."""
    out = tmp_path / "run"
    # 600 s matches: the run lasts long enough (a few seconds a generation on the 2-core CPU) for
    # the live --resume and the Ctrl-C to find it running
    args = [sys.executable, "-m", "feaso_jax", "evolve", "--config", str(tiny), "--set", "evaluation.match_seconds=600.0", "--out", str(out)]
    procs = [subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    deadline = time.time() + 300
    while all(p.poll() is None for p in procs) and time.time() < deadline:
        time.sleep(0.1)
    loser = next(p for p in procs if p.poll() is not None)
    a = next(p for p in procs if p is not loser)  # the one that got the directory
    _, b_err = loser.communicate(timeout=60)
    assert loser.returncode == 2, b_err
    assert any(s in one_line(b_err) for s in ("is in use by another feaso process", "already holds this run")), b_err
    assert a.poll() is None
    live = feaso("evolve", "--resume", str(out))
    assert live.returncode == 2 and "is in use by another feaso process" in one_line(live.stderr)
    while not checkpoints.checkpoint_steps(out) and time.time() < deadline:
        time.sleep(0.2)
    a.send_signal(signal.SIGINT)
    _, a_err = a.communicate(timeout=300)
    assert a.returncode == 130, a_err
    assert "Traceback" not in a_err and a_err.strip().splitlines()[-1] == f"feaso evolve: interrupted; continue with feaso evolve --resume {out}"
    done = feaso("evolve", "--resume", str(out))
    assert done.returncode == 0, done.stderr
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 4
    metrics = [json.loads(l) for l in (out / "metrics.jsonl").read_text().splitlines()]
    assert [m["generation"] for m in metrics] == [0, 1, 2, 3]  # generations replayed after Ctrl-C are not doubled
    assert "gen   3/3" in done.stderr  # a plain progress line although stderr is no terminal
    lines = done.stderr.splitlines()  # and the header before the first generation's line, in a log too
    said = [i for i, line in enumerate(lines) if line.endswith(f"run dir {out}") or line.startswith("resumed at generation")]
    assert len(said) == 2 and said[1] < next(i for i, line in enumerate(lines) if line.startswith("gen ")), done.stderr


def test_a_search_killed_in_its_second_race_resumes_to_the_same_answer(tmp_path):
    """``feaso search`` killed (SIGKILL) in the second opponent's race, then ``--resume``: the
    first race is not played again, the second goes on from its last finished round, and the
    answer is an uninterrupted search's; a fresh search into the directory is refused."""
    args = ["search", "--points", "3", "--matches", "2", "--eta", "2", "--confirm", "4", "--seconds", "10",
            "--opponents", "direct,wings"]
    whole = feaso(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    cut = tmp_path / "cut"
    p = subprocess.Popen([sys.executable, "-m", "feaso_jax", *args, "--out", str(cut)], env=ENV,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if "wings: round 1" in line:
            p.kill()
            break
    assert p.wait(timeout=300) == -9 and not (cut / "search.json").exists()
    again = feaso(*args, "--out", str(cut))
    assert again.returncode == 2 and f"continue it with --resume {cut}" in again.stderr
    resumed = feaso("search", "--resume", str(cut))
    assert resumed.returncode == 0, resumed.stderr
    assert "direct:" not in resumed.stderr and "wings: round 0" not in resumed.stderr and "wings: round 1" in resumed.stderr
    a, b = (json.loads((d / "search.json").read_text()) for d in (tmp_path / "whole", cut))
    assert a["races"] == b["races"] and (cut / "search.md").read_text() == (tmp_path / "whole" / "search.md").read_text()
    assert (cut / "search.png").read_bytes()[:4] == b"\x89PNG" and "](search.png)" in (cut / "search.md").read_text()


def test_a_benchmark_killed_after_its_first_opponent_goes_on_from_there(tmp_path):
    """``feaso benchmark`` killed (SIGKILL) once its first opponent is played, then the same
    command again: that opponent is taken from the partial directory, not played, and the
    benchmark is an uninterrupted one's; the partial directory is gone at the end."""
    args = ["benchmark", "--strategy", "docs/results/robust-cpu/best.json", "--matches", "2", "--seconds", "5",
            "--opponents", "direct,wings", "--seed", "3"]
    whole = feaso(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    assert "12/12 matches" in whole.stderr  # a plain progress line although stderr is no terminal
    out, partial = tmp_path / "cut", tmp_path / ".cut.partial"
    p = subprocess.Popen([sys.executable, "-m", "feaso_jax", *args, "--out", str(out)], env=ENV,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while not (partial / "opponent-0.json").exists() and p.poll() is None:
        time.sleep(0.05)
    p.kill()
    p.wait(timeout=60)
    assert not out.exists() and (partial / "opponent-0.json").exists()
    again = feaso(*args, "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "direct: taken from the interrupted run of this benchmark" in again.stderr and "wings: taken" not in again.stderr
    assert not partial.exists()
    a, b = (json.loads((d / "benchmark.json").read_text()) for d in (tmp_path / "whole", out))
    assert a["tables"] == b["tables"]
    assert (out / "matches.csv").read_text() == (tmp_path / "whole" / "matches.csv").read_text()


def test_a_run_that_died_before_its_first_checkpoint_resumes_from_the_start(tiny, tmp_path, reference):
    out = tmp_path / "fresh"
    run_dir.create(out, config.load(tiny), 3).close()  # what a crash during generation 0 leaves
    # ... with the lines of an attempt whose checkpoints were all lost, one of them not UTF-8
    (out / "metrics.jsonl").write_bytes(b'{"generation": 0, "bsf": 9.0}\n{"generation": 1, "bsf": 9.0}\n\xff\xfe\n')
    r = feaso("evolve", "--resume", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "history.csv").read_text() == (reference[0] / "history.csv").read_text()  # seed 3, as the reference
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["generation"] for r in rows] == [0, 1, 2, 3] and 9.0 not in [r["bsf"] for r in rows]  # no line of the lost attempt
    for name in ("history.csv", "best.json", "run.json"):  # readable as open() would make them, not mkstemp's 0600
        assert (out / name).stat().st_mode & 0o777 == files.FILE_MODE, name


def _digests(path: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((path / "checkpoints").glob("*.sha256"))}


def test_edited_run_files_are_refused_and_nothing_changes(reference, tmp_path):
    src, _ = reference
    cases = {
        "generations": (("run.json", "config.toml"), lambda t: t.replace("generations = 3", "generations = 5"), "written by another run"),
        "seed": ("run.json", lambda t: t.replace('"seed": 3', '"seed": 4'), "checkpoint 3 was written by another run"),
        "mutation rate": (("run.json", "config.toml"), lambda t: t.replace("mutation_rate = 0.3", "mutation_rate = 0.6"),
                          "resuming would mix two runs' histories"),
        "config.toml": ("config.toml", lambda t: t.replace("replicas = 2", "replicas = 9"), "config.toml differs from the config the run began with"),
        "garbage": ("run.json", lambda t: "{not json", "run.json is unreadable"),
        "not utf-8": ("run.json", None, "run.json is unreadable"),
    }
    for name, (file, edit, message) in cases.items():
        d = tmp_path / name.replace(" ", "_").replace(".", "_")
        shutil.copytree(src, d)
        for f in (file,) if isinstance(file, str) else file:
            if edit is None:
                (d / f).write_bytes(b"\xff\xfe\x00garbage")
            else:
                (d / f).write_text(edit((d / f).read_text()))
        before = _digests(d), sorted(p.name for p in (d / "checkpoints").iterdir())
        r = feaso("evolve", "--resume", str(d))
        assert r.returncode == 2, (name, r.stderr)
        assert message in one_line(r.stderr), (name, r.stderr)
        assert (_digests(d), sorted(p.name for p in (d / "checkpoints").iterdir())) == before, name


@pytest.mark.parametrize("cmd", [
    ["benchmark", "--strategy", "docs/results/robust-cpu/best.json", "--matches", "2", "--seconds", "5", "--out", "/proc/feaso-x"],
    ["search", "--points", "2", "--matches", "2", "--confirm", "2", "--seconds", "5", "--out", "/proc/feaso-x"],
    ["evolve", "--out", "/proc/feaso-x"],
    ["sweep", "--config", "experiments/sweep_quick.toml", "--out", "/proc/feaso-x"],
    ["replay", "--seconds", "5", "--out", "/proc/feaso-x.gif"],
    ["formation", "--out", "/proc/feaso-x.png"],
    ["benchmark", "--strategy", "docs/results/robust-cpu/best.json", "--out", "pyproject.toml"],
    ["evolve", "--out", "pyproject.toml"],
])
def test_unwritable_outputs_are_refused_before_any_match(cmd):
    t0 = time.perf_counter()
    r = feaso(*cmd, timeout=120)
    assert r.returncode == 2, r.stderr
    line = one_line(r.stderr)
    assert line.startswith(f"feaso {cmd[0]}: error:") and ("cannot write" in line or "is not empty" in line or "is a file" in line or "File exists" in line), line
    assert time.perf_counter() - t0 < 60  # refused at once, not after playing


def test_a_closed_pipe_ends_quietly():
    r = subprocess.run(f"{sys.executable} -m feaso_jax match --home statue --opponent statue --matches 400 --seconds 1 --json | head -c 100",
                       shell=True, capture_output=True, text=True, env=ENV, timeout=300)
    assert len(r.stdout) == 100 and [line for line in r.stderr.splitlines() if "/400 matches" not in line] == [], r.stderr


def test_an_unusable_cache_directory_is_a_warning(tmp_path):
    r = feaso("opponents", env={**ENV, "FEASO_CACHE_DIR": "/proc/feaso-cache"})
    assert r.returncode == 0 and "direct" in r.stdout
    assert one_line(r.stderr).startswith("feaso opponents: warning: compile cache off: cannot use /proc/feaso-cache")


def test_special_files_and_bad_text_are_one_line(tmp_path):
    fifo = tmp_path / "cfg.fifo"
    os.mkfifo(fifo)
    dup = tmp_path / "dup.json"
    dup.write_text('{"lm_x": 9, "lm_x": 3, "rm_x": 9, "ld_x": 4, "rd_x": 4, "ld_dy": 3, "rd_dy": 3, "cd_ball": 3, "ls_ball": 3, "rs_ball": 3}')
    latin = tmp_path / "latin.toml"
    latin.write_bytes("[ea]\n# caf\xe9\ngenerations = 2\n".encode("latin-1"))
    latin_json = tmp_path / "latin.json"
    latin_json.write_bytes('{"lm_x": 9, "caf\xe9": 1}'.encode("latin-1"))
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000)
    deep_toml = tmp_path / "deep.toml"  # found by the 2000-case fuzz: a sweep file ended in a RecursionError
    deep_toml.write_text("a = " + "[" * 2000 + "]" * 2000 + "\n")
    damaged_sweep = tmp_path / "damaged-sweep"  # the fuzz's second find: sweep.json a list, an AttributeError
    damaged_sweep.mkdir()
    (damaged_sweep / "sweep.json").write_text("[]")
    cases = [
        (["sweep", "--resume", str(damaged_sweep)], "sweep.json: damaged"),
        (["sweep", "--config", str(deep_toml)], "nested too deeply"),
        (["evolve", "--config", str(deep_toml)], "nested too deeply"),
        (["evolve", "--config", str(fifo)], "not a regular file"),
        (["evolve", "--config", "/dev/zero"], "not a regular file"),
        (["evolve", "--config", str(latin)], "not UTF-8 text"),
        (["formation", "--home", str(dup)], "field 'lm_x': given twice"),
        (["formation", "--home", str(deep)], "nested too deeply"),
        (["formation", "--home", str(latin_json)], "not UTF-8 text"),
        (["match", "--seed", str(2**32)], "seed must be in [-2^31, 2^31)"),
        (["replay", "--match", "-1", "--out", "x.gif"], "match index must be in [0, 2^31)"),
        (["match", "--seconds", "1e12"], "up to 3600"),
        (["match", "--matches", str(10**12)], "up to 10000000"),
    ]
    for args, message in cases:
        r = feaso(*args, timeout=120)
        assert r.returncode == 2, (args, r.stderr)
        assert message in one_line(r.stderr), (args, r.stderr)


# --- generated bad input: exit 2, one line, nothing written -----------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

VALID = {"ea": {"generations": 2, "population": 4, "parents": 2, "random_injections": 1},
         "evaluation": {"opponents": ["direct"], "replicas": 1, "match_seconds": 5.0}}
FIELDS = {table: {f.name: f.type for f in __import__("dataclasses").fields(cls)} for table, cls in config.TABLES.items()}
WRONG = {"int": "'many'", "float": "'far'", "str": "3", "bool": "'yes'", "tuple[str, ...]": "7"}


def _toml(data: dict) -> str:
    def value(v):
        if isinstance(v, str) and v.startswith("RAW:"):
            return v[4:]
        return json.dumps(v)

    return "".join(f"[{t}]\n" + "".join(f"{k} = {value(v)}\n" for k, v in kv.items()) for t, kv in data.items())


@st.composite
def bad_configs(draw):
    """A valid tiny config with one change that must make it invalid; returns file bytes."""
    data = json.loads(json.dumps(VALID))
    kind = draw(st.sampled_from(["unknown key", "unknown table", "wrong type", "huge", "negative", "non-finite", "not utf-8", "truncated", "deep"]))
    table = draw(st.sampled_from(sorted(FIELDS)))
    fields = FIELDS[table]
    ints = [k for k, ty in fields.items() if ty == "int"]
    floats = [k for k, ty in fields.items() if ty == "float"]
    if kind == "unknown key":
        key = draw(st.from_regex(r"[a-z]{2,8}", fullmatch=True).filter(lambda k: k not in fields))
        data.setdefault(table, {})[key] = 1
    elif kind == "unknown table":
        data[draw(st.from_regex(r"[a-z]{2,8}", fullmatch=True).filter(lambda k: k not in FIELDS))] = {"x": 1}
    elif kind == "wrong type":
        key = draw(st.sampled_from(sorted(fields)))
        data.setdefault(table, {})[key] = "RAW:" + WRONG[fields[key]]
    elif kind == "huge" and ints:
        data.setdefault(table, {})[draw(st.sampled_from(ints))] = draw(st.integers(10**12, 2**62))
    elif kind == "negative" and ints:
        key = draw(st.sampled_from([k for k in ints if k != "seed"] or ints))
        if key == "seed":
            data.setdefault(table, {})[key] = -(2**40)
        else:
            data.setdefault(table, {})[key] = draw(st.integers(-(2**40), -1))
    elif kind == "non-finite" and floats:
        data.setdefault(table, {})[draw(st.sampled_from(floats))] = "RAW:" + draw(st.sampled_from(["nan", "inf", "-inf"]))
    elif kind == "not utf-8":
        return _toml(data).encode() + b"# \xff\xfe\n"
    elif kind == "truncated":
        text = _toml(data)
        return (text + "[ea").encode()
    elif kind == "deep":
        return ("x = " + "[" * 5000 + "]" * 5000 + "\n").encode()
    else:  # a table without ints or floats: an unknown key instead
        data.setdefault(table, {})["zz_unknown"] = 1
    return _toml(data).encode()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=bad_configs())
def test_generated_bad_configs_are_one_line_and_write_nothing(tmp_path, capsys, text):
    from feaso_jax.cli import main

    path = tmp_path / "bad.toml"
    path.write_bytes(text)
    out = tmp_path / "run-out"
    assert main(["evolve", "--config", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert one_line(err).startswith("feaso evolve: error: "), err
    assert not out.exists()


STRATEGY = {"lm_x": 9.0, "rm_x": 9.0, "ld_x": 4.0, "rd_x": 4.0, "ld_dy": 3.0, "rd_dy": 3.0, "cd_ball": 3.0, "ls_ball": 3.0, "rs_ball": 3.0}


@st.composite
def bad_strategies(draw):
    data = dict(STRATEGY)
    key = draw(st.sampled_from(sorted(STRATEGY)))
    kind = draw(st.sampled_from(["missing", "unknown", "out of bounds", "wrong type", "nan", "duplicate", "not an object", "not json"]))
    if kind == "missing":
        del data[key]
    elif kind == "unknown":
        data[key + "_x"] = 1.0
    elif kind == "out of bounds":
        data[key] = draw(st.one_of(st.floats(16.0, 1e300), st.floats(-1e300, 0.49)))
    elif kind == "wrong type":
        data[key] = draw(st.one_of(st.text(max_size=3), st.booleans(), st.lists(st.integers(), max_size=2), st.none()))
    elif kind == "nan":
        return json.dumps({**data, key: float(draw(st.sampled_from(["nan", "inf", "-inf"])))})
    elif kind == "duplicate":
        return json.dumps(data)[:-1] + f', "{key}": 3.0}}'
    elif kind == "not an object":
        return json.dumps(list(data.values()))
    else:
        return json.dumps(data)[: draw(st.integers(1, 20))]
    return json.dumps(data)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=bad_strategies())
def test_generated_bad_strategy_files_are_one_line_and_write_nothing(tmp_path, capsys, text):
    from feaso_jax.cli import main

    path = tmp_path / "bad.json"
    path.write_text(text)
    png = tmp_path / "f.png"
    with pytest.raises(SystemExit) as e:
        main(["formation", "--home", str(path), "--out", str(png)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert one_line(err).startswith("feaso formation: error: argument --home: "), err
    assert not png.exists()


@settings(max_examples=40, deadline=None)
@given(args=st.one_of(
    st.tuples(st.just("--seed"), st.one_of(st.integers(2**31, 2**70), st.integers(-(2**70), -(2**31) - 1)).map(str)),
    st.tuples(st.just("--matches"), st.one_of(st.integers(max_value=0), st.integers(10**7 + 1, 10**30)).map(str)),
    st.tuples(st.just("--seconds"), st.one_of(st.floats(max_value=0.0), st.floats(min_value=3600.5), st.just("nan"), st.just("inf")).map(str)),
    st.tuples(st.just("--opponent"), st.from_regex(r"[a-z]{1,6}", fullmatch=True).filter(lambda s: s not in ("direct", "swarm", "wings", "passing", "champion", "statue", "chaser"))),
))
def test_generated_bad_arguments_are_one_line(args):
    import contextlib
    import io

    from feaso_jax.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as e:
        main(["match", *args])
    assert e.value.code == 2
    assert one_line(err.getvalue()).startswith("feaso match: error: argument ")


# --- real logs: RoboViz blocks, headers alone, unbounded lines, special files, nan --------------

DATA = Path(__file__).parent / "data"


def _gz_lines(name, n):
    import gzip

    with gzip.open(DATA / name, "rt") as f:
        return [next(f) for _ in range(n)]


def test_roboviz_lines_with_several_draw_blocks_score_like_plain_ones(tmp_path):
    from feaso_jax import logs
    from feaso_jax.logs import score

    plain = _gz_lines("sparkmonitor.log.gz", 60)
    drawn = plain[:1] + [f"[draw {i}][(circle 1 2)] [x]{line}" for i, line in enumerate(plain[1:])]
    results = []
    for name, text in (("plain.log", plain), ("drawn.log", drawn)):
        (tmp_path / name).write_text("".join(text))
        info, frames = logs.read(tmp_path / name)
        stats, dt = score.score_frames(frames, info, "left", tmp_path / name)
        results.append(score.summary(stats, dt))
    assert results[0] == results[1] and results[0]["counted_seconds"] > 0


def test_bad_logs_are_one_line(tmp_path):
    header = tmp_path / "header.rcg"
    header.write_text("".join(l for l in _gz_lines("20210401162330-teamA_4-vs-goalieTeam_0.rcg.gz", 40) if not l.startswith("(show")))
    long_line = tmp_path / "long.log"
    long_line.write_text("((" * (9 << 20))
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)
    nan_score = tmp_path / "nan.log"
    lines = _gz_lines("sparkmonitor.log.gz", 3)
    nan_score.write_text(lines[0] + lines[1].replace("(score_left 0)", "(score_left nan)"))
    empty_dir = tmp_path / "no-logs"
    empty_dir.mkdir()
    cases = [(header, "no game frames"), (long_line, "a line longer than 16 MiB"), (fifo, "not a regular file"),
             (nan_score, "expected a score, got 'nan'"), (empty_dir, "no match logs")]
    for path, message in cases:
        r = feaso("score", str(path), timeout=120)
        assert r.returncode == 2, (path, r.stderr)
        assert message in one_line(r.stderr), (path, r.stderr)


@pytest.mark.parametrize("case", ["long_int_config", "long_int_set", "float32_overflow", "long_int_strategy", "seed_alias"])
def test_numbers_are_bounded_where_they_are_read(tmp_path, case):
    """Integers of thousands of digits (Python will not even print them), floats beyond float32
    and a seed that a 32-bit key would alias to seed 0 are one line and exit 2 where they are
    read: a config, --set, a strategy file, a sweep file."""
    long = "9" * 5000
    if case == "long_int_config":
        cfg = tmp_path / "c.toml"
        cfg.write_text(f"[ea]\ngenerations = 1\npopulation = {long}\n[evaluation]\nopponents = [\"direct\"]\n")
        r = feaso("evolve", "--config", str(cfg), "--out", str(tmp_path / "o"))
        want = "number too long"
    elif case == "long_int_set":
        r = feaso("evolve", "--config", "quick", "--set", f"ea.population={long}", "--out", str(tmp_path / "o"))
        want = "number too long"
    elif case == "float32_overflow":
        r = feaso("evolve", "--config", "quick", "--set", "ea.sigma=1e308", "--out", str(tmp_path / "o"))
        want = "more than float32 holds"
    elif case == "long_int_strategy":
        s = tmp_path / "s.json"
        s.write_text('{"lm_x": ' + long + "}")
        r = feaso("match", "--home", str(s), "--matches", "1", "--seconds", "1")
        want = "number too long"
    else:
        sw = tmp_path / "sw.toml"
        sw.write_text((Path("experiments") / "sweep_quick.toml").read_text() + "\n")
        r = feaso("sweep", "--config", str(sw), "--set", "sweep.reevaluate_seed=4294967296", "--out", str(tmp_path / "o"))
        want = "reevaluate_seed"
    assert r.returncode == 2, r.stderr
    line = one_line(r.stderr)
    assert want in line and "Traceback" not in r.stderr and "_home_spec" not in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("cmd,name", [
    (["formation"], "f.png"),
    (["replay", "--seconds", "20"], "m.log"),
])
def test_a_write_the_system_refuses_leaves_the_old_file(tmp_path, cmd, name):
    """Under a file size limit a figure or a log cannot be written whole: the old one stays as it
    was, no temporary file is left, and the error is one line with exit code 1. The limited run
    keeps JAX's persistent compile cache off: a compile slow enough to be cached (under load)
    would try to write an entry, fail under the limit too, and add a warning of JAX's."""
    out = tmp_path / name
    first = feaso(*cmd, "--out", str(out))
    assert first.returncode == 0, first.stderr
    before = out.read_bytes()
    assert len(before) > 12 * 1024
    env = {**ENV, "JAX_ENABLE_COMPILATION_CACHE": "false"}
    r = subprocess.run(["bash", "-c", 'ulimit -f 10; exec "$@"', "limit", sys.executable, "-m", "feaso_jax", *cmd, "--ball=-3,2"
                        if cmd[0] == "formation" else "--seed=1", "--out", str(out)], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 1 and one_line(r.stderr) == f"feaso {cmd[0]}: error: File too large", r.stderr
    assert out.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_formation_names_the_figure_formats():
    r = feaso("formation", "--out", "f7")
    assert r.returncode == 2 and "expected a figure file (.png, .pdf, .svg, .jpg, .jpeg)" in one_line(r.stderr)


@pytest.mark.parametrize("args", [["evolve", "--out", ""], ["sweep", "--resume", ""], ["match", "--logs", ""],
                                  ["replay", "--out", ""], ["search", "--out", ""]])
def test_an_empty_path_is_refused_not_the_default(args):
    from feaso_jax.cli import main

    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2


LONG = "a" * 300  # one path component over the 255 bytes a file name may have


@pytest.mark.parametrize("args", [["benchmark", "--strategy", LONG + ".json"], ["evolve", "--config", LONG + ".toml"],
                                  ["evolve", "--out", LONG], ["score", LONG + ".log"], ["export", LONG + ".json", "--format", "paramfile"],
                                  ["scout", LONG, "--side", "left", "--out", "x" + LONG]])
def test_a_path_component_over_255_bytes_is_one_line(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=300)
    assert r.returncode in (1, 2) and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.strip().count("\n") == 0 and "File name too long" in r.stderr, r.stderr


@pytest.mark.parametrize("after", [0.3, 0.6, 1.0, 2.5, 5.0])
def test_ctrl_c_at_any_moment_ends_with_one_line(after):
    """Ctrl-C while the command imports, compiles or plays: exit code 130 and one line, never a
    traceback and never an interrupt that JAX's callbacks swallow (the run would go on). Until the
    arguments are read the process ends at once: an interrupt raised inside the import of JAX's
    native modules aborted it (exit 134) or crashed it (139) about 0.2 s in. The match is long
    enough to be still playing at 5 s on an idle machine with a warm compile cache (64 matches of
    120 s had ended by then)."""
    p = subprocess.Popen([sys.executable, "-m", "feaso_jax", "match", "--matches", "512", "--seconds", "300"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    time.sleep(after)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (p.returncode, err)
    assert one_line(err).endswith("interrupted") and out == ""


@pytest.mark.parametrize("field,value,message", [
    ("seconds", -5, "field 'seconds': expected seconds in (0, 3600]"),
    ("points", 10**30, "field 'points': expected an integer"),
    ("opponents", ["direct", "nobody"], "unknown team 'nobody'"),
    ("eta", True, "field 'eta': expected an integer"),
])
def test_a_search_directory_edited_by_hand_is_refused(tmp_path, field, value, message):
    from feaso_jax.studies import search

    out = tmp_path / "search"
    search.create(out, dict(search.DEFAULTS)).close()
    setup = json.loads((out / search.SETUP).read_text())
    setup[field] = value
    (out / search.SETUP).write_text(json.dumps(setup))
    r = feaso("search", "--resume", str(out), timeout=120)
    assert r.returncode == 2 and message in one_line(r.stderr), r.stderr
    assert sorted(p.name for p in out.iterdir()) == [".lock", search.SETUP]


def test_a_sweep_cell_is_not_resumed_while_its_sweep_plays(reference, tmp_path):
    """``feaso evolve --resume`` of a sweep's cell takes the sweep's lock too: refused while the
    sweep holds it, allowed once it is free."""
    root = tmp_path / "sweep"
    cell = root / "cells" / "k=1" / "seed=3"
    shutil.copytree(reference[0], cell)
    (root / "sweep.json").write_text("{}")
    held = files.lock(root, "sweep")
    try:
        r = feaso("evolve", "--resume", str(cell), timeout=300)
        assert r.returncode == 2 and "in use by another feaso process" in one_line(r.stderr), r.stderr
    finally:
        held.close()
    assert feaso("evolve", "--resume", str(cell), timeout=300).returncode == 0


@pytest.mark.parametrize("name", ["history.csv", "best.json", "metrics.jsonl", "run.json", "plots", "checkpoints"])
def test_a_file_where_a_folder_belongs_or_back_is_one_line(reference, tmp_path, name):
    """A run directory whose file is a directory (or folder a file): one line naming it, exit 2,
    nothing changed, not a failure half-way through the resume naming a temporary file."""
    d = tmp_path / "run"
    shutil.copytree(reference[0], d)
    target = d / name
    if target.is_dir():
        shutil.rmtree(target)
        target.write_text("x")
    else:
        target.unlink()
        target.mkdir()
    before = sorted(p.name for p in d.iterdir())
    r = feaso("evolve", "--resume", str(d), timeout=300)
    assert r.returncode == 2 and f"{target} is a" in one_line(r.stderr), r.stderr
    assert sorted(p.name for p in d.iterdir()) == before
