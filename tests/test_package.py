"""A self-describing package (issue 19): --version, provenance in run.json with a warning when a
run resumes on another setup, --set overrides validated like the file and recorded."""

import json
import os
import shutil
import subprocess
import sys

import pytest
from conftest import ENV

from feaso_jax import config


def feaso(*args, env=None):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=env or ENV, timeout=600)


def test_version_comes_from_the_package_metadata():
    from importlib.metadata import version

    r = feaso("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"feaso {version('feaso_jax')}"


def test_run_json_records_provenance_and_resume_warns_on_another_setup(reference, tmp_path):
    src, _ = reference
    run = tmp_path / "run"
    shutil.copytree(src, run)
    info = json.loads((run / "run.json").read_text())
    p = info["provenance"]
    assert p["versions"]["jax"] and p["versions"]["mujoco-mjx"] and p["backend"] == "cpu" and p["device_count"] >= 1
    assert {"xla_flags", "argv", "started", "git", "device_kind"} <= set(p)
    same = feaso("evolve", "--resume", str(run))
    assert same.returncode == 0 and "warning" not in same.stderr, same.stderr
    other = feaso("evolve", "--resume", str(run), env={**ENV, "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false"})
    assert other.returncode == 0, other.stderr
    assert "feaso evolve: warning: resuming on another setup than the run began on (xla_flags" in other.stderr
    assert len(json.loads((run / "run.json").read_text())["resumes"]) == 2


def test_set_overrides_are_validated_and_recorded(tiny):
    cfg = config.load(tiny, overrides=["ea.generations=1", 'evaluation.opponents=["direct", "champion"]', "race.candidates=4",
                                       "evaluation.aggregate=mean"])
    assert cfg.ea.generations == 1 and cfg.evaluation.opponents == ("direct", "champion") and cfg.race.candidates == 4
    assert cfg.evaluation.aggregate == "mean"
    assert "--set ea.generations=1" in cfg.source and 'opponents = ["direct", "champion"]' in cfg.to_toml()
    for bad, message in (("ea.popsize=3", "unknown key ea.popsize"), ("ea.population=0", "ea.population"),
                         ("population=3", "expected TABLE.KEY=VALUE"), ("ea.generations=many", "expected an integer")):
        with pytest.raises(config.ConfigError, match=message):
            config.load(tiny, overrides=[bad])
    r = feaso("evolve", "--config", str(tiny), "--set", "ea.parents=3", "--out", "/tmp/never-written")
    assert r.returncode == 2 and "--set ea.parents=3: ea.parents: r must be even" in r.stderr


def test_the_wheel_installs_and_plays_outside_the_repository(tmp_path):
    """The wheel carries the pitch model, the shipped configs and strategies: installed in a
    fresh virtual environment and run from an empty folder with no checkout, it plays a match,
    finds ``--config paper`` and ``--strategy robust-direct``, and evolves two generations from
    its default config. The fresh environment borrows this
    one's dependencies through a .pth line (no network), not its feaso_jax."""
    import site
    import sysconfig
    from pathlib import Path

    root = Path(__file__).parents[1]
    wheels = tmp_path / "wheels"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", str(root), "--no-deps", "-q", "-w", str(wheels)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    (wheel,) = wheels.glob("feaso_jax-*.whl")
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    fresh_site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                     capture_output=True, text=True, check=True).stdout.strip())
    deps = [p for p in {*site.getsitepackages(), sysconfig.get_paths()["purelib"]} if Path(p).is_dir()]
    (fresh_site / "borrowed_deps.pth").write_text("\n".join(deps) + "\n")
    r = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    away = tmp_path / "elsewhere"
    away.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*args):
        return subprocess.run([str(venv / "bin" / "feaso"), *args], capture_output=True, text=True, cwd=away, env=env, timeout=600)

    where = subprocess.run([str(py), "-c", "import feaso_jax; print(feaso_jax.__file__)"], capture_output=True, text=True, cwd=away, env=env)
    assert where.stdout.strip().startswith(str(fresh_site)), where
    m = run("match", "--matches", "2", "--seconds", "5", "--json")
    assert m.returncode == 0, m.stderr
    assert len(json.loads(m.stdout)["per_match"]) == 2
    w = run("match", "--home", "examples/wall_team.py:WALL", "--opponent", "examples/heldout_teams.py:LONGBALL",
            "--matches", "2", "--seconds", "5")  # the docs' example teams, from the wheel
    assert w.returncode == 0, w.stderr
    import zipfile

    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.endswith(".dist-info/licenses/LICENSE") or n.endswith(".dist-info/LICENSE") for n in names), names
    assert "feaso_jax/examples/evosax_loop.py" in names and "feaso_jax/examples/sample-match.log.gz" in names
    sample = subprocess.run([str(venv / "bin" / "feaso"), "score", str(fresh_site / "feaso_jax" / "examples" / "sample-match.log.gz"),
                             "--json"], capture_output=True, text=True, cwd=away, env=env, timeout=600)
    assert sample.returncode == 0 and json.loads(sample.stdout)["counted_seconds"] > 0, sample.stderr  # a log to try feaso score on
    f = run("formation", "--home", "robust-direct", "--out", "f.png")
    assert f.returncode == 0 and (away / "f.png").read_bytes()[:4] == b"\x89PNG", f.stderr
    e = run("evolve", "--config", "paper", "--set", "ea.parents=3", "--out", "never")
    assert e.returncode == 2 and "paper.toml" in e.stderr and "ea.parents: r must be even" in e.stderr, e.stderr
    sets = ["ea.generations=2", "ea.population=4", "ea.parents=2", "ea.random_injections=1", "evaluation.replicas=1",
            "evaluation.match_seconds=5"]
    ev = run("evolve", "--out", "run", *(a for x in sets for a in ("--set", x)))
    assert ev.returncode == 0, ev.stderr
    assert json.loads((away / "run" / "best.json").read_text())["team"] == "koalas"
    assert len((away / "run" / "history.csv").read_text().splitlines()) == 1 + 3
    assert run("--version").stdout.strip() == f"feaso {wheel.name.split('-')[1]}"


