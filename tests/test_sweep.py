"""`feaso sweep`: a 2 x 2 sweep (two mutation rates x two seeds) as real processes, each cell
checked against `feaso evolve` of its setting and seed, a resume from cells left at different
generations, the summary, and one-line errors for bad sweep files."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import TINY

from feaso_jax import cli
from feaso_jax.studies import sweep, sweep_file

SWEEP = TINY + """
[sweep]
seeds = [3, 4]
design = "grid"
reevaluate_matches = 2

[sweep.axes.mutation_rate]
"ea.mutation_rate" = [0.3, 0.6]
"""
"""The conftest's tiny config (mutation rate 0.3) at 0.3 and 0.6, seeds 3 and 4; cell
(0.3, seed 3) is the `reference` run."""


def _env():
    return {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}


def _feaso(*args, **kw):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=_env(), timeout=1200, **kw)


def _json_lines(stdout):
    return [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]


@pytest.fixture(scope="session")
def swept(tmp_path_factory):
    """(sweep directory, its --log-json lines)."""
    d = tmp_path_factory.mktemp("sweep")
    (d / "sweep.toml").write_text(SWEEP)
    r = _feaso("sweep", "--config", str(d / "sweep.toml"), "--out", str(d / "out"), "--log-json")
    assert r.returncode == 0, r.stderr
    return d / "out", _json_lines(r.stdout)


CELLS = [("mutation_rate=0.3", 3), ("mutation_rate=0.3", 4), ("mutation_rate=0.6", 3), ("mutation_rate=0.6", 4)]


def _cell(root, setting, seed):
    return Path(root) / "cells" / setting / f"seed={seed}"


def test_every_cell_is_the_run_feaso_evolve_makes_alone(swept, reference, tmp_path):
    root, lines = swept
    # the four runs played each generation as one batch: 4 x 5 x 2 matches, then 4 x 3 x 2
    assert [(r["generation"], r["runs"]) for r in lines[:-1]] == [(0, 4), (1, 4), (2, 4), (3, 4)]
    assert [r["matches"] for r in lines[:-1]] == [40, 64, 88, 112] and lines[-1]["done"]
    # cell (0.3, seed 3) is the conftest's reference run; the others run now, alone, from the
    # cell's own config.toml, as three processes at once
    alone = {CELLS[0]: reference[0]}
    procs = {}
    for setting, seed in CELLS[1:]:
        out = tmp_path / f"{setting}-{seed}"
        alone[(setting, seed)] = out
        procs[(setting, seed)] = subprocess.Popen(
            [sys.executable, "-m", "feaso_jax", "evolve", "--config", str(_cell(root, setting, seed) / "config.toml"),
             "--seed", str(seed), "--out", str(out)], env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for key, p in procs.items():
        _, err = p.communicate(timeout=1200)
        assert p.returncode == 0, (key, err)
    for key, out in alone.items():
        cell = _cell(root, *key)
        for name in ("history.csv", "best.json"):
            assert (cell / name).read_text() == (out / name).read_text(), (key, name)
    assert (_cell(root, *CELLS[0]) / "history.csv").read_text() != (_cell(root, *CELLS[2]) / "history.csv").read_text()


def test_summary_tabulates_every_cell_and_setting(swept):
    root, _ = swept
    import csv

    rows = list(csv.DictReader((root / "summary.csv").open()))
    assert [(r["setting"], int(r["seed"])) for r in rows] == CELLS
    for r in rows:
        last = list(csv.DictReader((_cell(root, r["setting"], int(r["seed"])) / "history.csv").open()))[-1]
        assert float(r["bsf"]) == pytest.approx(float(last["bsf"]), rel=1e-5) and r["matches"] == last["matches"] == "28"
        assert int(r["fresh_matches"]) == 2
        assert float(r["gain"]) == pytest.approx(float(r["fresh_fitness"]) - float(r["fresh_kkbase_fitness"]), abs=1e-5)
    # KKBase replays the same fresh matches for every cell
    assert len({r["fresh_kkbase_fitness"] for r in rows}) == 1
    summary = json.loads((root / "summary.json").read_text())
    assert [s["setting"] for s in summary["settings"]] == ["mutation_rate=0.3", "mutation_rate=0.6"]
    assert [s["mutation_rate"] for s in summary["settings"]] == [0.3, 0.6] and summary["settings"][0]["bsf"]["n"] == 2
    md = (root / "summary.md").read_text()
    assert "| mutation_rate=0.6 | 0.6 | 2 | 28 |" in md
    assert (root / "plots" / "mutation_rate.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sum(json.loads((root / "timing.json").read_text()).values()) > 0


def test_resume_catches_up_cells_left_at_different_generations(swept, tmp_path):
    """A crash between cells' checkpoints leaves them at different generations: the cell furthest
    behind plays alone until the others' generation, then all play together, and the sweep ends
    as the uninterrupted one did."""
    root, _ = swept
    copy = tmp_path / "sweep"
    shutil.copytree(root, copy)
    for f in ("summary.csv", "summary.md", "summary.json"):
        (copy / f).unlink()
    for setting, seed in CELLS:  # every cell back to generation 2, one of them to 1
        ck = _cell(copy, setting, seed) / "checkpoints"
        for g in ((3, 2) if (setting, seed) == CELLS[1] else (3,)):
            shutil.rmtree(ck / str(g))
            (ck / f"{g}.sha256").unlink()
    r = _feaso("sweep", "--resume", str(copy), "--log-json")
    assert r.returncode == 0, r.stderr
    assert [(x["generation"], x["runs"]) for x in _json_lines(r.stdout)[:-1]] == [(2, 1), (3, 4)]
    for setting, seed in CELLS:
        for name in ("history.csv", "best.json"):
            assert (_cell(copy, setting, seed) / name).read_text() == (_cell(root, setting, seed) / name).read_text()

    def fresh_columns(path):
        import csv

        return [{k: v for k, v in row.items() if k != "device_seconds"} for row in csv.DictReader(path.open())]

    assert fresh_columns(copy / "summary.csv") == fresh_columns(root / "summary.csv")
    again = _feaso("sweep", "--config", str(root.parent / "sweep.toml"), "--out", str(copy))
    assert again.returncode == 2 and f"--resume {copy}" in again.stderr


BAD = {
    "empty axes": ("[sweep]\nseeds = [0]\n[sweep.axes]\n", "empty grid: [sweep.axes] names no axis"),
    "empty list": ('[sweep]\n[sweep.axes.k]\n"ea.mutation_rate" = []\n', "empty grid: axis 'k' has no values"),
    "no axes": ("[sweep]\nseeds = [0]\n", "empty grid: [sweep] has no axes"),
    "unknown axis": ('[sweep]\n[sweep.axes.k]\n"ea.mutation" = [0.1]\n', "unknown axis key 'ea.mutation'"),
    "not a table key": ('[sweep]\n[sweep.axes.k]\nmutation_rate = [0.1]\n', "unknown axis key 'mutation_rate'"),
    "benchmark key": ('[sweep]\n[sweep.axes.k]\n"benchmark.matches" = [10]\n', "unknown axis key 'benchmark.matches'"),
    "no sweep": ("", "no [sweep] table"),
    "unknown sweep key": ('[sweep]\nseed = [1]\n[sweep.axes.k]\n"ea.sigma" = [1.0]\n', "unknown key sweep.seed"),
    "bad design": ('[sweep]\ndesign = "random"\n[sweep.axes.k]\n"ea.sigma" = [1.0]\n', "sweep.design"),
    "seed twice": ('[sweep]\nseeds = [1, 1]\n[sweep.axes.k]\n"ea.sigma" = [1.0]\n', "lists a seed twice"),
    "uneven axis": ('[sweep]\n[sweep.axes.k]\n"ea.population" = [5, 10]\n"ea.parents" = [4]\n', "differ in length"),
    "bad setting": ('[sweep]\n[sweep.axes.k]\n"ea.parents" = [2, 6]\n', "[k=6]: ea.parents"),
    "axis name a path": ('[sweep]\n[sweep.axes."../../x"]\n"ea.sigma" = [1.0]\n', "axis '../../x': an axis name is a file name"),
    "absolute axis name": ('[sweep]\n[sweep.axes."/tmp/x"]\n"ea.sigma" = [1.0]\n', "axis '/tmp/x': an axis name"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_sweep_file_is_one_line_and_exit_2(case, tmp_path, capsys):
    text, message = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(TINY + text)
    assert cli.main(["sweep", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("feaso sweep: error: ") and message in err, err
    assert not (tmp_path / "out").exists()


def test_cell_directories_stay_under_the_sweep_whatever_the_values(tmp_path):
    """A value with path separators, dots or a colon becomes part of one directory name under
    cells/, never a path of its own; a very long one is cut and keeps a digest; two values that
    would share a directory are refused before anything is written."""
    wall = Path(__file__).parents[1] / "examples" / "wall_team.py"
    sw = sweep_file.parse(TINY + f'[sweep]\n[sweep.axes.home]\n"evaluation.home" = ["{wall}:WALL", "koalas"]\n'
                     '[sweep.axes.k]\n"ea.sigma" = [1.0]\n', "s.toml")
    root = Path("/sweep")
    for setting in sw.settings:
        cell = sw.cell_dir(root, setting, 0)
        assert cell.parent.parent == root / "cells" and "/" not in setting.name and setting.name not in (".", "..")
    assert sw.settings[0].name == "home=" + str(wall).replace("/", "_") + "_WALL,k=1"
    assert sweep_file._cell_name("x" * 500) != sweep_file._cell_name("x" * 499) and len(sweep_file._cell_name("x" * 500)) == sweep_file.MAX_CELL_NAME
    team = (Path(__file__).parents[1] / "examples" / "wall_team.py").read_text()
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "t.py").write_text(team)
    (tmp_path / "a_t.py").write_text(team)
    twins = f'[sweep]\n[sweep.axes.home]\n"evaluation.home" = ["{tmp_path}/a/t.py:WALL", "{tmp_path}/a_t.py:WALL"]\n'
    with pytest.raises(sweep.SweepError, match="two settings would share the cell"):
        sweep_file.parse(TINY + twins, "s.toml")


def test_resume_and_config_together_are_refused(tmp_path, capsys):
    assert cli.main(["sweep", "--resume", str(tmp_path), "--config", "x.toml"]) == 2
    assert cli.main(["sweep"]) == 2
    assert cli.main(["sweep", "--resume", str(tmp_path)]) == 2
    assert "not a sweep directory" in capsys.readouterr().err


def test_one_at_a_time_varies_each_axis_alone_around_the_base():
    sw = sweep_file.load(Path(__file__).parents[1] / "experiments" / "sweep_paper.toml")
    names = [s.name for s in sw.settings]
    # Table 9's setting once, then each axis's other values (5-15, 1-5, 0.1-0.5)
    assert names == ["base", "population=5", "population=15", "replicas=1", "replicas=2", "replicas=4", "replicas=5",
                     "mutation_rate=0.1", "mutation_rate=0.2", "mutation_rate=0.4", "mutation_rate=0.5"]
    pop5 = sw.settings[1].cfg.ea
    assert (pop5.population, pop5.parents, pop5.random_injections, pop5.mutation_rate) == (5, 4, 1, 0.3)
    assert sw.settings[3].cfg.evaluation.replicas == 1 and sw.settings[3].cfg.ea.population == 10
    assert sw.values(sw.settings[0]) == {"population": 10, "replicas": 3, "mutation_rate": 0.3}
    grid = sweep_file.parse(TINY + '[sweep]\n[sweep.axes.a]\n"ea.sigma" = [1.0, 2.0]\n[sweep.axes.b]\n"evaluation.replicas" = [1, 2, 3]\n', "g")
    assert len(grid.settings) == 6 and grid.settings[0].name == "a=1,b=1"
    assert np.all([s.cfg.ea.generations == 3 for s in grid.settings])


def test_set_overrides_a_sweep_file_and_a_resume_applies_them_again(tmp_path, capsys):
    sw = sweep_file.parse(SWEEP, "s.toml", ["sweep.seeds=[7]", "ea.generations=2"])
    assert sw.seeds == (7,) and all(s.cfg.ea.generations == 2 for s in sw.settings) and "--set sweep.seeds=[7]" in sw.source
    sweep.create(tmp_path / "sw", sw).close()
    info = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    assert info["overrides"] == ["sweep.seeds=[7]", "ea.generations=2"] and info["provenance"]["versions"]["jax"]
    again = sweep.open_existing(tmp_path / "sw")
    assert again.seeds == (7,) and again.settings[0].cfg.ea.generations == 2
    with pytest.raises(sweep.SweepError, match="ea.population"):
        sweep_file.parse(SWEEP, "s.toml", ["ea.population=1"])
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    assert cli.main(["sweep", "--config", str(path), "--set", "ea.popsize=3", "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown key ea.popsize" in err[0] and not (tmp_path / "never").exists()
