"""PFEM evaluation (Table 4) through real rollouts, and the ES beside the paper's GA."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax import config
from feaso_jax.ea.estimates import Estimates
from feaso_jax.engine import rollout
from feaso_jax.engine.policy import mixture
from feaso_jax.engine.stats import pfem_aggregate
from feaso_jax.evaluation import batching
from feaso_jax.evaluation.pfem import make_arena, match_fitness, match_inputs, play
from feaso_jax.evolution.generation import Run, advance
from feaso_jax.teams.home import KKBASE
from feaso_jax.teams.opponents import OPPONENTS
from feaso_jax.teams.scripted import STATUE

EVAL = config.EvaluationConfig(opponents=("direct", "swarm"), replicas=2, match_seconds=10.0)


def test_a_mixture_plays_exactly_like_its_members(engine):
    """Every match of a mixture of the five opponents equals the same match against the member
    alone (checked for the first and the last member, a compile each)."""
    k = len(OPPONENTS)
    keys = rollout.match_keys(3, jnp.arange(2 * k))
    together = jax.device_get(rollout.play_matches(engine, STATUE, mixture(OPPONENTS), jnp.zeros(2 * k), jnp.arange(2 * k) % k, keys, 10.0))
    for i in (0, k - 1):
        alone = jax.device_get(rollout.play_matches(engine, STATUE, OPPONENTS[i], jnp.zeros(2), jnp.zeros(2), keys[i::k], 10.0))
        for a, b in zip(jax.tree.leaves(alone), jax.tree.leaves(jax.tree.map(lambda x: x[i::k], together))):
            np.testing.assert_array_equal(a, b)


def test_evaluation_is_pfem_over_replicas_averaged_over_opponents(engine):
    arena = make_arena(engine, EVAL)
    x = jnp.stack([KKBASE, KKBASE.at[6].set(9.0), KKBASE.at[0].set(3.0)])
    inputs = match_inputs(EVAL, 5, 2, x)
    per_match = jax.device_get(match_fitness(EVAL, play(arena, *inputs), 3))
    assert per_match.shape == (3, 2, 2)
    f = jax.device_get(Estimates.of(per_match).score("pfem"))
    np.testing.assert_allclose(f, np.asarray(pfem_aggregate(per_match, axis=-1)).mean(axis=-1), rtol=1e-5, atol=1e-6)
    # candidate-major layout: candidate i's matches are rows 4i .. 4i+3, opponents outer
    np.testing.assert_array_equal(np.asarray(inputs[1]), [0, 0, 1, 1] * 3)
    # device calls of 5 matches (the last padded) play the same 12 matches
    chunked = make_arena(engine, dataclasses.replace(EVAL, batch_size=5))
    pmc = jax.device_get(match_fitness(EVAL, play(chunked, *inputs), 3))
    np.testing.assert_array_equal(pmc, per_match)


def test_es_moves_the_mean_and_records_history(engine):
    cfg = config.Config(
        ea=config.EAConfig(algorithm="es", generations=2),
        evaluation=config.EvaluationConfig(replicas=1, match_seconds=10.0),
        es=config.ESConfig(population=4, sigma=1.0, learning_rate=0.5),
    )
    run = Run(cfg, seed=0)
    arena = make_arena(engine, cfg.evaluation)
    for _ in range(3):
        advance([run], arena)
    s = run.state
    h = jax.device_get(s.history)
    assert int(s.generation) == 2 and not np.array_equal(np.asarray(s.mean), np.asarray(KKBASE))
    assert np.all(np.diff(h.bsf) >= 0) and np.isfinite(h.asf).all()
    assert h.matches.tolist() == [5, 9, 13]  # 4 candidates + KKBase, then 4 per generation


def test_feaso_steady_state_keeps_the_population_size_and_best(engine):
    cfg = config.Config(
        ea=config.EAConfig(generations=2, population=4, parents=2, random_injections=1),
        evaluation=config.EvaluationConfig(replicas=1, match_seconds=10.0),
    )
    run = Run(cfg, seed=1)
    arena = make_arena(engine, cfg.evaluation)
    advance([run], arena)
    s0 = run.state
    advance([run], arena)
    s1 = run.state
    assert s1.population.shape == (4, 9)
    # the n_size - n_rand survivors are the best of population + offspring, best first
    survivors = np.asarray(s1.fitness[:3])
    assert np.all(np.diff(survivors) <= 0) and survivors[0] >= float(s0.fitness.max())
    assert float(s1.history.best_fitness) == float(s1.history.bsf[1]) >= float(s0.history.bsf[0])


def test_an_initial_population_bigger_than_a_generation_shares_its_compiled_call(engine):
    """The paper's shape (generation 0: the population and X_seed, 33 matches; later: 24) is
    played as calls of the later size, so the whole run compiles one batched match; the history
    is the one generation 0 played as a single call gives."""
    from feaso_jax.evolution.generation import call_size

    cfg = config.Config(
        ea=config.EAConfig(generations=2, population=10, parents=6, random_injections=2),
        evaluation=config.EvaluationConfig(replicas=3, match_seconds=7.0),
    )
    histories = []
    for batch_size in (0, 1000):
        arena = make_arena(engine, dataclasses.replace(cfg.evaluation, batch_size=batch_size))
        run, before = Run(cfg, seed=4), set(batching._COMPILED)
        assert call_size([run], arena) == (run.matches_per_generation if batch_size == 0 else 1000)
        assert run.matches_initial > run.matches_per_generation
        for _ in range(3):
            advance([run], arena)
        # batch 0: every call of 24 (32 with padding); batch 1000: generation 0 in one call of 33
        # (48), the later ones reuse the first arena's kernel (the same opponents, one mixture)
        assert len(set(batching._COMPILED) - before) == 1
        histories.append(jax.device_get(run.state.history))
    jax.tree.map(np.testing.assert_array_equal, *histories)
