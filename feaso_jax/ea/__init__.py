"""Optimizers over a box of real numbers, knowing nothing of football: the paper's GA (``ga``,
config name "feaso"), an optax evolution strategy (``es``), CMA-ES from evosax (``cmaes``) and
NSGA-II (``nsga2``, several objectives: a front).

Each module has evosax's shape: ask/tell functions jitted with the frozen ``ea.settings.Settings``
alone static (the box and its seed X_seed, the generations its history holds, its own
hyperparameters ``params``, what selection ranks, a warm start):

    ask_initial(settings, key) -> candidates         generation 0: X_seed, then the first candidates
    tell_initial(settings, key, candidates, fitness) -> state
    ask(settings, state) -> candidates               the next generation's candidates
    tell(settings, state, candidates, fitness) -> state
    candidates_initial(settings), candidates_per_generation(settings) -> int

``fitness`` is a sample per candidate, column and replica (candidates x columns x replicas); for
an optimizer whose params name ``objectives``, one per objective too (... x objectives, every one
maximised). A state is a pytree (checkpointed by orbax) with ``generation``, ``population``,
``fitness`` and a ``history``. An optimizer with a search distribution also gives
``centre(settings, state)``, its mean, which races at the end of a run.

``ALGORITHMS`` is the one registry: a name, the module (imported when first used, so that the
config reads the registry without starting JAX) and the config table that is its ``params``
(``evolution.step.optimizer_of``). A new optimizer is one module of this shape and one line here;
``feaso_jax.evolution`` plays the matches in between.
"""

import importlib
from types import ModuleType
from typing import NamedTuple


class Algorithm(NamedTuple):
    module: str | ModuleType
    """The module (or its dotted name) with the ask/tell functions."""
    table: str
    """The config table that holds its hyperparameters."""


ALGORITHMS = {
    "feaso": Algorithm("feaso_jax.ea.ga", "ea"),
    "es": Algorithm("feaso_jax.ea.es", "es"),
    "cmaes": Algorithm("feaso_jax.ea.cmaes", "cmaes"),
    "nsga2": Algorithm("feaso_jax.ea.nsga2", "nsga2"),
}


def get(name: str) -> ModuleType:
    """The optimizer module registered as ``name``."""
    module = ALGORITHMS[name].module
    return importlib.import_module(module) if isinstance(module, str) else module
