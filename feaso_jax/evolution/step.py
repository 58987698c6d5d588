"""One optimizer generation as matches and a tell: the optimizer's settings made from the
experiment config (``optimizer_of``), its candidates laid out as the arena's matches
(``evaluation.pfem.match_inputs``) and, once they are played, the optimizer told each match's
fitness. ``evolution.generation`` plays one run's or many runs' generations; the co-evolution
(``evolution.adversary``) adds its attacks to the same batch."""

from __future__ import annotations

import functools

import jax
import numpy as np

from feaso_jax.config import Config
from feaso_jax.ea import ALGORITHMS, get
from feaso_jax.ea.settings import Settings
from feaso_jax.evaluation import pfem
from feaso_jax.evaluation.pfem import Arena, match_inputs
from feaso_jax.teams import home_team
from feaso_jax.teams.strategy import named_strategy, vector_for


def aggregate_of(ev) -> tuple:
    """``Estimates.score``'s arguments for the evaluation config ``ev`` (``evaluation.aggregate``
    and its tail settings, the named opponents being ``evaluation.opponents``)."""
    return ev.aggregate, len(ev.opponents), ev.tail_fraction, ev.tail_weight


@functools.lru_cache(maxsize=64)
def optimizer_of(cfg: Config):
    """(the module of ``cfg``'s optimizer, its ``ea.settings.Settings``): the home team's strategy
    space, ``ea.generations``, the aggregate selection ranks and a warm start's vector (``start`` in
    its table) from the problem; its hyperparameters, the config table it is registered with
    (``ea.ALGORITHMS``)."""
    entry, module = ALGORITHMS[cfg.ea.algorithm], get(cfg.ea.algorithm)
    params, home = getattr(cfg, entry.table), home_team(cfg.evaluation.home)
    start = ()
    if getattr(params, "start", ""):
        start = tuple(
            float(v)
            for v in np.asarray(
                vector_for(named_strategy(params.start)[1], home, f"{entry.table}.start"),
                np.float32,
            )
        )
    return module, Settings(
        home.space, cfg.ea.generations, params, aggregate_of(cfg.evaluation), start
    )


def objectives_of(cfg: Config) -> tuple[str, ...]:
    """The measures ``cfg``'s optimizer is told per match when it optimises several (an
    ``objectives`` key in its table), or () for one told Eq. 4's fitness."""
    return getattr(optimizer_of(cfg)[1].params, "objectives", ())


def defence_plan(cfg: Config, seed: int, key, state, arena: Arena, archive=None):
    """The optimizer's next generation from ``state`` (None: generation 0 from ``key``): (its
    candidates, their matches against the arena's columns and, given, the ``archive``'s
    attacks (``match_inputs``), a function of those matches' statistics that returns the
    optimizer's new state)."""
    alg, settings = optimizer_of(cfg)
    if state is None:
        cands, g, tell, first = alg.ask_initial(settings, key), 0, alg.tell_initial, key
    else:
        cands, g, tell, first = alg.ask(settings, state), state.generation + 1, alg.tell, state
    inputs = match_inputs(cfg.evaluation, np.int32(seed), g, cands, archive)
    return (
        cands,
        inputs,
        lambda stats: tell_state(cfg, arena.mesh, tell, first, cands, stats, arena.reference),
    )


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def tell_state(cfg: Config, mesh, tell, first, candidates, stats, reference=None):
    """``tell(settings, first, candidates, scores)`` with the candidates' per-match fitness
    computed from their ``stats`` (counted from the arena's ``reference``, if any), or for a
    multi-objective optimizer each match's values of its objectives, and the new state
    replicated on every device of ``mesh`` (every process then holds all of it): the optimizer
    sees neither statistics nor devices."""
    n, settings, objectives = candidates.shape[0], optimizer_of(cfg)[1], objectives_of(cfg)
    scores = (
        pfem.match_objectives(cfg.evaluation, objectives, stats, n)
        if objectives
        else pfem.match_fitness(cfg.evaluation, stats, n, reference)
    )
    return pfem.replicated(mesh, tell(settings, first, candidates, scores))
