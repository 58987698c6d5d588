"""The attack-style space (``teams.styles``), style files as teams, mixtures that carry a style
per match, evolution against fresh styles and the generalisation benchmark: real matches."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from feaso_jax import config
from feaso_jax.ea.estimates import Estimates, aggregate_means
from feaso_jax.engine import rollout
from feaso_jax.engine.policy import mixture
from feaso_jax.engine.stats import FitnessParams, fitness
from feaso_jax.evaluation import pfem
from feaso_jax.studies import generalisation
from feaso_jax.teams import get_team, home_side, names_team
from feaso_jax.teams.strategy import StrategyFileError, strategy_team
from feaso_jax.teams.styles import IMITATIONS, SPACE, STYLES, imitation


def _style_file(tmp_path, name, values):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"team": "styles", **values}))
    return str(path)


def _play(engine, away, away_params, n=16, seconds=20.0, seed=3):
    keys = rollout.match_keys(seed, jnp.arange(n))
    home, hp = home_side("base", keys)
    return jax.device_get(rollout.play_matches(engine, home, away, hp, away_params, keys, seconds))


def test_the_space_has_eight_or_more_dimensions_and_every_imitation_is_inside_it():
    assert SPACE.dim >= 8 and set(IMITATIONS) == {"direct", "swarm", "wings", "passing", "champion"}
    for name in IMITATIONS:
        x = np.asarray(imitation(name))
        assert np.all(x >= np.asarray(SPACE.lo)) and np.all(x <= np.asarray(SPACE.hi)), name
    assert np.array_equal(np.asarray(imitation("direct")), np.asarray(SPACE.x_seed))


def test_skills_are_dimensions_of_the_style():
    speed, noise = STYLES.skill(imitation("wings"))
    assert float(speed) == pytest.approx(1.5) and float(noise) == pytest.approx(0.3)


def test_a_style_file_is_a_team_and_plays_what_the_style_space_plays(engine, tmp_path):
    """A style file names a fixed team (no space, the same object while the file is unchanged);
    its matches are bit-identical to the style space's with that vector, and a mixture of a
    built-in and the space plays each member exactly as it plays alone."""
    path = _style_file(tmp_path, "wingy", IMITATIONS["wings"])
    team = get_team(path)
    assert names_team(path) and team.space is None and team is get_team(path) and team.name == path
    n = 16
    alone = _play(engine, team, ())
    x = jnp.broadcast_to(imitation("wings"), (n, SPACE.dim))
    spaced = _play(engine, STYLES, x)
    mixed = _play(engine, mixture([get_team("direct")], STYLES), (jnp.ones(n, jnp.int32), x))
    direct_mixed = _play(engine, mixture([get_team("direct")], STYLES), (jnp.zeros(n, jnp.int32), jnp.zeros((n, SPACE.dim))))
    direct = _play(engine, get_team("direct"), ())
    file_mixed = _play(engine, mixture([get_team("direct"), team]), jnp.ones(n, jnp.int32))  # its skills from its file
    for a, b in ((alone, spaced), (spaced, mixed), (direct, direct_mixed), (alone, file_mixed)):
        jax.tree.map(np.testing.assert_array_equal, a, b)
    assert not np.array_equal(alone.goals, direct.goals) or not np.array_equal(alone.kicks, direct.kicks)


def test_a_style_file_outside_the_box_is_one_line(tmp_path):
    path = _style_file(tmp_path, "bad", {**IMITATIONS["direct"], "speed": 3.0})
    with pytest.raises(StrategyFileError, match="'speed': 3.0 is outside the bounds"):
        strategy_team(path)


def test_style_dimensions_change_the_football(engine):
    """The passing dimension: the same style with passing = 1 passes more than with passing = 0
    (the ball moves between teammates more often) on the same keys."""
    n, d = 16, SPACE.names.index("passing")
    carry = jnp.broadcast_to(imitation("direct"), (n, SPACE.dim))
    passes = carry.at[:, d].set(1.0)
    a, b = _play(engine, STYLES, carry, seconds=60.0), _play(engine, STYLES, passes, seconds=60.0)
    assert b.passes[:, 1].mean() > 1.2 * a.passes[:, 1].mean()


def _cfg(**evaluation):
    return config.from_dict({"ea": {"generations": 2, "population": 4, "parents": 2, "random_injections": 1},
                             "evaluation": {"opponents": ["direct", "wings"], "replicas": 2, **evaluation}})


def test_fresh_styles_are_common_to_a_generation_and_new_every_generation():
    cfg = _cfg(styles=3, common_keys=False)
    cands = jnp.tile(jnp.asarray(SPACE.x_seed[:0].tolist() + [9.0, 9.0, 4.0, 4.0, 3.0, 3.0, 3.0, 3.0, 3.0]), (4, 1))
    _, (index, vectors), keys = pfem.match_inputs(cfg.evaluation, np.int32(7), 1, cands)
    index, vectors = np.asarray(index).reshape(4, 5, 2), np.asarray(vectors).reshape(4, 5, 2, SPACE.dim)
    assert np.array_equal(index[0, :, 0], [0, 1, 2, 2, 2])
    assert np.all(vectors[:, :2] == 0)  # the named opponents carry no style
    assert np.all(vectors[:, 2:] == vectors[:1, 2:, :1])  # every candidate and replica plays the column's style
    assert len({vectors[0, c, 0].tobytes() for c in range(2, 5)}) == 3  # three different styles
    _, (_, later), _ = pfem.match_inputs(cfg.evaluation, np.int32(7), 2, cands)
    assert not np.array_equal(np.asarray(later).reshape(4, 5, 2, -1)[0, 2:], vectors[0, 2:])
    assert pfem.matches_per_candidate(cfg.evaluation) == 10
    lo, hi = np.asarray(SPACE.lo), np.asarray(SPACE.hi)
    assert np.all(vectors[0, 2:, 0] >= lo) and np.all(vectors[0, 2:, 0] <= hi)


def test_the_tail_aggregate_blends_the_mean_with_the_worst_named_opponents():
    # two candidates, columns: 3 named opponents then 2 styles; one match each
    f = jnp.array([[[1.0], [0.2], [0.8], [0.0], [0.0]], [[0.6], [0.5], [0.6], [0.0], [0.0]]])
    est = Estimates.of(f)
    score = np.asarray(est.score("tail", named=3, tail_fraction=0.34, tail_weight=0.5))
    mean = np.asarray(est.mean())
    # the worst 2 of 3 named: (0.2, 0.8) and (0.5, 0.6)
    np.testing.assert_allclose(score, 0.5 * mean + 0.5 * np.array([0.5, 0.55]), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(est.score("tail", named=3, tail_weight=0.0)), mean, rtol=1e-6)
    with pytest.raises(config.ConfigError, match="evaluation.tail_weight"):
        _cfg(aggregate="tail", tail_weight=1.5)


def test_a_tail_counted_from_the_seed_picks_where_a_candidate_gains_least_over_kkbase():
    """Absolute fitness puts opponent 0 in the tail of both candidates; counted from the seed's
    fitness against each (0, 0.2, 0.5) the tail is where each gains least: opponent 1 for the
    first candidate (0.2 - 0.2), opponent 0 for the second (0.15 - 0)."""
    means = jnp.array([[0.1, 0.2, 0.9], [0.15, 0.9, 0.5]])
    reference = jnp.array([0.0, 0.2, 0.5])
    absolute = aggregate_means(means, "tail", named=3, tail_fraction=0.3, tail_weight=1.0)
    np.testing.assert_allclose(absolute, [0.1, 0.15], rtol=1e-6)
    relative = aggregate_means(means - reference, "tail", named=3, tail_fraction=0.3, tail_weight=1.0)
    np.testing.assert_allclose(relative, [0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(aggregate_means(means, "mean"), means.mean(-1), rtol=1e-6)


def test_the_seed_reference_is_kkbases_own_fitness_and_shifts_only_the_named_columns(engine):
    """``seed_reference`` is X_seed's mean fitness per match over its own keys (replayed by hand
    here), and ``match_fitness`` subtracts it from the named opponents' columns alone."""
    cfg = _cfg(styles=1, aggregate="tail", tail_reference="seed", reference_matches=4, match_seconds=20.0)
    arena = pfem.make_arena(engine, cfg.evaluation)
    assert arena.reference.shape == (2,)
    keys = rollout.match_keys(0, pfem.REFERENCE_STREAM, 0, jnp.repeat(jnp.arange(2), 4), jnp.tile(jnp.arange(4), 2))
    home = jnp.broadcast_to(arena.home.space.x_seed, (8, arena.home.space.dim))
    stats = pfem.play(arena, home, arena.away(jnp.repeat(jnp.arange(2), 4), keys), keys)
    by_hand = np.asarray(fitness(stats, FitnessParams(cfg.evaluation.penalty_fraction))).reshape(2, 4).mean(-1)
    np.testing.assert_allclose(arena.reference, by_hand, rtol=1e-6)
    cands = jnp.broadcast_to(arena.home.space.x_seed, (2, arena.home.space.dim))
    stats = pfem.play(arena, *pfem.match_inputs(cfg.evaluation, np.int32(1), 0, cands))
    raw = np.asarray(pfem.match_fitness(cfg.evaluation, stats, 2))
    counted = np.asarray(pfem.match_fitness(cfg.evaluation, stats, 2, arena.reference))
    np.testing.assert_allclose(raw[:, :2] - counted[:, :2], np.broadcast_to(arena.reference[None, :, None], (2, 2, 2)), rtol=1e-5)
    np.testing.assert_array_equal(raw[:, 2:], counted[:, 2:])  # the style column is not counted from anything
    with pytest.raises(config.ConfigError, match='"seed" needs evaluation.aggregate = "tail"'):
        _cfg(tail_reference="seed")


