"""`feaso export`: a strategy as a parameter file, a formation table, a librcsc formation, a NumPy
module and a C header, each read back (or compiled) and checked against the JAX policy it comes from."""

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax import shipped
from feaso_jax.cli import main
from feaso_jax.engine.field import FIELD, clip_to_field
from feaso_jax.engine.policy import ROLE_NAMES, formation_targets
from feaso_jax.teams import get_team
from feaso_jax.teams.home import HOME, KKBASE, role_targets
from feaso_jax.teams.strategy import load_strategy, save_strategy

ROOT = Path(__file__).parents[1]
WALL_SPEC = f"{ROOT / 'examples' / 'wall_team.py'}:WALL"
OTHER = (12.345678, 3.5, 1.25, 8.75, 5.5, 0.75, 9.1, 7.654321, 0.6)
"""A strategy far from KKBase, inside the bounds, with digits a float32 cannot all hold exactly."""
HEADER = ["ball_x", "ball_y"] + [f"{r}_{c}" for r in ROLE_NAMES for c in "xy"]


def feaso(capsys, *args):
    """``feaso ARGS`` in this process: (exit code, stdout, stderr)."""
    try:
        code = main([*map(str, args)])
    except SystemExit as e:  # argparse's errors
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def other(tmp_path):
    path = tmp_path / "other.json"
    save_strategy(path, np.array(OTHER, np.float32))
    return path


def _params(text):
    pairs = []
    for line in text.splitlines():
        if line.strip() and not line.startswith("#"):
            key, value = line.split("\t")
            pairs.append((key, value))
    return pairs


def _rows(text):
    lines = text.splitlines()
    assert lines[0].startswith("#") and "metres" in lines[0] and "own goal at x = -15" in lines[0]
    rows = list(csv.reader(io.StringIO("\n".join(lines[1:]))))
    assert rows[0] == HEADER
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return data[:, :2], data[:, 2:].reshape(-1, 11, 2)


def _jax_targets(x, balls):
    x = jnp.asarray(x, jnp.float32)
    return np.asarray(jax.vmap(lambda b: role_targets(x, b))(jnp.asarray(balls, jnp.float32)))


# ---------------------------------------------------------------- paramfile


@pytest.mark.parametrize("which", ["base", "kkbase-file", "other"])
def test_paramfile_reads_back_to_the_strategy_files_values(capsys, tmp_path, other, which):
    if which == "base":
        source, expected = "base", dict(zip(HOME.space.names, HOME.space.seed))
    else:
        source = other if which == "other" else tmp_path / "kkbase.json"
        if which == "kkbase-file":
            save_strategy(source, KKBASE)
        expected = {k: v for k, v in json.loads(source.read_text()).items() if k != "team"}
    out = tmp_path / "strategy.txt"
    code, stdout, err = feaso(capsys, "export", source, "--format", "paramfile", "--out", out)
    assert code == 0, err
    assert f"wrote {out}" in stdout
    text = out.read_text()
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert "koalas" in header[0] and "feaso_jax" in header[0]
    assert any("source:" in line and (source == "base" or str(source) in line) for line in header)
    assert any("metres" in line for line in header)
    pairs = _params(text)
    assert [k for k, _ in pairs] == list(HOME.space.names)
    for key, value in pairs:
        assert float(value) == expected[key], key  # the file's own number, exactly
    # and exactly the float32 the JAX policy plays
    x = load_strategy(source).x if source != "base" else np.asarray(KKBASE)
    np.testing.assert_array_equal(np.float32([float(v) for _, v in pairs]), x)
    # written atomically: nothing else left in the directory
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted({"strategy.txt", "other.json", *(["kkbase.json"] if which == "kkbase-file" else [])})


def test_paramfile_of_a_shipped_strategy_on_stdout(capsys):
    code, stdout, err = feaso(capsys, "export", "robust-direct", "--format", "paramfile")
    assert code == 0, err
    data = json.loads(shipped.resolve("robust-direct", "strategy").read_text())
    assert dict((k, float(v)) for k, v in _params(stdout)) == {k: v for k, v in data.items() if k != "team"}


