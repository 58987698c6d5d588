"""Racing candidate strategies on fresh matches: successive halving, then a confirmation that
the race did not select on (the answer of a robust ``feaso evolve`` run and of ``feaso search``).

An EA's best-so-far is the maximum of noisy estimates, so it is mostly the luckiest draw. A race
plays its contestants (KKBase always among them) on fresh common matches: every contestant of a
round plays the same keys ``match_keys(seed, RACE_STREAM, round, opponent, i)``, so they are
compared on equal matches. Each round keeps the best 1/eta by the mean fitness of all the
matches a contestant has played in the race (over every column: a run's "tail" score, a worst
case over columns of a few matches each, would rank mostly by luck) and gives the survivors
eta times more matches, so
every round costs about the same and the last ones have hundreds of matches per contestant.

The winner and KKBase then play ``confirm_matches`` new common matches per opponent
(``CONFIRM_STREAM``): the winner's fitness and goals against next to KKBase's, with the paired
difference, its confidence interval and t-test (``studies.significance.compare``). These
matches decided nothing, so the difference is free of the winner's curse. A winner that is
KKBase itself says that no contestant beat the seed.

A race given a ``progress`` file keeps there, after each round, what it has played (and at the
end its result), so a race stopped by a crash or a kill goes on from its last finished round
and gives the answer an uninterrupted race gives: every round's matches have keys of their own.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from feaso_jax import files
from feaso_jax.config import RaceConfig
from feaso_jax.engine import rollout
from feaso_jax.engine.measures import per_match
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.pfem import Arena, play
from feaso_jax.studies import significance

RACE_STREAM = 0x5ACE_0000
"""First index of every race match key, (seed, RACE_STREAM, round, opponent, i): four indices
like the EA's (generation, slot, replica, opponent), but above any generation number (at most
100 000), so the two never meet."""
CONFIRM_STREAM = 0xC0F1_0000
"""First index of the confirmation matches' keys."""


def play_common(
    arena: Arena,
    strategies,
    matches: int,
    stream: int,
    index: int,
    seed: int,
    params: FitnessParams,
    measures=None,
) -> dict[str, np.ndarray]:
    """Every strategy (k, d) on the same ``matches`` keys per opponent column of ``arena``, as one
    batch (a style column's every match a fresh style, drawn from its key). Returns per-match
    ``measures`` (``engine.measures.MEASURES``; by default ``RACED``), (k, columns, matches)."""
    k, n_opp = strategies.shape[0], arena.columns
    cand, opp, i = np.meshgrid(np.arange(k), np.arange(n_opp), np.arange(matches), indexing="ij")
    keys = rollout.match_keys(seed, stream, index, opp.reshape(-1), i.reshape(-1))
    away = arena.away(opp.reshape(-1), keys)
    stats = play(arena, jnp.asarray(strategies)[cand.reshape(-1)], away, keys)
    got = per_match(stats, params)
    return {m: got[m].reshape(k, n_opp, matches) for m in (RACED if measures is None else measures)}


RACED = ("fitness", "goals_against", "goals_for")
"""The measures a race keeps per match: it ranks by the fitness, reports the goals both ways."""


def run_contestants(alg, settings, state, k: int) -> tuple[np.ndarray, list[str]]:
    """The contestants of a run's final race: KKBase, the optimizer's own answer (the ES's and
    CMA-ES's mean, ``centre``), then the best distinct strategies of the whole run by their
    latest recorded estimate (for a re-evaluating GA, the estimate pooled over every match the
    individual played), ``k`` in all."""
    import jax

    h = jax.device_get(state.history)
    g = int(state.generation)
    seed = np.asarray(settings.space.x_seed, np.float32)
    strategies, names, seen = [seed], ["KKBase"], {seed.tobytes()}
    if hasattr(alg, "centre"):
        x = np.asarray(jax.device_get(alg.centre(settings, state)), np.float32)
        strategies.append(x)
        names.append(f"mean after generation {g}")
        seen.add(x.tobytes())
    ranked = []  # (estimate, generation, slot, strategy), the latest estimate of each strategy
    for gen in range(g, -1, -1):
        for slot, (x, f) in enumerate(
            zip(np.asarray(h.population[gen], np.float32), np.asarray(h.fitness[gen]))
        ):
            if x.tobytes() not in seen and np.isfinite(f):
                seen.add(x.tobytes())
                ranked.append((float(f), gen, slot, x))
    ranked.sort(key=lambda r: -r[0])
    for f, gen, slot, x in ranked[: max(k - len(strategies), 0)]:
        strategies.append(x)
        names.append(f"generation {gen} #{slot} ({f:.3f} in the run)")
    return np.stack(strategies), names