def test_benchmark_styles_are_a_stream_of_their_own_and_prefix_stable():
    a, b = generalisation.draw_styles(0, 4), generalisation.draw_styles(0, 9)
    assert np.array_equal(a, b[:4]) and not np.array_equal(a, generalisation.draw_styles(1, 4))


def test_generalisation_summary_counts_styles_worse_and_better():
    """Synthetic per-match samples: style 0 the strategy concedes 1 more every match (worse),
    style 1 one fewer (better), style 2 the same."""
    rng = np.random.default_rng(0)
    m = 40
    base = rng.poisson(1.0, (3, m)).astype(float) + 1.0
    evolved = base + np.array([[1.0], [-1.0], [0.0]]) + np.where(rng.random((3, m)) < 0.1, 1.0, 0.0) * np.array([[1], [0], [0]])
    def measures(against):
        return {"goals_against": against, "goals_for": base * 0, "goal_difference": -against,
                "points": np.where(against > 0, 0.0, 1.0), "fitness": -against}

    s = {"KKBase": measures(base), "KKEvolved": measures(evolved)}
    styles = generalisation.draw_styles(0, 3)
    out = generalisation.summarise(styles, s, 0.95, 0.05)
    assert [r["verdict"] for r in out["per_style"]] == ["worse", "better", "no difference"]
    assert out["share_worse"] == pytest.approx(1 / 3) and out["share_better"] == pytest.approx(1 / 3)
    assert out["worst"]["largest_loss"]["style"] == 0
    assert out["worst"]["evolved"]["goals_against"] == pytest.approx(evolved.mean(-1).max())
    assert "concedes significantly more" in generalisation.markdown(out, 0.05)


