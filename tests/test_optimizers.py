"""An optimizer is one module and one registry line (``feaso_jax.ea``): a toy random search,
written here as a user would write it, registered, and evolved through the public API on real
matches; and every shipped optimizer has the interface the loop calls."""

import importlib.util
import json
import textwrap

import numpy as np
import pytest

import feaso_jax
from feaso_jax import config, ea
from feaso_jax.ea.settings import Settings

TOY = '''
"""Random search: each generation, Gaussian draws around the best candidate so far."""
import dataclasses
import functools

import jax
import jax.numpy as jnp

from feaso_jax.ea.estimates import Estimates
from feaso_jax.ea.history import History


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class State:
    population: jax.Array
    fitness: jax.Array
    key: jax.Array
    generation: jax.Array
    history: History


def candidates_initial(s):
    return s.params.population + 1


def candidates_per_generation(s):
    return s.params.population


def _around(s, key, x):
    return s.space.clip(x + s.params.sigma * jax.random.normal(key, (s.params.population, x.shape[0])))


@functools.partial(jax.jit, static_argnums=0)
def ask_initial(s, key):
    return jnp.concatenate([s.space.x_seed[None], _around(s, key, s.space.x_seed)])


@functools.partial(jax.jit, static_argnums=0)
def tell_initial(s, key, candidates, fitness):
    f = Estimates.of(fitness).score(*s.aggregate)
    history = History.start(s.generations, candidates[1:], f[1:], f[0], fitness.size)
    return State(candidates[1:], f[1:], key, jnp.int32(0), history)


@functools.partial(jax.jit, static_argnums=0)
def ask(s, state):
    return _around(s, jax.random.fold_in(state.key, state.generation), state.history.best)


@functools.partial(jax.jit, static_argnums=0)
def tell(s, state, candidates, fitness):
    f = Estimates.of(fitness).score(*s.aggregate)
    g = state.generation + 1
    history = state.history.record(g, candidates, f, candidates, f, fitness.size)
    return State(candidates, f, state.key, g, history)
'''


@pytest.fixture
def toy(tmp_path, monkeypatch):
    path = tmp_path / "toy_search.py"
    path.write_text(textwrap.dedent(TOY))
    spec = importlib.util.spec_from_file_location("toy_search", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setitem(ea.ALGORITHMS, "toy", ea.Algorithm(module, "ea"))  # the one registry line
    return module


def test_a_toy_optimizer_is_one_module_and_one_registry_line(toy, tmp_path):
    cfg = config.from_dict({"ea": {"algorithm": "toy", "generations": 2, "population": 3, "parents": 2,
                                   "random_injections": 1, "sigma": 1.5},
                            "evaluation": {"opponents": ["direct"], "replicas": 1, "match_seconds": 10.0}})
    result = feaso_jax.evolve(cfg, out=tmp_path / "run", seed=1)
    h = result.history
    assert h["matches"].tolist() == [4, 7, 10]  # X_seed and 3, then 3 a generation: the toy's own counts
    assert np.isfinite(h["bsf"]).all() and np.all(np.diff(h["bsf"]) >= 0)
    best = json.loads((tmp_path / "run" / "best.json").read_text())
    space = feaso_jax.home_space("koalas")
    x = np.array([best[n] for n in space.names])
    assert (x >= np.asarray(space.lower) - 1e-6).all() and (x <= np.asarray(space.upper) + 1e-6).all()
    assert config.from_dict({"ea": {"algorithm": "toy", "generations": 1}, "evaluation": {"opponents": ["direct"]}})


def test_an_unregistered_optimizer_is_a_config_error():
    with pytest.raises(config.ConfigError, match="ea.algorithm: must be one of 'feaso', 'es', 'cmaes', 'nsga2'"):
        config.from_dict({"ea": {"algorithm": "toy", "generations": 1}, "evaluation": {"opponents": ["direct"]}})


@pytest.mark.parametrize("name", list(ea.ALGORITHMS))
def test_every_optimizer_has_the_interface_and_a_config_table(name):
    module, table = ea.get(name), ea.ALGORITHMS[name].table
    for f in ("ask_initial", "tell_initial", "ask", "tell", "candidates_initial", "candidates_per_generation"):
        assert callable(getattr(module, f)), f"{name} lacks {f}"
    assert table in config.TABLES
    settings = Settings(feaso_jax.home_space("koalas"), 1, config.TABLES[table]())
    hash(settings)  # static under jit
    assert module.candidates_per_generation(settings) >= 2