def rounds_of(contestants: int, rc: RaceConfig) -> list[tuple[int, int]]:
    """(contestants, new matches per contestant and opponent) of each round until one is left."""
    out, n, m = [], contestants, rc.matches
    while True:
        out.append((n, m))
        if n == 1:
            return out
        n, m = math.ceil(n / rc.eta), m * rc.eta


def _identity(
    arena: Arena,
    strategies: np.ndarray,
    names: list[str],
    rc: RaceConfig,
    seed: int,
    params: FitnessParams,
) -> str:
    """A digest of everything that decides a race's matches and answer: a progress file written
    for another race is not this one's."""
    archive = [] if arena.archive is None else np.asarray(arena.archive, np.float32).tolist()
    return files.identity(
        strategies,
        [
            arena.home.name,
            list(arena.opponent_names),
            arena.styles,
            archive,
            list(RACED),
            arena.seconds,
            repr(arena.engine.params),
            names,
            [rc.matches, rc.eta, rc.confirm_matches],
            seed,
            repr(params),
        ],
    )


def _load_progress(path: Path | None, identity: str) -> dict | None:
    """The rounds a stopped race finished (and its result if it ended), or None to start afresh:
    no file, a file of another race (its config or candidates differ), or an unreadable one (a
    warning)."""
    if path is None:
        return None
    try:
        saved = files.kept(path, identity)
        if saved is None:
            return None
        saved["total"] = {m: np.asarray(saved["total"][m], np.float64) for m in RACED}
        saved["played"], saved["alive"] = (
            np.asarray(saved["played"], np.int64),
            np.asarray(saved["alive"], np.int64),
        )
        return saved
    except (ValueError, KeyError, TypeError) as e:
        warnings.warn(
            f"{path} is unreadable ({type(e).__name__}); the race starts again", stacklevel=2
        )
        return None


def race(
    arena: Arena,
    strategies,
    names: list[str],
    rc: RaceConfig,
    seed: int,
    params: FitnessParams,
    on_round=None,
    progress: Path | None = None,
    writes: bool = True,
) -> dict:
    """Race ``strategies`` (k, d; row 0 must be KKBase) named ``names``. Returns a JSON-able record:
    every round's contestants with their race means so far, the winner, and the confirmation of
    winner against KKBase. ``on_round(round, contestants, matches)`` is called before each round
    played. ``progress``: a file to go on from and (``writes``; under ``jax.distributed``, the
    primary alone) to keep the finished rounds in (module doc)."""
    strategies = np.asarray(strategies, np.float32)
    if not np.array_equal(strategies[0], np.asarray(arena.home.space.x_seed, np.float32)):
        raise ValueError("row 0 of a race must be the home team's seed (KKBase), the reference")
    k = strategies.shape[0]
    identity = _identity(arena, strategies, names, rc, seed, params)
    saved = _load_progress(None if progress is None else Path(progress), identity)
    if saved is not None and "result" in saved:
        return saved["result"]
    if saved is not None:
        total, played, alive, rounds = (
            saved["total"],
            saved["played"],
            saved["alive"],
            saved["rounds"],
        )
    else:
        total = {m: np.zeros((k, arena.columns)) for m in RACED}
        played = np.zeros(k, np.int64)  # matches per opponent
        alive = np.arange(k)
        rounds = []

    def keep(**result):
        if progress is not None and writes:
            files.keep(
                progress,
                identity,
                {
                    "rounds": rounds,
                    "total": {m: v.tolist() for m, v in total.items()},
                    "played": played.tolist(),
                    "alive": alive.tolist(),
                    **result,
                },
            )

    for r, (n, m) in enumerate(rounds_of(k, rc)):
        if r < len(rounds):
            continue
        if on_round is not None:
            on_round(r, n, m)
        if n > 1:
            got = play_common(arena, strategies[alive], m, RACE_STREAM, r, seed, params)
            for key in total:
                total[key][alive] += got[key].sum(-1)
            played[alive] += m
        mean = total["fitness"][alive].mean(-1) / played[alive]
        against = total["goals_against"][alive].mean(-1) / played[alive]
        order = np.argsort(-mean, kind="stable")
        rounds.append(
            {
                "round": r,
                "matches_per_opponent": int(m) if n > 1 else 0,
                "contestants": [
                    {
                        "name": names[alive[j]],
                        "fitness": float(mean[j]),
                        "goals_against": float(against[j]),
                        "matches_per_opponent": int(played[alive[j]]),
                    }
                    for j in order
                ],
            }
        )
        alive = alive[order[: math.ceil(n / rc.eta)]] if n > 1 else alive
        keep()
    winner = int(alive[0])
    pair = np.stack([strategies[winner], strategies[0]])
    conf = play_common(arena, pair, rc.confirm_matches, CONFIRM_STREAM, 0, seed, params)
    confirmation = {}
    for key in RACED:
        a, b = conf[key][0].reshape(-1), conf[key][1].reshape(-1)
        confirmation[key] = {
            "winner": significance.mean_ci(a),
            "kkbase": significance.mean_ci(b),
            **significance.compare(a, b),
            "difference_sd": float(np.std(a - b, ddof=1)),
        }
    result = {
        "opponents": list(arena.opponent_names),
        "styles": arena.styles,
        "archive": arena.archive_slots,
        "seconds": arena.seconds,
        "seed": seed,
        "config": {
            "candidates": k,
            "matches": rc.matches,
            "eta": rc.eta,
            "confirm_matches": rc.confirm_matches,
        },
        "matches_played": int(
            played.sum() * arena.columns + 2 * rc.confirm_matches * arena.columns
        ),
        "rounds": rounds,
        "winner": {
            "name": names[winner],
            "index": winner,
            "strategy": strategies[winner].tolist(),
            "is_kkbase": winner == 0,
        },
        "confirmation": confirmation,
    }
    keep(result=result)
    return result


