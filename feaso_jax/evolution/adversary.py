"""Co-evolution (config ``[adversary]``): beside the defence's optimizer, an adversary that
searches the attack-style space (``teams.styles``) for the attacks that beat the current
defences, and a hall of fame of its finds that every defence candidate plays.

Each generation, in one batch of matches:

1. the defence's optimizer asks its candidates, which play the named opponents, the fresh
   styles and the K attacks of the archive (``evaluation.pfem.match_inputs``);
2. the adversary, CMA-ES (``ea.cmaes``, the same ask/tell as the defence's optimizer) on the style
   box scaled to [0, 1], asks its attacks, each of which plays the ``defences`` best defences of the
   population (at generation 0 KKBase and the first initial candidates) ``replicas`` times; an
   attack's fitness is the goals it scores per match;
3. both are told their matches, and the generation's best attack replaces the oldest entry of
   the archive (a first-in first-out hall of fame of the last K generations' champions, so an
   old threat stays in play for K generations after a newer one is found, and a defence that
   forgets it is punished: the cycling that competitive co-evolution falls into otherwise).

The archive starts with K fresh styles of the run's seed. The adversary's state and the archive
are ordinary EA state: checkpointed with the defence's state and resumed bit for bit. The
adversary's keys are folded from the run's key, its matches' keys use candidate slots of their
own (``ATTACK_SLOT``), so the defence's matches are those a run without an adversary plays, plus
the archive's columns.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax.config import CMAESConfig, Config
from feaso_jax.ea import cmaes
from feaso_jax.ea.settings import Settings
from feaso_jax.engine import rollout
from feaso_jax.evaluation import pfem
from feaso_jax.evolution.step import defence_plan
from feaso_jax.teams.styles import STYLES

ATTACK_SLOT = 0x7A77_0000
"""The candidate index of attack a's match keys is ATTACK_SLOT + a (above any defence slot)."""
ATTACK_KEY = 0xA77A
"""The adversary's PRNG key is the run's key folded with this."""
ARCHIVE_SLOT = 0x7AC0_0000
"""The keys that draw the archive's first styles: (seed, 0, ARCHIVE_SLOT, 0, k)."""


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Coevolution:
    """A co-evolving run's state: the defence's optimizer state (whose generation, history and
    population the run reports: they are this state's attributes too), the adversary's CMA-ES
    state, the archive and the strength of each generation's best attack."""

    defence: Any
    attack: Any  # cmaes.CMAState over the style space
    archive: jax.Array  # (K, style dim) the hall of fame
    # (K,) int: the generation each attack entered (-1: a fresh style of the start)
    archive_generation: jax.Array
    # (G + 1,) goals per match of each generation's best attack against the defences it played
    attack_goals: jax.Array

    def __getattr__(self, name):
        defence = self.__dict__.get("defence")
        if defence is None or name.startswith("__"):
            raise AttributeError(name)
        return getattr(defence, name)


def adversary_settings(cfg: Config, generations: int | None = None) -> Settings:
    """The adversary's optimizer: CMA-ES with ``[adversary]``'s population and step size on the
    style space, ranking attacks by their mean over the one column of their matches (the
    defences, defences x replicas matches each)."""
    ad = cfg.adversary
    return Settings(
        STYLES.space,
        cfg.ea.generations if generations is None else generations,
        CMAESConfig(population=ad.population, sigma=ad.sigma),
        aggregate=("mean",),
    )


def first_archive(seed, k: int):
    """The archive before any attack is found: ``k`` fresh styles of the run's seed."""
    return pfem.style_of(rollout.match_keys(seed, 0, ARCHIVE_SLOT, 0, jnp.arange(k)))


def best_defences(state, n: int):
    """The ``n`` best strategies of the defence population by their fitness (the current
    defences that the attacks play)."""
    return state.population[jnp.argsort(-state.fitness)[:n]]


@functools.partial(jax.jit, static_argnums=0)
def attack_inputs(cfg: Config, seed, generation, attacks, defences):
    """The adversary's matches, attack-major: every attack (m, style dim) against every defence
    (e, d), ``adversary.replicas`` each: (home strategies, the styles team's parameters, keys)
    with the key (seed, generation, ATTACK_SLOT + a, replica, defence)."""
    m, e, q = attacks.shape[0], defences.shape[0], cfg.adversary.replicas
    a, d, r = jnp.meshgrid(jnp.arange(m), jnp.arange(e), jnp.arange(q), indexing="ij")
    keys = rollout.match_keys(seed, generation, ATTACK_SLOT + a, r, d).reshape(-1, 2)
    # the styles member of the mixture
    index = jnp.full(m * e * q, len(cfg.evaluation.opponents), jnp.int32)
    return defences[d.reshape(-1)], (index, attacks[a.reshape(-1)]), keys


