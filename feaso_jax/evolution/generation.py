"""One generation of one or many EA runs: ask each run's optimizer for its candidates, play all
their matches as one batched rollout, tell each run its results.

``feaso evolve`` advances one run at a time; ``feaso sweep`` advances the runs of a sweep that share
an arena (opponents and match length) together, so fifty small runs fill a device as one large one
does. A run's matches depend only on its seed, the generation and the candidate's slot
(``evaluation.pfem.match_inputs``), never on where in the batch they are, so a run advanced in a
pack has the history it has alone (``tests/test_sweep.py`` checks it against ``feaso evolve``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.config import Config
from feaso_jax.engine import rollout
from feaso_jax.evaluation.pfem import Arena, matches_per_candidate, play
from feaso_jax.evolution import adversary
from feaso_jax.evolution.step import defence_plan, optimizer_of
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
        """Matches of each generation after the initial population (the adversary's too)."""
        ad, (alg, settings) = self.cfg.adversary, optimizer_of(self.cfg)
        return (
            alg.candidates_per_generation(settings) * self._per_candidate
            + ad.population * ad.defences * ad.replicas
        )

    @property
    def matches_initial(self) -> int:
        """Matches of generation 0: the initial population and X_seed (and the adversary's first
        attacks, with its seed style)."""
        ad, (alg, settings) = self.cfg.adversary, optimizer_of(self.cfg)
        return (
            alg.candidates_initial(settings) * self._per_candidate
            + (ad.population + 1 if ad.population else 0) * ad.defences * ad.replicas
        )

    @property
    def _per_candidate(self) -> int:
        return matches_per_candidate(self.cfg.evaluation, self.cfg.adversary.columns)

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
    opponents and match length) in one batch (``call_size``), and store each run's new state:
    each run's ``plan`` gives its matches and what to do with their statistics."""
    plans = [plan(r, arena) for r in runs]
    batch = (
        plans[0][0]
        if len(runs) == 1
        else jax.tree.map(lambda *a: jnp.concatenate(a), *[p[0] for p in plans])
    )
    stats = play(arena, *batch, batch_size=call_size(runs, arena))
    ends = np.cumsum([int(p[0][2].shape[0]) for p in plans])
    for r, (_, finish), a, b in zip(runs, plans, [0, *ends[:-1]], ends):
        r.state = finish(stats if len(runs) == 1 else jax.tree.map(lambda x: x[a:b], stats))


def plan(run: Run, arena: Arena):
    """(the matches of ``run``'s next generation, a function of their statistics that returns its
    new state): the optimizer's candidates against the arena's columns, or (``[adversary]``)
    the co-evolution's generation (``evolution.adversary``)."""
    if run.cfg.adversary.population:
        return adversary.plan(run, arena)
    _, inputs, finish = defence_plan(run.cfg, run.seed, run.key, run.state, arena)
    return inputs, finish


def state_shape(run: Run, arena: Arena):
    """The shapes and dtypes of ``run``'s state (the template a checkpoint is restored into),
    traced through generation 0 without playing it (the matches' statistics are traced through
    ``rollout.play_matches``, whose shapes the batched ``play`` returns)."""

    def first(key):
        inputs, finish = plan(dataclasses.replace(run, key=key, state=None), arena)
        return finish(
            rollout.play_matches(
                arena.engine, arena.home, arena.opponents_team, *inputs, arena.seconds
            )
        )

    return jax.eval_shape(first, run.key)