def test_feaso_benchmark_against_fresh_styles_writes_its_section_csv_and_plot(tmp_path):
    import csv
    import os
    import subprocess
    import sys

    from feaso_jax.teams.strategy import save_strategy

    strategy = tmp_path / "s.json"
    save_strategy(strategy, np.array([9.0, 9.0, 2.0, 2.0, 3.0, 3.0, 5.0, 3.0, 3.0], np.float32))
    out = tmp_path / "bench"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "benchmark", "--strategy", str(strategy), "--opponents", "direct",
                        "--matches", "2", "--seconds", "20", "--styles", "3", "--style-matches", "4", "--out", str(out)],
                       capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "benchmark.json").read_text())
    g = result["generalisation"]
    assert g["styles"] == 3 and g["matches_per_style"] == 4 and len(g["per_style"]) == 3
    assert g["overall"]["goals_against"]["paired"]["p"] is not None and set(g["dimension_correlation"]) == set(SPACE.names)
    assert result["config"]["styles"] == 3 and "style_samples" not in result
    with open(out / "styles.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(x["style"]) for x in rows] == [0, 1, 2] and set(SPACE.names) <= set(rows[0])
    np.testing.assert_allclose([float(rows[0][n]) for n in SPACE.names], generalisation.draw_styles(0, 1)[0], atol=1e-4)
    assert (out / "styles.png").read_bytes()[:4] == b"\x89PNG"
    md = (out / "benchmark.md").read_text()
    assert "## Fresh styles: 3 styles of the attack-style space, 4 matches each per team" in md
    assert "| KKEvolved vs KKBase | goals for |" in md and "| KKEvolved vs KKBase | points |" in md
    assert "| goal difference per match |" in md


def test_an_arena_with_an_archive_gives_every_match_the_mixture_parameter_it_expects(engine):
    """Matches against the named opponents only (a race of the named, a sweep's re-evaluation)
    in an arena whose mixture holds the style space still carry (index, vector)."""
    cfg = _cfg(styles=0)
    arena = pfem.make_arena(engine, cfg.evaluation, archive=2)
    keys = rollout.match_keys(0, jnp.arange(4))
    index, vector = arena.away(np.array([0, 1, 0, 1]), keys)
    assert np.asarray(index).tolist() == [0, 1, 0, 1] and np.all(np.asarray(vector) == 0)
    assert arena.opponents_team.vector_dim == SPACE.dim and arena.columns == 4
    archive = np.stack([np.asarray(imitation("wings")), np.asarray(imitation("swarm"))])
    index, vector = arena.away(np.array([2, 3]), keys[:2], archive)
    assert np.asarray(index).tolist() == [2, 2] and np.array_equal(np.asarray(vector), archive)