# ---------------------------------------------------------------- formation


@pytest.mark.parametrize("which", ["base", "other"])
def test_formation_table_is_the_jax_role_targets_on_a_grid_over_the_field(capsys, tmp_path, other, which):
    source = "base" if which == "base" else other
    out = tmp_path / "formation.csv"
    code, _, err = feaso(capsys, "export", source, "--format", "formation", "--out", out)
    assert code == 0, err
    balls, targets = _rows(out.read_text())
    hl, hw = FIELD.half_length, FIELD.half_width
    assert len(balls) == 31 * 21  # the default 1 m grid
    corners = {(-hl, -hw), (-hl, hw), (hl, -hw), (hl, hw)}
    assert corners <= {tuple(b) for b in balls.tolist()}
    assert balls[:, 0].min() == -hl and balls[:, 0].max() == hl and balls[:, 1].min() == -hw and balls[:, 1].max() == hw
    x = KKBASE if which == "base" else load_strategy(other).x
    np.testing.assert_allclose(targets, _jax_targets(x, balls), atol=1e-5)


def test_formation_step_keeps_the_field_edges(capsys):
    code, stdout, err = feaso(capsys, "export", "base", "--format", "formation", "--step", "0.7")
    assert code == 0, err
    balls, targets = _rows(stdout)
    xs, ys = sorted(set(balls[:, 0].tolist())), sorted(set(balls[:, 1].tolist()))
    assert xs[0] == -15.0 and xs[-1] == 15.0 and ys[0] == -10.0 and ys[-1] == 10.0
    assert np.allclose(np.diff(xs)[:-1], 0.7) and len(balls) == len(xs) * len(ys)
    np.testing.assert_allclose(targets, _jax_targets(KKBASE, balls), atol=1e-5)


# ---------------------------------------------------------------- python

_CHECK = r"""
import importlib.util, json, sys
before = "jax" in sys.modules
spec = importlib.util.spec_from_file_location("exported_strategy", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
balls = json.loads(sys.stdin.read())
print(json.dumps({
    "jax_before": before,
    "jax": "jax" in sys.modules or any(m.startswith(("jax.", "jaxlib", "feaso_jax")) for m in sys.modules),
    "strategy": module.STRATEGY,
    "targets": [module.role_targets(b).tolist() for b in balls],
}))
"""


def _test_balls():
    hl, hw = FIELD.half_length, FIELD.half_width
    grid = [(x, y) for x in np.linspace(-hl, hl, 21) for y in np.linspace(-hw, hw, 11)]  # corners and centre
    mouth = [(-hl, y) for y in np.linspace(-1.05, 1.05, 9)] + [(-hl + 0.01, 0.0), (-14.9, 0.3), (-hl + 1.8, 1.95)]
    rng = np.random.default_rng(19)
    random = rng.uniform([-hl, -hw], [hl, hw], (40, 2)).tolist()
    balls = np.array(grid + mouth + random + [(0.0, 0.0)])
    assert len(balls) >= 200
    return balls


@pytest.mark.parametrize("name", shipped.names("strategy"))
def test_every_shipped_strategy_is_inside_its_box_and_plays(capsys, name):
    """A shipped evolved strategy (``--home NAME``) is a point of its team's box (``koalas`` or
    ``koalas-full``) other than KKBase, and plays matches under its name."""
    strategy = load_strategy(shipped.resolve(name, "strategy"))
    space, x = strategy.team.space, strategy.x
    assert np.all(x >= space.lo) and np.all(x <= space.hi) and not np.array_equal(x, space.x_seed)
    code, out, err = feaso(capsys, "match", "--home", name, "--matches", "2", "--seconds", "5", "--json")
    assert code == 0, err
    assert len(json.loads(out)["per_match"]) == 2


