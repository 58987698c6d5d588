"""Teams from the user's own files (issue 17): ``PATH.py:NAME`` as home, as away, as the EA's
opponent, and one line for each kind of bad team file."""

import contextlib
import io
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pytest
from conftest import ENV

from feaso_jax import config
from feaso_jax.engine import phases, rollout
from feaso_jax.engine.policy import TeamObservation
from feaso_jax.evaluation.pfem import make_arena
from feaso_jax.evolution.generation import Run, advance

EXAMPLE = Path(__file__).parents[1] / "examples" / "wall_team.py"


@pytest.fixture(scope="module")
def wall(tmp_path_factory):
    """The example team copied outside the repository."""
    path = tmp_path_factory.mktemp("user") / "my_team.py"
    shutil.copy(EXAMPLE, path)
    return f"{path}:WALL"


def test_the_example_observation_has_the_engines_shapes(engine):
    real = phases.observe(rollout.init(engine, jax.random.PRNGKey(0)), True)
    shape = lambda o: jax.tree.map(lambda a: (a.shape, a.dtype), o)
    assert shape(TeamObservation.example()) == shape(real)


def test_a_team_file_plays_home_and_away(wall):
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "match", "--home", wall, "--opponent", wall, "--matches", "2",
                        "--seconds", "20", "--json"], capture_output=True, text=True, env=ENV, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["home"] == wall and out["opponent"] == wall and len(out["per_match"]) == 2
    assert 0.2 < out["mean"]["possession_home"] < 0.8  # the same team on both sides


def test_the_ea_evolves_against_a_team_file(engine, wall):
    cfg = config.from_dict({"ea": {"generations": 1, "population": 4, "parents": 2, "random_injections": 1},
                            "evaluation": {"opponents": [wall, "direct"], "replicas": 1, "match_seconds": 10.0}}, "x.toml")
    run = Run(cfg, seed=0)
    arena = make_arena(engine, cfg.evaluation)
    advance([run], arena)
    advance([run], arena)
    assert int(run.state.generation) == 1 and np.isfinite(np.asarray(run.state.fitness)).all()


def test_the_ea_evolves_a_home_team_of_three_parameters(wall, tmp_path):
    """A team file that declares a strategy space is evolved with the same machinery: its
    best.json names the team and holds its three parameters, and the formation plot reads it."""
    run = tmp_path / "run"
    sets = ["evaluation.home=" + wall, "ea.generations=2", "ea.population=4", "ea.parents=2", "ea.random_injections=1",
            "evaluation.replicas=1", "evaluation.match_seconds=5"]
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "evolve", "--out", str(run), *(a for s in sets for a in ("--set", s))],
                       capture_output=True, text=True, env=ENV, timeout=900)
    assert r.returncode == 0, r.stderr
    best = json.loads((run / "best.json").read_text())
    assert best["team"] == wall and set(best) == {"team", "line_depth", "line_slide", "shadow_gap"}
    from feaso_jax.teams import get_team
    from feaso_jax.teams.strategy import load_strategy

    space = get_team(wall).space
    x = load_strategy(run / "best.json").x
    assert x.shape == (3,) and np.all(x >= space.lo) and np.all(x <= space.hi)
    assert len((run / "history.csv").read_text().splitlines()) == 1 + 3  # header, generations 0, 1, 2
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "formation", "--home", str(run / "best.json"), "--out", str(tmp_path / "f.png")],
                       capture_output=True, text=True, env=ENV, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_a_home_team_without_a_strategy_space_is_a_config_error():
    with pytest.raises(config.ConfigError, match="evaluation.home: team 'direct' declares no strategy space"):
        config.from_dict({"evaluation": {"home": "direct"}}, "x.toml")


