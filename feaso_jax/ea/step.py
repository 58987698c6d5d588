"""One optimizer generation as matches and a tell: the optimizer's candidates laid out as the
arena's matches (``evaluation.pfem.match_inputs``), and, once they are played, the optimizer told
each match's fitness. ``ea.generation`` plays one run's or many runs' generations; the
co-evolution (``ea.adversary``) adds its attacks to the same batch."""

from __future__ import annotations

import functools

import jax
import numpy as np

from feaso_jax.config import Config
from feaso_jax.ea import get, objectives_of
from feaso_jax.evaluation import pfem
from feaso_jax.evaluation.pfem import Arena, match_inputs


def defence_plan(cfg: Config, seed: int, key, state, arena: Arena, archive=None):
    """The optimizer's next generation from ``state`` (None: generation 0 from ``key``): (its
    candidates, their matches against the arena's columns and, given, the ``archive``'s
    attacks (``match_inputs``), a function of those matches' statistics that returns the
    optimizer's new state)."""
    alg = get(cfg.ea.algorithm)
    if state is None:
        cands, g, tell, first = alg.ask_initial(cfg, key), 0, alg.tell_initial, key
    else:
        cands, g, tell, first = alg.ask(cfg, state), state.generation + 1, alg.tell, state
    inputs = match_inputs(cfg.evaluation, np.int32(seed), g, cands, archive)
    names = objectives_of(cfg)
    return cands, inputs, lambda stats: tell_state(cfg, arena.mesh, tell, names, first, cands, stats, arena.reference)


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3))
def tell_state(cfg: Config, mesh, tell, objectives, first, candidates, stats, reference=None):
    """``tell(cfg, first, candidates, scores)`` with the candidates' per-match fitness computed
    from their ``stats`` (counted from the arena's ``reference``, if any), or for a
    multi-objective optimizer (``objectives``: the names it optimises) each match's objective
    values, and the new state replicated on every device of ``mesh`` (every process then holds
    all of it): the optimizer sees neither statistics nor devices."""
    n = candidates.shape[0]
    scores = (pfem.match_objectives(cfg.evaluation, objectives, stats, n) if objectives
              else pfem.match_fitness(cfg.evaluation, stats, n, reference))
    return pfem.replicated(mesh, tell(cfg, first, candidates, scores))
