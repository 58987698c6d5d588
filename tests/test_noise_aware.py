"""Noise-aware evolution (issue 16): pooled estimates, common random numbers, re-evaluated
survivors, CMA-ES, and the final race on fresh matches, through real rollouts and processes."""

import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import ENV

from feaso_jax import config
from feaso_jax.ea import ga
from feaso_jax.ea.estimates import Estimates
from feaso_jax.engine.stats import FitnessParams, pfem_aggregate
from feaso_jax.evaluation.pfem import make_arena, match_fitness, match_inputs, play
from feaso_jax.evolution.generation import Run, advance
from feaso_jax.evolution.step import optimizer_of
from feaso_jax.studies import race
from feaso_jax.teams.home import KKBASE, LOWER, UPPER
from feaso_jax.teams.strategy import load_strategy


def test_estimates_pool_matches_exactly():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(4, 2, 3)), rng.normal(size=(4, 2, 5))
    pooled = Estimates.of(a).merge(Estimates.of(b))
    both = np.concatenate([a, b], axis=-1)
    np.testing.assert_allclose(pooled.mean(), both.mean(-1).mean(-1), rtol=1e-5)
    np.testing.assert_allclose(pooled.score("pfem"), np.asarray(pfem_aggregate(jnp.asarray(both), axis=-1)).mean(-1), rtol=1e-4, atol=1e-5)
    se = np.sqrt((both.var(-1, ddof=1) / 8).sum(-1)) / 2
    np.testing.assert_allclose(pooled.stderr(), se, rtol=1e-4)
    # one generation's p replicas: exactly the paper's PFEM
    np.testing.assert_allclose(Estimates.of(a).score("pfem"), np.asarray(pfem_aggregate(jnp.asarray(a), axis=-1)).mean(-1), rtol=1e-4, atol=1e-5)


def test_common_keys_give_every_candidate_the_same_matches(engine):
    ev = config.EvaluationConfig(opponents=("direct",), replicas=2, match_seconds=10.0, common_keys=True)
    x = jnp.stack([KKBASE, KKBASE.at[6].set(9.0), KKBASE])
    _, _, keys = match_inputs(ev, 5, 1, x)
    keys = np.asarray(keys).reshape(3, 2, 2)
    assert (keys == keys[0]).all() and not (keys[0, 0] == keys[0, 1]).all()
    f = np.asarray(match_fitness(ev, play(make_arena(engine, ev), *match_inputs(ev, 5, 1, x)), 3))
    np.testing.assert_array_equal(f[0], f[2])  # the same strategy on the same keys: the same matches
    private = np.asarray(match_inputs(config.EvaluationConfig(opponents=("direct",), replicas=2), 5, 1, x)[2]).reshape(3, 2, 2)
    assert not (private[0] == private[2]).all()


def test_reevaluated_survivors_pool_every_match_they_played(engine):
    cfg = config.Config(
        ea=config.EAConfig(generations=3, population=4, parents=2, random_injections=1, reevaluate=True),
        evaluation=config.EvaluationConfig(replicas=2, match_seconds=10.0, common_keys=True, aggregate="mean"),
    )
    assert ga.candidates_per_generation(optimizer_of(cfg)[1]) == 2 + 1 + 4
    run, arena = Run(cfg, seed=2), make_arena(engine, cfg.evaluation)
    for _ in range(4):
        advance([run], arena)
    s = jax.device_get(run.state)
    counts = s.estimates.count[:, 0]
    # survivors (first n_size - n_rand) have played 2 matches a generation since they entered;
    # the random injection of the last generation has played its first 2
    assert counts[-1] == 2 and (counts[:3] >= 2).all() and counts.max() > 2 and (counts % 2 == 0).all()
    np.testing.assert_allclose(s.fitness, np.asarray(Estimates(**vars(s.estimates)).mean()), rtol=1e-6)
    assert np.all(np.diff(s.fitness[:3]) <= 0)  # survivors ranked by their pooled mean


def test_cmaes_stays_in_the_box_and_moves(engine):
    cfg = config.Config(
        ea=config.EAConfig(algorithm="cmaes", generations=2),
        evaluation=config.EvaluationConfig(replicas=1, match_seconds=10.0),
        cmaes=config.CMAESConfig(population=6, sigma=0.5),
    )
    run, arena = Run(cfg, seed=0), make_arena(engine, cfg.evaluation)
    for _ in range(3):
        advance([run], arena)
    s = jax.device_get(run.state)
    assert int(s.generation) == 2 and s.population.shape == (6, 9)
    assert (s.population >= np.asarray(LOWER) - 1e-6).all() and (s.population <= np.asarray(UPPER) + 1e-6).all()
    assert s.history.matches.tolist() == [7, 13, 19]
    from feaso_jax.ea import cmaes

    assert not np.allclose(np.asarray(cmaes.centre(optimizer_of(cfg)[1], run.state)), np.asarray(KKBASE))


