"""One generation of one or many EA runs: ask each run's optimizer for its candidates, play all
their matches as one batched rollout, tell each run its results.

``feaso evolve`` advances one run at a time; ``feaso sweep`` advances the runs of a sweep that
share an arena (opponents and match length) together, so fifty small runs fill a device as one
large one does. A run's matches depend only on its seed, the generation and the candidate's
slot (``evaluation.pfem.match_inputs``), never on where in the batch they are, so a run advanced in a
pack has the history it has alone (``tests/test_sweep.py`` checks it against ``feaso evolve``).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.config import Config
from feaso_jax.ea import get
from feaso_jax.engine import rollout
from feaso_jax.evaluation import pfem
from feaso_jax.evaluation.pfem import Arena, match_inputs, matches_per_candidate, play
from feaso_jax.teams import home_team


@dataclasses.dataclass
class Run:
    """One EA run: its config, its seed (the operators' and every match key's), the PRNG key
    generation 0 starts from (``PRNGKey(seed)``; under ``jax.distributed`` a replicated copy),
    and its state after the last generation played (None before generation 0)."""

    cfg: Config
    seed: int
    key: Any = None
    state: Any = None

    def __post_init__(self):
        if self.key is None:
            self.key = jax.random.PRNGKey(self.seed)

    @property
    def home(self):
        """The home team whose strategies this run evolves (``evaluation.home``)."""
        return home_team(self.cfg.evaluation.home)

    @property
    def generation(self) -> int:
        """Generations played: -1 before the initial population, 0 after it."""
        return -1 if self.state is None else int(self.state.generation)

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg.ea.generations

    @property
    def matches_per_generation(self) -> int:
        """Matches of each generation after the initial population."""
        return get(self.cfg.ea.algorithm).candidates_per_generation(self.cfg) * matches_per_candidate(self.cfg.evaluation)

    @property
    def matches_initial(self) -> int:
        """Matches of generation 0: the initial population and X_seed."""
        return get(self.cfg.ea.algorithm).candidates_initial(self.cfg) * matches_per_candidate(self.cfg.evaluation)

    def matches_next(self) -> int:
        return self.matches_initial if self.state is None else self.matches_per_generation


def call_size(runs: list[Run], arena: Arena) -> int:
    """Matches per device call for the next generation of ``runs``: ``evaluation.batch_size``
    when set; else all at once, except that an initial population bigger than the generations
    after it is played in calls of their size, so that every generation runs one compiled call
    (the paper's 33 matches of generation 0 as two calls of 24: one compile instead of two, about
    8 s less on the 2-core CPU; a match's result does not depend on its call)."""
    if arena.batch_size:
        return arena.batch_size
    later = sum(r.matches_per_generation for r in runs)
    return later if sum(r.matches_next() for r in runs) > later else 0


def advance(runs: list[Run], arena: Arena) -> None:
    """Play the next generation of every run in ``runs`` (unfinished, all with ``arena``'s
    opponents and match length) in one batch (``call_size``), and store each run's new state."""
    algs = [get(r.cfg.ea.algorithm) for r in runs]
    asked = []
    for r, alg in zip(runs, algs):
        if r.state is None:
            asked.append((alg.ask_initial(r.cfg, r.key), 0))
        else:
            asked.append((alg.ask(r.cfg, r.state), r.state.generation + 1))
    inputs = [match_inputs(r.cfg.evaluation, np.int32(r.seed), g, c) for r, (c, g) in zip(runs, asked)]
    batch = inputs[0] if len(runs) == 1 else tuple(jnp.concatenate(part) for part in zip(*inputs))
    stats = play(arena, *batch, batch_size=call_size(runs, arena))
    ends = np.cumsum([int(i[2].shape[0]) for i in inputs])
    for r, alg, (cands, _), a, b in zip(runs, algs, asked, [0, *ends[:-1]], ends):
        mine = stats if len(runs) == 1 else jax.tree.map(lambda x: x[a:b], stats)
        if r.state is None:
            r.state = _tell(r.cfg, arena.mesh, alg.tell_initial, r.key, cands, mine)
        else:
            r.state = _tell(r.cfg, arena.mesh, alg.tell, r.state, cands, mine)


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def _tell(cfg: Config, mesh, tell, first, candidates, stats):
    """``tell(cfg, first, candidates, match_fitness)`` with the candidates' per-match fitness
    computed from their ``stats``, and the new state replicated on every device of ``mesh`` (every
    process then holds all of it): the optimizer sees neither statistics nor devices."""
    match_fitness = pfem.match_fitness(cfg.evaluation, stats, candidates.shape[0])
    return pfem.replicated(mesh, tell(cfg, first, candidates, match_fitness))


def state_shape(run: Run, arena: Arena):
    """The shapes and dtypes of ``run``'s state (the template a checkpoint is restored into),
    traced through generation 0 without playing it (the matches' statistics are traced through
    ``rollout.play_matches``, whose shapes the batched ``play`` returns)."""
    alg = get(run.cfg.ea.algorithm)

    def first(key):
        cands = alg.ask_initial(run.cfg, key)
        home_params, away_params, keys = match_inputs(run.cfg.evaluation, np.int32(run.seed), 0, cands)
        stats = rollout.play_matches(arena.engine, arena.home, arena.opponents_team, home_params, away_params, keys, arena.seconds)
        return _tell(run.cfg, arena.mesh, alg.tell_initial, key, cands, stats)

    return jax.eval_shape(first, run.key)