@pytest.mark.parametrize("which", ["robust-direct", "other"])
def test_python_module_reproduces_role_targets_without_jax(capsys, tmp_path, other, which):
    source = which if which == "robust-direct" else other
    out = tmp_path / "kk_strategy.py"
    code, _, err = feaso(capsys, "export", source, "--format", "python", "--out", out)
    assert code == 0, err
    text = out.read_text()
    assert "import jax" not in text and "feaso_jax." in text  # it says where it comes from
    balls = _test_balls()
    r = subprocess.run([sys.executable, "-c", _CHECK, str(out)], input=json.dumps(balls.tolist()),
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["jax_before"] is False and got["jax"] is False
    x = load_strategy(shipped.resolve(which, "strategy") if which == "robust-direct" else other).x
    assert list(got["strategy"]) == list(HOME.space.names)
    np.testing.assert_array_equal(np.float32(list(got["strategy"].values())), x)
    targets = np.array(got["targets"])
    assert targets.shape == (len(balls), 11, 2)
    np.testing.assert_allclose(targets, _jax_targets(x, balls), atol=1e-5)


# ---------------------------------------------------------------- a team from a file


def test_a_team_file_strategy_exports_as_paramfile_and_formation_not_python(capsys, tmp_path):
    team = get_team(WALL_SPEC)
    path = tmp_path / "wall.json"
    x = np.array([6.5, 0.25, 4.75], np.float32)
    save_strategy(path, x, team)

    code, stdout, err = feaso(capsys, "export", path, "--format", "paramfile")
    assert code == 0, err
    pairs = _params(stdout)
    assert [k for k, _ in pairs] == ["line_depth", "line_slide", "shadow_gap"]
    assert [float(v) for _, v in pairs] == [6.5, 0.25, 4.75]
    assert any("line_slide: 1," in line for line in stdout.splitlines() if line.startswith("#"))  # its units

    code, stdout, err = feaso(capsys, "export", path, "--format", "formation", "--step", "2.5")
    assert code == 0, err
    balls, targets = _rows(stdout)
    assert {(-15.0, -10.0), (15.0, 10.0), (-15.0, 10.0), (15.0, -10.0)} <= {tuple(b) for b in balls.tolist()}
    want = jax.vmap(lambda b: clip_to_field(formation_targets(team, jnp.asarray(x), b), margin=0.5))(jnp.asarray(balls, jnp.float32))
    np.testing.assert_allclose(targets, np.asarray(want), atol=1e-5)

    code, stdout, err = feaso(capsys, "export", path, "--format", "python", "--out", tmp_path / "wall.py")
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and "python format needs the built-in home team" in err
    assert not (tmp_path / "wall.py").exists()


# ---------------------------------------------------------------- errors


def test_the_command_offers_the_formats_the_study_writes():
    """``feaso export --format``'s choices are named in the command (its --help imports no study)
    and must be ``studies.export.FORMATS``."""
    from feaso_jax.cli import export as export_cli
    from feaso_jax.studies import export

    assert export_cli.FORMATS == export.FORMATS


@pytest.mark.parametrize(
    "args, message",
    [
        (["{tmp}/missing.json", "--format", "paramfile"], "missing.json: no such strategy file"),
        (["{tmp}/no-run", "--format", "paramfile"], "unknown strategy"),
        (["{tmp}", "--format", "paramfile"], "best.json: no such strategy file"),
        (["base", "--format", "yaml"], "invalid choice: 'yaml'"),
        (["base"], "the following arguments are required: --format"),
        (["base", "--format", "paramfile", "--out", "{tmp}/nodir/x.txt"], "no directory"),
        (["base", "--format", "paramfile", "--out", "{tmp}"], "is a directory"),
        (["base", "--format", "formation", "--step", "0"], "the grid step must be in"),
        (["base", "--format", "paramfile", "--step", "2"], "--step applies only to --format formation"),
        (["statue", "--format", "paramfile"], "declares no strategy space"),
        (["base", "--format", "c", "--field", "2d"], "--field applies only to --format librcsc"),
        (["base", "--format", "librcsc", "--field", "4d"], "invalid choice: '4d'"),
        ([WALL_SPEC, "--format", "c"], "the c format needs the built-in home team (koalas)"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, args, message):
    code, stdout, err = feaso(capsys, "export", *(a.format(tmp=tmp_path) for a in args))
    assert code == 2 and stdout == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("feaso export: error: ") and message in lines[0], err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- librcsc formation, C header


def _read_librcsc(text):
    """A librcsc CSV formation read by librcsc's own rules (``rcsc::FormationParserCSV`` and
    ``FormationData``): '#' lines skipped; Method, RoleNumber, RoleName (11 non-empty), RoleType
    (G/DF/MF/FW), SymmetryNumber (-1 .. 11, pairs consistent), Marker, SetplayMarker, SampleData,
    Size (1 .. 128), the idx header, then rows i, ball, 11 players; samples at least 0.5 apart.
    Returns (role names, symmetry numbers, balls (n, 2), players (n, 11, 2))."""
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    tags = ["Method", "RoleNumber", "RoleName", "RoleType", "SymmetryNumber", "Marker", "SetplayMarker"]
    fields = [line.split(",") for line in lines[:7]]
    assert [f[0] for f in fields] == tags and fields[0][1] == "DelaunayTriangulation"
    names, types, pairs = fields[2][1:], fields[3][1:], [int(v) for v in fields[4][1:]]
    assert len(names) == 11 and all(n and len(n) < 32 for n in names)
    assert len(types) == 11 and set(types) <= {"G", "DF", "MF", "FW"} and types.count("G") == 1
    assert len(pairs) == 11 and all(-1 <= p <= 11 and p != i + 1 for i, p in enumerate(pairs))
    for p in pairs:
        if p > 0:
            assert pairs[p - 1] == -1 and pairs.count(p) == 1  # a right role names its left partner
    assert lines[7] == "SampleData" and lines[8].startswith("Size,") and lines[9].startswith("idx,")
    size = int(lines[8].split(",")[1])
    rows = [line.split(",") for line in lines[10:]]
    assert 1 <= size <= 128 and len(rows) == size
    assert [int(r[0]) for r in rows] == list(range(size)) and all(len(r) == 25 for r in rows)
    data = np.array([[float(v) for v in r[1:]] for r in rows])
    balls = data[:, :2]
    apart = np.linalg.norm(balls[:, None] - balls[None], axis=-1) + np.eye(size) * 1e9
    assert apart.min() >= 0.5
    return names, pairs, balls, data[:, 2:].reshape(-1, 11, 2)


def _delaunay(balls, players, query):
    """librcsc's DelaunayTriangulation at run time: the triangle of samples around each ball of
    ``query``, the players' positions interpolated linearly inside it."""
    from scipy.spatial import Delaunay

    tri = Delaunay(balls)
    simplex = tri.find_simplex(query)
    assert (simplex >= 0).all()  # the samples cover the field
    t = tri.transform[simplex]
    b = np.einsum("nij,nj->ni", t[:, :2], query - t[:, 2])
    return np.einsum("nk,nkrc->nrc", np.c_[b, 1 - b.sum(1)], players[tri.simplices[simplex]])


@pytest.mark.parametrize("field", ["3d", "2d"])
def test_librcsc_formation_reads_as_librcsc_reads_it_and_holds_the_policy(capsys, tmp_path, field):
    from feaso_jax.studies.export import formation_targets_on

    out = tmp_path / "defense-formation.conf"
    code, _, err = feaso(capsys, "export", "robust-general", "--format", "librcsc", "--field", field, "--out", out)
    assert code == 0, err
    names, pairs, balls, players = _read_librcsc(out.read_text())
    assert names[0] == "Goalie" and names[10] == "CenterBack" and pairs[2:4] == [-1, 3]  # LF left, RF its partner
    scale = np.array([1.0, 1.0]) if field == "3d" else np.array([52.5 / 15, -34.0 / 10])
    assert np.abs(balls).max(0).tolist() == pytest.approx((np.array([15.0, 10.0]) * np.abs(scale)).tolist())
    strategy = load_strategy(shipped.resolve("robust-general", "strategy"))
    own = balls / scale  # back in the team's frame
    np.testing.assert_allclose(players / scale, formation_targets_on(strategy, own), atol=0.006 / np.abs(scale).min())
    rng = np.random.default_rng(7)
    query = rng.uniform([-15, -10], [15, 10], (1000, 2))
    error = np.linalg.norm(_delaunay(own, players / scale, query) - formation_targets_on(strategy, query), axis=-1)
    assert error.mean() < 0.1 and np.percentile(error, 95) < 0.5  # docs/export.md: 0.04 m, 0.30 m


def test_librcsc_formation_of_a_team_file(capsys, tmp_path):
    code, out, err = feaso(capsys, "export", WALL_SPEC, "--format", "librcsc")
    assert code == 0, err
    _, _, balls, players = _read_librcsc(out)
    wall = get_team(WALL_SPEC)
    from feaso_jax.studies.export import formation_targets_on
    from feaso_jax.teams.strategy import Strategy

    np.testing.assert_allclose(players, formation_targets_on(Strategy(wall, np.asarray(wall.space.x_seed)), balls), atol=0.006)


_C_WRAPPER = r"""
#include "feaso_koalas.h"
void targets(double bx, double by, double *out) { feaso_role_targets(bx, by, (double (*)[2]) out); }
"""


@pytest.mark.parametrize("compiler", ["cc", "c++"])
def test_c_header_compiles_and_reproduces_role_targets(capsys, tmp_path, other, compiler):
    import ctypes
    import shutil

    if shutil.which(compiler) is None:
        pytest.skip(f"no {compiler} on this machine")
    code, _, err = feaso(capsys, "export", other, "--format", "c", "--out", tmp_path / "feaso_koalas.h")
    assert code == 0, err
    (tmp_path / "wrapper.c").write_text(_C_WRAPPER if compiler == "cc" else 'extern "C" {' + _C_WRAPPER + "}")
    flags = ["-std=c99", "-pedantic"] if compiler == "cc" else ["-std=c++11", "-x", "c++"]
    lib = tmp_path / "libfeaso.so"
    r = subprocess.run([compiler, *flags, "-Wall", "-Wextra", "-Werror", "-O2", "-shared", "-fPIC", "-o", str(lib),
                        str(tmp_path / "wrapper.c"), "-lm"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    so = ctypes.CDLL(str(lib))
    so.targets.argtypes = [ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
    balls = _test_balls()
    got = np.zeros((len(balls), 11, 2))
    for i, (bx, by) in enumerate(balls):
        buf = (ctypes.c_double * 22)()
        so.targets(bx, by, buf)
        got[i] = np.frombuffer(buf, np.float64).reshape(11, 2)
    np.testing.assert_allclose(got, _jax_targets(load_strategy(other).x, balls), atol=1e-4)


def test_python_module_is_vectorised_and_takes_other_distances(capsys, tmp_path, other):
    out = tmp_path / "kk.py"
    code, _, err = feaso(capsys, "export", other, "--format", "python", "--out", out)
    assert code == 0, err
    import importlib.util

    spec = importlib.util.spec_from_file_location("kk_vector", out)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    balls = _test_balls()
    batch = module.role_targets(balls)
    assert batch.shape == (len(balls), 11, 2)
    np.testing.assert_allclose(batch, _jax_targets(load_strategy(other).x, balls), atol=1e-5)
    np.testing.assert_allclose(module.role_targets(balls.reshape(-1, 1, 2))[:, 0], batch)  # any leading shape
    np.testing.assert_allclose(module.role_targets(balls, np.asarray(KKBASE)), _jax_targets(KKBASE, balls), atol=1e-5)
