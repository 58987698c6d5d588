import functools
import os
import subprocess
import sys

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's set-up, before JAX starts: the tests play the matches the CLI plays

import jax  # noqa: E402
import pytest

from feaso_jax import compile_cache
from feaso_jax.engine import rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.teams.scripted import STATUE

compile_cache.enable()

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}
"""The environment of a ``python -m feaso_jax`` child process: this checkout's package first."""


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


TINY = """
[ea]
generations = 3
population = 4
parents = 2
random_injections = 1

[evaluation]
opponents = ["direct"]
replicas = 2
match_seconds = 30.0
"""
"""A `feaso evolve` config small enough for tests: (4 + KKBase) x 2 = 10 matches at generation
0, then 3 x 2 = 6 per generation (batches that 4 devices must pad)."""


@pytest.fixture(scope="session")
def tiny(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="session")
def reference(tiny, tmp_path_factory):
    """An uninterrupted `feaso evolve` of the tiny config, seed 3, on one CPU device (a real
    process): (run directory, CompletedProcess)."""
    out = tmp_path_factory.mktemp("runs") / "ref"
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "evolve", "--config", str(tiny), "--out", str(out), "--seed", "3", "--log-json"],
                       capture_output=True, text=True, env=ENV, timeout=900)
    assert r.returncode == 0, r.stderr
    return out, r
