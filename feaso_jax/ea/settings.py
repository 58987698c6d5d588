"""What an optimizer of ``feaso_jax.ea`` is given, static under jit: the box it searches (with
its seed X_seed, slot 0 of generation 0), the generations its history holds, its own
hyperparameters, what selection ranks, and a warm start. Nothing of football: the box is any
``StrategySpace`` (the home team's nine distances, or the attack-style space for the adversary).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from feaso_jax.engine.policy import StrategySpace


@dataclasses.dataclass(frozen=True)
class Settings:
    space: StrategySpace
    """The box [lower, upper] and X_seed; every candidate is clipped to it."""
    generations: int
    """Generations after the initial population (the history's rows, less one)."""
    params: Any
    """The optimizer's hyperparameters: a frozen dataclass, its config table (``[ea]`` for the GA,
    ``[es]``, ``[cmaes]``, ``[nsga2]``; docs/config.md)."""
    aggregate: tuple = ("pfem",)
    """What selection ranks: ``Estimates.score``'s arguments (aggregate, named columns, tail
    fraction, tail weight)."""
    start: tuple[float, ...] = ()
    """A warm start in the box, for an optimizer that uses one (NSGA-II); () for none."""