def test_dependencies_are_ranges_and_the_constraints_pin_a_combination_inside_them():
    """pyproject.toml asks for ranges (the package installs beside other JAX projects);
    constraints.txt pins the combination this suite proves, each pin inside its range, and it is
    the combination installed here."""
    import tomllib
    from importlib.metadata import version

    from packaging.requirements import Requirement

    project = tomllib.loads(open("pyproject.toml", "rb").read().decode())["project"]
    extras = project["optional-dependencies"]
    wanted = {Requirement(r).name: Requirement(r) for r in project["dependencies"] + extras["mjx"] + extras["cmaes"] + extras["plots"]}
    assert not [r for r in wanted.values() if any(s.operator == "==" for s in r.specifier)]
    pins = [Requirement(line) for line in open("constraints.txt").read().splitlines() if line and not line.startswith("#")]
    assert {p.name for p in pins} <= set(wanted) and len(pins) >= 5
    for p in pins:
        (pinned,) = [s.version for s in p.specifier]
        assert wanted[p.name].specifier.contains(pinned), (p, wanted[p.name])
        assert version(p.name) == pinned, f"{p.name} {version(p.name)} is installed, constraints.txt pins {pinned}"


def test_mjx_physics_without_mujoco_mjx_installed_names_the_extra():
    code = ("import sys; sys.modules['mujoco.mjx'] = None\n"
            "from feaso_jax.engine import physics\n"
            "from feaso_jax.errors import UserError\n"
            "try:\n    physics._mjx()\nexcept UserError as e:\n    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=120)
    assert r.returncode == 0 and "pip install 'feaso_jax[mjx]'" in r.stdout, r.stdout + r.stderr


def test_cmaes_without_evosax_installed_names_the_extra():
    """evosax is the ``cmaes`` extra: without it a config that needs CMA-ES (the optimizer or the
    adversary) is one line naming the extra, and every other config reads as before."""
    code = ("import sys; sys.modules['evosax'] = None\n"
            "from feaso_jax import config\n"
            "base = {'ea': {'generations': 1}, 'evaluation': {'opponents': ['direct']}}\n"
            "assert config.from_dict(base)\n"
            "for extra in ({'ea': {'generations': 1, 'algorithm': 'cmaes'}}, {'adversary': {'population': 4}}):\n"
            "    try:\n        config.from_dict({**base, **extra})\n    except config.ConfigError as e:\n        print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=120)
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and len(lines) == 2, r.stdout + r.stderr
    assert "ea.algorithm: CMA-ES" in lines[0] and "adversary.population: CMA-ES" in lines[1]
    assert all("pip install 'feaso_jax[cmaes]'" in line for line in lines)


def test_without_matplotlib_figures_are_skipped_or_one_line(tmp_path):
    """matplotlib is the ``plots`` extra: without it a run writes its results and no figures
    (one warning), and ``feaso formation``, whose product is a figure, is one line naming the
    extra."""
    code = ("import sys; sys.modules['matplotlib'] = None\n"
            "from feaso_jax.cli import main\n"
            "sets = ['ea.generations=1', 'ea.population=2', 'ea.parents=2', 'ea.random_injections=1', 'evaluation.replicas=1',"
            " 'evaluation.match_seconds=5']\n"
            "print('evolve', main(['evolve', '--out', sys.argv[1] + '/run', *[a for s in sets for a in ('--set', s)]]))\n"
            "print('formation', main(['formation', '--out', sys.argv[1] + '/f.png']))\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, env=ENV, timeout=600)
    assert "evolve 0" in r.stdout and "formation 2" in r.stdout, r.stdout + r.stderr
    assert (tmp_path / "run" / "best.json").exists() and not list((tmp_path / "run").glob("plots/*.png"))
    assert r.stderr.count("no figures written: figures need matplotlib") == 1, r.stderr
    assert "feaso formation: error: figures need matplotlib, which is not installed: pip install 'feaso_jax[plots]'" in r.stderr
    assert not (tmp_path / "f.png").exists()


@pytest.mark.slow
def test_the_wheel_installs_beside_another_jax_package_at_its_newest(tmp_path):
    """From the package index (network): the wheel with its cmaes extra in a fresh virtual
    environment beside equinox at its newest version, letting pip choose every dependency inside
    our ranges; the API example of docs/api.md and examples/evosax_loop.py run there."""
    from pathlib import Path

    root = Path(__file__).parents[1]
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(root), "--no-deps", "-q", "-w", str(tmp_path)], check=True, timeout=600)
    (wheel,) = tmp_path.glob("feaso_jax-*.whl")
    venv = tmp_path / "beside"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", f"{wheel}[cmaes]", "equinox"], capture_output=True,
                         text=True, timeout=1800)
    assert pip.returncode == 0, pip.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    api = ("import equinox, feaso_jax, jax\nfeaso_jax.configure_cpu()\n"
           "s = feaso_jax.play('base', 'direct', 4, 20.0, 0)\nprint(equinox.__version__, jax.__version__, s['goals_against'].shape)\n")
    r = subprocess.run([str(venv / "bin" / "python"), "-c", api], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)
    assert r.returncode == 0 and r.stdout.strip().endswith("(4,)"), r.stderr
    r = subprocess.run([str(venv / "bin" / "python"), str(root / "examples" / "evosax_loop.py"), "2", "8", "2", "20"],
                       capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)
    assert r.returncode == 0 and "best margin over KKBase" in r.stdout, r.stderr