BAD = {
    "raises": ("raise RuntimeError('broken on purpose')\n", "WALL", "does not import: RuntimeError: broken on purpose"),
    "syntax": ("def (:\n", "WALL", "does not import: SyntaxError"),
    "missing name": ("from feaso_jax.teams.scripted import STATUE\n", "WALL", "defines no 'WALL' (its teams: STATUE)"),
    "not a team": ("WALL = 3\n", "WALL", "WALL is a int, not a feaso_jax Team"),
    "fails to trace": ("from feaso_jax.engine.policy import Team\nWALL = Team('w', 'd', lambda p, o, k: o.nothing)\n", "WALL",
                       "its policy fails to trace with the engine's shapes: AttributeError"),
    "wrong shapes": ("import jax.numpy as jnp\nfrom feaso_jax.engine.policy import Team, TeamAction\n"
                     "WALL = Team('w', 'd', lambda p, o, k: TeamAction(jnp.zeros((10, 2)), jnp.zeros(11, bool), jnp.zeros((11, 2))))\n",
                     "WALL", "its policy must return TeamAction(target float32[11, 2]"),
    "bad space": ("from feaso_jax.engine.policy import StrategySpace\nS = StrategySpace(('a', 'b'), (0, 0), (1, 1), (2, 0))\n", "S",
                  "does not import: ValueError: strategy parameter 'a': needs finite lower < upper and the seed within them"),
    "params not of its space": ("import jax.numpy as jnp\nfrom feaso_jax.engine.policy import StrategySpace\n"
                                "from feaso_jax.teams.scripted import STATUE\nimport dataclasses\n"
                                "WALL = dataclasses.replace(STATUE, default_params=jnp.zeros(2), space=StrategySpace(('a',), (0,), (1,), (0,)))\n",
                                "WALL", "its default_params must be a vector of its 1 strategy parameters, got shape (2,)"),
    "exits": ("import sys\nsys.exit(0)\n", "WALL", "does not import: it calls sys.exit(0) while importing"),
    "raises a BaseException": ("class Boom(BaseException):\n    pass\nraise Boom('out of band')\n", "WALL",
                               "does not import: Boom: out of band"),
    "returns nan": ("import jax.numpy as jnp\nfrom feaso_jax.engine.policy import Team, TeamAction\n"
                    "WALL = Team('w', 'd', lambda p, o, k: TeamAction(o.own_pos / 0.0, jnp.zeros(11, bool), o.own_pos))\n",
                    "WALL", "its policy returns a non-finite target (nan or inf) at the kick-off"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_team_files_are_one_line(case, tmp_path):
    from feaso_jax.cli import main

    source, name, message = BAD[case]
    path = tmp_path / "team.py"
    path.write_text(source)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as e:
        main(["match", "--opponent", f"{path}:{name}", "--matches", "2"])
    assert e.value.code == 2
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path) in lines[0], err.getvalue()


def test_a_team_file_that_never_finishes_importing_is_one_line(tmp_path, monkeypatch):
    from feaso_jax.teams import from_file

    monkeypatch.setattr(from_file, "IMPORT_SECONDS", 1.0)
    path = tmp_path / "slow.py"
    path.write_text("import time\ntime.sleep(600)\n")
    t0 = time.monotonic()
    with pytest.raises(from_file.TeamFileError, match="does not import within 1 s"):
        from_file.load_team(f"{path}:WALL")
    assert time.monotonic() - t0 < 30


def test_a_missing_team_file_in_a_config_is_a_config_error(tmp_path):
    with pytest.raises(config.ConfigError, match="nowhere.py: no such team file"):
        config.from_dict({"ea": {"generations": 1}, "evaluation": {"opponents": [f"{tmp_path}/nowhere.py:T"]}}, "x.toml")


def test_a_policy_that_turns_non_finite_mid_match_is_counted_and_a_warning(tmp_path):
    """A team file that passes the kick-off check and returns NaN targets after 5 s: its
    players stand still from then on, every such decision step is counted in the match's
    statistics, and ``feaso match`` says so on stderr (its numbers are not football)."""
    from feaso_jax.cli import main

    path = tmp_path / "late_nan.py"
    path.write_text("import jax.numpy as jnp\nfrom feaso_jax.engine.policy import Team, TeamAction\n"
                    "def act(p, o, k):\n"
                    "    late = jnp.where(o.time > 5.0, jnp.nan, 0.0)\n"
                    "    return TeamAction(o.own_pos + late, jnp.zeros(11, bool), o.own_pos)\n"
                    "LATE = Team('late', 'NaN after 5 s', act)\n")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        main(["match", "--opponent", f"{path}:LATE", "--matches", "2", "--seconds", "10", "--json"])
    rows = json.loads(out.getvalue())["per_match"]
    assert len(rows) == 2
    for row in rows:
        assert row["invalid_decisions"]["home"] == 0
        assert 40 <= row["invalid_decisions"]["opponent"] <= 55  # the steps after 5 s of 10 (0.1 s each)
    warning = err.getvalue()
    assert f"the opponent {path}:LATE: its policy gave non-finite targets or aims in" in warning
    assert "decision steps of 2 of 2 matches, where its players stood still" in warning and "the home team" not in warning
