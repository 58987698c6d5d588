"""Every subcommand fuzzed (hypothesis): generated command lines mixing valid and hostile values
(negative, huge and non-finite numbers, empty strings, paths that escape, names over 255 bytes,
missing files, directories where files belong, files of junk, damaged run, sweep and search
directories), each run in this process with tiny matches. The invariants: exit code 0, 1 or 2;
no traceback; a refusal is one error line; no file changes outside the case's own ``--out`` (and
``runs/`` under the working directory, the outputs' default); the inputs are never touched.

The default suite plays ``CASES`` cases; the slow suite plays 2 000 (``-m slow``)."""

import contextlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from feaso_jax.cli import main

ROOT = Path(__file__).parents[1]
CASES = 120
TINY_EVOLVE = ["ea.generations=1", "ea.population=2", "ea.parents=2", "ea.random_injections=1", "evaluation.replicas=1",
               "evaluation.match_seconds=2", "race.candidates=0"]
LONG = "n" * 300


def _fixtures(root: Path) -> Path:
    """The inputs every case may name: logs, a strategy, configs, junk, damaged directories."""
    fx = root / "fixtures"
    fx.mkdir()
    shutil.copy(ROOT / "tests" / "data" / "sparkmonitor.log.gz", fx / "match.log.gz")
    (fx / "junk.log").write_bytes(b"\x00\xffnot a log at all\n" * 20)
    (fx / "junk.json").write_text("{not json")
    (fx / "strategy.json").write_text(json.dumps({"team": "koalas", "lm_x": 4.0, "rm_x": 4.0, "ld_x": 3.0, "rd_x": 3.0,
                                                  "ld_dy": 1.0, "rd_dy": 1.0, "cd_ball": 2.0, "ls_ball": 2.0, "rs_ball": 2.0}))
    (fx / "bad.toml").write_text("[ea]\ngenerations = 'x'\n")
    (fx / "deep.toml").write_text("a = " + "[" * 2000 + "]" * 2000 + "\n")
    (fx / "adir.json").mkdir()
    run = fx / "damaged-run"  # a run directory whose records were cut short
    run.mkdir()
    (run / "run.json").write_text('{"seed": 0, "algorithm": "fe')
    (run / "config.toml").write_text("[ea]\ngenerations = 1\n")
    (run / "checkpoints").write_text("a file where a folder belongs")
    sweep = fx / "damaged-sweep"
    sweep.mkdir()
    (sweep / "sweep.json").write_text("[]")
    search = fx / "damaged-search"
    search.mkdir()
    (search / "search-setup.json").write_text('{"points": -1}')
    return fx


def _snapshot(root: Path) -> dict:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            try:
                st_ = p.lstat()
            except OSError:
                continue
            out[p] = (st_.st_size, st_.st_mtime_ns, p.is_dir())
    return out


def _values(fx: Path):
    """Values for each kind of argument, valid ones among them."""
    paths = [str(fx / n) for n in ("match.log.gz", "junk.log", "junk.json", "strategy.json", "adir.json", "nowhere.log",
                                   "damaged-run", "damaged-sweep", "damaged-search", "bad.toml", "deep.toml")] + [LONG, "", "-"]
    ints = st.one_of(st.sampled_from(["1", "2", "0", "-1", "3"]), st.sampled_from(["9" * 40, "1e3", "nan", "", "two", "2147483648"]))
    floats = st.sampled_from(["2", "1.5", "0", "-3", "nan", "inf", "1e308", "", "x", "3601"])
    teams = st.sampled_from(["base", "direct", "swarm", "statue", "random", "robust-general", "nobody", "", f"{fx}/junk.json",
                             f"{ROOT}/examples/wall_team.py:WALL", "examples/nowhere.py:X", "koalas", LONG])
    outs = st.sampled_from(["out", "out/deeper", "", "../escape", "out/" + LONG, "f.png", "out.json", f"{fx}/adir.json"])
    return {"path": st.sampled_from(paths), "int": ints, "float": floats, "team": teams, "out": outs,
            "physics": st.sampled_from(["ball", "mjx", "none", ""]), "side": st.sampled_from(["left", "right", "up", ""]),
            "set": st.sampled_from(["ea.population=1", "ea.sigma=1e308", "evaluation.replicas=0", "nope.x=1", "ea=1",
                                    "ea.generations=" + "9" * 5000, "evaluation.opponents=[\"nobody\"]", "ea.seed",
                                    "evaluation.match_seconds=2", "race.candidates=0"])}