def test_race_schedule_and_a_tie_goes_to_kkbase(engine):
    rc = config.RaceConfig(matches=2, eta=2, confirm_matches=4)
    assert race.rounds_of(5, rc) == [(5, 2), (3, 4), (2, 8), (1, 16)]
    ev = config.EvaluationConfig(opponents=("direct",), match_seconds=10.0)
    strategies = np.stack([np.asarray(KKBASE)] * 2 + [np.asarray(KKBASE.at[0].set(2.0))])
    result = race.race(make_arena(engine, ev), strategies, ["KKBase", "copy", "forward"], rc, 0, FitnessParams())
    # a copy of KKBase plays KKBase's very matches (common keys), so it can only tie, and ties
    # keep the earlier contestant: KKBase
    r0 = {c["name"]: c for c in result["rounds"][0]["contestants"]}
    assert r0["KKBase"]["fitness"] == r0["copy"]["fitness"]
    assert result["winner"]["is_kkbase"] or result["winner"]["name"] == "forward"
    assert result["matches_played"] == 3 * 2 + 2 * 4 + 2 * 4
    assert result["confirmation"]["fitness"]["winner"]["n"] == 4
    md = race.markdown(result)
    assert "Confirmation on 4 fresh matches" in md and "Round 1" in md


def test_a_stopped_race_goes_on_from_its_last_round(engine, tmp_path):
    """A race killed in its third round, then started again on its progress file, plays only
    the rounds left and gives the uninterrupted race's answer, bit for bit; a progress file of
    another race is not taken, an unreadable one is a warning."""
    rc = config.RaceConfig(matches=2, eta=2, confirm_matches=4)
    arena = make_arena(engine, config.EvaluationConfig(opponents=("direct",), match_seconds=10.0))
    strategies = np.stack([np.asarray(KKBASE), np.asarray(KKBASE.at[0].set(2.0)), np.asarray(KKBASE.at[3].set(3.0))])
    names = ["KKBase", "a", "b"]
    whole = race.race(arena, strategies, names, rc, 0, FitnessParams())

    class Killed(Exception):
        pass

    def kill_in_round_2(r, n, m):
        if r == 2:
            raise Killed

    progress = tmp_path / "race-progress.json"
    with pytest.raises(Killed):
        race.race(arena, strategies, names, rc, 0, FitnessParams(), on_round=kill_in_round_2, progress=progress)
    assert len(json.loads(progress.read_text())["rounds"]) == 2
    rounds = []
    again = race.race(arena, strategies, names, rc, 0, FitnessParams(), on_round=lambda r, n, m: rounds.append(r), progress=progress)
    same = lambda a, b: json.dumps(a) == json.dumps(b)  # noqa: E731 (NaN p-values of 0-goal ties compare as text)
    assert rounds == [2] and same(again, whole)
    assert same(race.race(arena, strategies, names, rc, 0, FitnessParams(), on_round=lambda *a: rounds.append(a), progress=progress), whole)
    assert rounds == [2]  # the ended race's result, nothing played
    other = race.race(arena, strategies, names, rc, 1, FitnessParams(), on_round=lambda r, n, m: rounds.append(r), progress=progress)
    assert rounds == [2, 0, 1, 2] and other["seed"] == 1
    progress.write_text("{not json")
    with pytest.warns(UserWarning, match="unreadable.*the race starts again"):
        assert same(race.race(arena, strategies, names, rc, 1, FitnessParams(), progress=progress), other)


def test_robust_evolve_races_its_best_and_resumes_the_race(tmp_path):
    """A CMA-ES run with a final race, as a process; --resume of the finished run plays the race
    again from its checkpoint and writes the same answer (a crash during the race loses nothing)."""
    cfg = tmp_path / "robust.toml"
    cfg.write_text("""
[ea]
algorithm = "cmaes"
generations = 2
[evaluation]
opponents = ["direct"]
replicas = 2
match_seconds = 10.0
common_keys = true
aggregate = "mean"
[cmaes]
population = 4
[race]
candidates = 4
matches = 2
eta = 2
confirm_matches = 4
""")
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "feaso_jax", "evolve", "--config", str(cfg), "--out", str(out), "--log-json"]
    r = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=900)
    assert r.returncode == 0, r.stderr
    lines = [json.loads(l) for l in r.stdout.splitlines()]  # --log-json: stdout is JSON lines only
    assert "race" in lines[-2] and lines[-1]["done"]["run_dir"] == str(out) and "race: winner" in r.stderr
    first = json.loads((out / "race.json").read_text())
    names = [c["name"] for c in first["rounds"][0]["contestants"]]
    assert len(names) == 4 and "KKBase" in names and any(n.startswith("mean after generation 2") for n in names)
    np.testing.assert_allclose(load_strategy(out / "best.json").x, first["winner"]["strategy"], rtol=1e-6)
    assert (out / "race.md").exists() and (out / "plots" / "bsf_asf.png").exists()
    (out / "race.json").unlink()  # as if the process died during the race
    r2 = subprocess.run([sys.executable, "-m", "feaso_jax", "evolve", "--resume", str(out)], capture_output=True, text=True, env=ENV, timeout=900)
    assert r2.returncode == 0, r2.stderr
    assert json.loads((out / "race.json").read_text()) == first


@pytest.mark.parametrize("bad, message", [
    ("[race]\ncandidates = -1", "race.candidates"),
    ("[race]\neta = 1", "race.eta"),
    ("[race]\nfront_aim = \"possession\"", "race.front_aim: must be one of goals_against"),
    ("[race]\nreplace_start_p = 0.0", "race.replace_start_p: must be in"),
    ("[evaluation]\naggregate = \"median\"", "evaluation.aggregate"),
    ("[evaluation]\ncommon_keys = 1", "expected true or false"),
    ("[cmaes]\nsigma = 2.0", "cmaes.sigma"),
    ("[ea]\nalgorithm = \"nsga\"", "ea.algorithm"),
])
def test_bad_noise_settings_are_one_line_errors(bad, message):
    import tomllib

    with pytest.raises(config.ConfigError, match=message):
        config.from_dict(tomllib.loads(bad), "x.toml")
