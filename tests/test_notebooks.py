"""Both notebooks run top to bottom in a real Jupyter kernel (nbclient), small: the landscape
notebook on a 3 x 3 slice of 10 s matches (FEASO_NOTEBOOK_SMALL=1), the run-directory notebook on
the committed docs/results/paper-cpu run and its benchmark."""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).parents[1] / "notebooks"


def _execute(name, tmp_path, monkeypatch, **env):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(NOTEBOOKS.parent), os.environ.get("PYTHONPATH", "")]))
    for k, v in env.items():
        monkeypatch.setenv(k, str(v))
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    return nb


def _text(nb) -> str:
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)


def test_fitness_landscape_notebook_runs(tmp_path, monkeypatch):
    nb = _execute("fitness_landscape.ipynb", tmp_path, monkeypatch, FEASO_NOTEBOOK_SMALL=1, FEASO_NOTEBOOK_OUT=tmp_path)
    text = _text(nb)
    assert "rm_x x cd_ball: 3x3 points x 2 matches of 10 s vs direct" in text and "best point: rm_x = " in text
    assert "marked: KKBase, evolved (robust-general)" in text  # the default strategy exists, so its mark is drawn
    assert (tmp_path / "landscape.png").read_bytes()[:4] == b"\x89PNG"


def test_run_directory_notebook_shows_curves_strategy_and_benchmark(tmp_path, monkeypatch):
    nb = _execute("run_directory.ipynb", tmp_path, monkeypatch)
    text = _text(nb)
    assert "docs/results/paper-cpu: feaso seed 0, 25 of 25 generations" in text
    assert "direct: KKEvolved - KKBase goals against" in text
    images = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert images >= 5  # BSF/ASF, population, strategy bars, formation, benchmark bars


@pytest.fixture(autouse=True)
def _no_outputs_left(tmp_path):
    yield
    assert not list(NOTEBOOKS.glob("*.png")), "a notebook wrote into notebooks/"
