import functools

import jax
import pytest

from feaso_jax import compile_cache
from feaso_jax.engine import rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.teams.scripted import STATUE

compile_cache.enable()


@pytest.fixture(scope="session")
def engine():
    return load_engine()


@functools.lru_cache(maxsize=None)
def _stepper(engine, home, away, n_steps):
    return jax.jit(lambda s: rollout.play(engine, home, away, (), (), s, n_steps, record=True))


@pytest.fixture(scope="session")
def play_statues(engine):
    """Play ``n`` blocks of 20 decision steps (2 s) of statue vs statue from a state; returns
    (final state, list of Frames). One compiled kernel serves every referee test."""

    def run(state, blocks=1, home=STATUE, away=STATUE):
        fn = _stepper(engine, home, away, 20)
        frames = []
        for _ in range(blocks):
            state, fr = fn(state)
            frames.append(jax.device_get(fr))
        return state, frames

    return run