def markdown(result: dict) -> str:
    """The race as Markdown: the confirmation first, then each round's standings."""
    c, w = result["confirmation"], result["winner"]
    f, g = c["fitness"], c["goals_against"]
    n = f["winner"]["n"]
    lines = [
        f"# Race of {result['config']['candidates']} candidates against "
        f"{', '.join(result['opponents'])}"
        + (f", {result['styles']} columns of fresh styles" if result["styles"] else "")
        + (f", the adversary's {result['archive']} archived attacks" if result["archive"] else ""),
        "",
        f"Winner: **{w['name']}**"
        + (" (KKBase itself: no candidate beat the seed)" if w["is_kkbase"] else ""),
        "",
        f"Confirmation on {n} fresh matches of {result['seconds']:g} s (the race did not select on "
        "them):",
        "",
        "| | winner | KKBase | difference [95 % CI] | paired p |",
        "| --- | --- | --- | --- | --- |",
    ]
    for label, x in (
        ("fitness per match", f),
        ("goals against per match", g),
        ("goals for per match", c["goals_for"]),
    ):
        lines.append(
            f"| {label} | {x['winner']['mean']:.3f} | {x['kkbase']['mean']:.3f} | "
            f"{x['mean_difference']:+.3f} [{x['difference_low']:+.3f}, "
            f"{x['difference_high']:+.3f}] | {significance.format_p(x['paired']['p'], 'nan')} |"
        )
    lines += ["", f"{result['matches_played']} matches in all.", ""]
    for rd in result["rounds"]:
        head = rd["contestants"][:8]
        n = len(rd["contestants"])
        lines.append(
            f"Round {rd['round']}: "
            + (f"{n} contestants" if n > 1 else "the one left")
            + (
                f", {rd['matches_per_opponent']} new matches each per opponent"
                if rd["matches_per_opponent"]
                else ""
            )
        )
        lines += [
            "",
            "| contestant | fitness | goals against | matches |",
            "| --- | --- | --- | --- |",
        ]
        lines += [
            f"| {x['name']} | {x['fitness']:.3f} | {x['goals_against']:.3f} | "
            f"{x['matches_per_opponent']} |"
            for x in head
        ]
        if len(rd["contestants"]) > len(head):
            lines.append(f"| ... {len(rd['contestants']) - len(head)} more | | | |")
        lines.append("")
    return "\n".join(lines)