def attack_goals(stats, attacks: int):
    """The adversary's per-match fitness from its matches' statistics (attack-major, as
    ``attack_inputs`` lays them out): the goals each attack scored, (attacks, 1, matches)."""
    return jnp.asarray(stats.goals[:, 1], jnp.float32).reshape(attacks, 1, -1)


def best_attack(attacks, goals):
    """The attack that scored most per match (``attack_goals``), and its goals per match."""
    per_attack = jnp.mean(goals, axis=(1, 2))
    best = jnp.argmax(per_attack)
    return attacks[best], per_attack[best]


def _ask(adv: Settings, key, state):
    """The adversary's attacks: its first (with the style space's seed) when ``state`` is None."""
    return cmaes.ask_initial(adv, key) if state is None else cmaes.ask(adv, state)


def _tell(adv: Settings, key, state, attacks, goals):
    return (
        cmaes.tell_initial(adv, key, attacks, goals)
        if state is None
        else cmaes.tell(adv, state, attacks, goals)
    )


def plan(run, arena):
    """The co-evolution's next generation of ``run`` (``evolution.generation.plan``'s contract): the
    defence's candidates (``step.defence_plan``, with the archive's columns) and the
    adversary's attacks in one batch."""
    cfg, adv, ad = run.cfg, adversary_settings(run.cfg), run.cfg.adversary
    seed = np.int32(run.seed)
    key = jax.random.fold_in(run.key, ATTACK_KEY)
    s = run.state
    if s is None:
        g, archive, entered = (
            0,
            first_archive(seed, ad.archive),
            jnp.full(ad.archive, -1, jnp.int32),
        )
        history, defence_state, attack_state = jnp.full(cfg.ea.generations + 1, jnp.nan), None, None
    else:
        g, archive, entered = int(s.generation) + 1, s.archive, s.archive_generation
        history, defence_state, attack_state = s.attack_goals, s.defence, s.attack
    cands, (home, away, keys), defence_finish = defence_plan(
        cfg, run.seed, run.key, defence_state, arena, archive
    )
    defences = cands[: ad.defences] if s is None else best_defences(s.defence, ad.defences)
    attacks = _ask(adv, key, attack_state)
    a_home, a_away, a_keys = attack_inputs(cfg, seed, g, attacks, defences)
    inputs = (
        jnp.concatenate([home, a_home]),
        jax.tree.map(lambda x, y: jnp.concatenate([x, y]), away, a_away),
        jnp.concatenate([keys, a_keys]),
    )
    n = int(keys.shape[0])

    def finish(stats):
        defence = defence_finish(jax.tree.map(lambda x: x[:n], stats))
        goals = attack_goals(jax.tree.map(lambda x: x[n:], stats), attacks.shape[0])
        attack = _tell(adv, key, attack_state, attacks, goals)
        return _archived(defence, attack, archive, entered, history, attacks, goals, g, arena.mesh)

    return inputs, finish


def evolve_attacks(arena, cfg: Config, seed: int, defences, generations: int):
    """The adversary alone against fixed ``defences`` (e, d) of ``arena``'s home team (whose
    opponents' mixture holds the style space): ``generations`` of ``[adversary]``'s CMA-ES after
    its first. Returns (the final CMA-ES state, each generation's best attack (G + 1, style dim)
    and its goals per match): which attack beats these defences, and how hard."""
    adv = adversary_settings(cfg, generations)
    key = jax.random.fold_in(jax.random.PRNGKey(seed), ATTACK_KEY)
    state, best, goals_of_best = None, [], []
    defences = jnp.asarray(defences, jnp.float32)
    for g in range(generations + 1):
        attacks = _ask(adv, key, state)
        goals = attack_goals(
            pfem.play(arena, *attack_inputs(cfg, np.int32(seed), g, attacks, defences)),
            attacks.shape[0],
        )
        state = _tell(adv, key, state, attacks, goals)
        attack, strength = best_attack(attacks, goals)
        best.append(np.asarray(attack))
        goals_of_best.append(float(strength))
    return state, np.stack(best), np.asarray(goals_of_best)


@functools.partial(jax.jit, static_argnums=8)
def _archived(defence, attack, archive, entered, history, attacks, goals, generation, mesh):
    """The new state: the generation's best attack in the archive's oldest entry."""
    attack_found, strength = best_attack(attacks, goals)
    slot = generation % archive.shape[0]
    state = Coevolution(
        defence,
        attack,
        archive.at[slot].set(attack_found),
        entered.at[slot].set(generation),
        history.at[generation].set(strength),
    )
    return pfem.replicated(mesh, state)