def _commands(fx: Path):
    v = _values(fx)
    opt = lambda flag, kind: st.one_of(st.just([]), v[kind].map(lambda x: [flag, x]))  # noqa: E731
    flag = lambda f: st.sampled_from([[], [f]])  # noqa: E731

    def cmd(name, base, *parts, positional=()):
        return st.tuples(*[st.just(p) for p in positional], *parts).map(
            lambda xs: [name, *[x for x in xs[:len(positional)]], *base, *[a for part in xs[len(positional):] for a in part]])

    pos = lambda kind: v[kind]  # noqa: E731
    return st.one_of(
        cmd("match", ["--matches", "2", "--seconds", "2"], opt("--home", "team"), opt("--opponent", "team"), opt("--matches", "int"),
            opt("--seconds", "float"), opt("--seed", "int"), opt("--batch-size", "int"), flag("--json"), opt("--logs", "out"),
            opt("--physics", "physics")),
        cmd("evolve", [a for s in TINY_EVOLVE for a in ("--set", s)], opt("--config", "path"), opt("--out", "out"),
            opt("--seed", "int"), opt("--resume", "path"), opt("--set", "set"), flag("--log-json"), opt("--physics", "physics")),
        cmd("benchmark", ["--matches", "2", "--seconds", "2", "--opponents", "direct"], opt("--strategy", "path"),
            opt("--config", "path"), opt("--opponents", "team"), opt("--matches", "int"), opt("--seconds", "float"),
            opt("--seed", "int"), opt("--styles", "int"), opt("--out", "out"), flag("--json"), opt("--set", "set")),
        cmd("sweep", [], opt("--config", "path"), opt("--out", "out"), opt("--resume", "path"), opt("--set", "set")),
        cmd("search", ["--points", "2", "--matches", "2", "--eta", "2", "--confirm", "2", "--seconds", "2"],
            opt("--points", "int"), opt("--home", "team"), opt("--opponents", "team"), opt("--eta", "int"),
            opt("--confirm", "int"), opt("--seconds", "float"), opt("--out", "out"), opt("--resume", "path")),
        st.tuples(pos("path"), opt("--side", "side"), flag("--json")).map(lambda xs: ["score", xs[0], *xs[1], *xs[2]]),
        st.tuples(pos("path"), opt("--side", "side"), opt("--out", "out"), opt("--table", "int"), opt("--iterations", "int"),
                  opt("--matches", "int"), opt("--seconds", "float")).map(
            lambda xs: ["scout", xs[0], "--table", "4", "--iterations", "1", "--design", "4", "--matches", "1",
                        "--check-matches", "2", *[a for p in xs[1:] for a in p]]),
        st.tuples(st.one_of(pos("team"), pos("path")), st.sampled_from(["paramfile", "formation", "librcsc", "python", "c", "yaml"]),
                  opt("--out", "out"), opt("--step", "float"), opt("--field", "side")).map(
            lambda xs: ["export", xs[0], "--format", xs[1], *[a for p in xs[2:] for a in p]]),
        cmd("formation", [], opt("--home", "team"), st.one_of(st.just([]), st.sampled_from(["1,2", "x", "nan,0", "99,99", ""]).map(
            lambda b: ["--ball", b])), opt("--out", "out")),
        cmd("replay", ["--seconds", "2"], opt("--home", "team"), opt("--opponent", "team"), opt("--match", "int"),
            opt("--seconds", "float"), opt("--out", "out")),
        cmd("opponents", [], flag("--json"), flag("--profile"), opt("--opponents", "team"), opt("--matches", "int"),
            opt("--seconds", "float")).map(lambda a: a + ["--matches", "2", "--seconds", "2"] if "--profile" in a else a),
        st.tuples(pos("path"), opt("--aim", "side"), opt("--out", "out"), flag("--json")).map(
            lambda xs: ["pick", xs[0], *[a for p in xs[1:] for a in p]]),
    )


def _out_of(argv: list[str], cwd: Path) -> list[Path]:
    """Where a case may write: its --out, --logs and --resume, and the defaults under its working
    directory (runs/, formation.png)."""
    allowed = [cwd / "runs", cwd / "formation.png"]
    for i, a in enumerate(argv[:-1]):
        if a in ("--out", "--logs", "--resume") and argv[i + 1]:
            p = Path(argv[i + 1])
            allowed.append((p if p.is_absolute() else cwd / p).resolve())
    return allowed


def _check(argv: list[str], root: Path, fx: Path) -> None:
    cwd = Path(tempfile.mkdtemp(dir=root, prefix="case-")) / "cwd"
    cwd.mkdir()
    before = _snapshot(root)
    err, out = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse's refusals
                code = e.code
    finally:
        os.chdir(old)
    text = err.getvalue()
    assert code in (0, 1, 2), (argv, code, text[-2000:])
    assert "Traceback" not in text, (argv, text[-3000:])
    if code:
        assert sum(": error:" in line for line in text.splitlines()) == 1, (argv, text[-2000:])
    allowed = [*_out_of(argv, cwd), root / "cache"]
    after = _snapshot(root)
    changed = [p for p in set(before) | set(after) if before.get(p) != after.get(p) and not (after.get(p) or before[p])[2]]
    outside = [p for p in changed if not any(_within(p, a) for a in allowed)]
    assert not outside, (argv, sorted(map(str, outside))[:10])
    shutil.rmtree(cwd.parent, ignore_errors=True)


def _within(p: Path, root: Path) -> bool:
    try:
        p.resolve().relative_to(root.resolve())
        return True
    except ValueError:
        return False


def _fuzz(cases: int, tmp_path: Path, monkeypatch):
    monkeypatch.setenv("FEASO_CACHE_DIR", str(tmp_path / "cache"))
    fx = _fixtures(tmp_path)
    kept = lambda: {p: v for p, v in _snapshot(fx).items()  # noqa: E731
                    if "damaged-" not in str(p) and "adir.json" not in str(p)}  # a resume may mend those; adir.json is an --out too
    fixtures = kept()

    @settings(max_examples=cases, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    @given(argv=_commands(fx))
    def run(argv):
        _check(argv, tmp_path, fx)

    run()
    assert kept() == fixtures  # the inputs, untouched


def test_every_subcommand_fuzzed(tmp_path, monkeypatch):
    _fuzz(CASES, tmp_path, monkeypatch)


@pytest.mark.slow
def test_every_subcommand_fuzzed_2000_cases(tmp_path, monkeypatch):
    _fuzz(2000, tmp_path, monkeypatch)
