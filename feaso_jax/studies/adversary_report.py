"""Did the adversary find what beats the defences? (``adversary.json``, ``adversary.md`` and
``plots/adversary.png`` of a co-evolving run, ``evolution.adversary``.)

At the end of the run KKBase, the defence every run starts from, plays each attack of the
final archive and as many fresh styles of the attack-style space (at least ``MIN_FRESH``),
``adversary.report_matches`` matches each, on keys of their own (``REPORT_STREAM``). If the
adversary works, the archive's attacks score more against it than random styles do: the
difference of goals against per match with its confidence interval and Welch's test (the two
sets of matches are against different attacks, so they are not paired). The figure adds the
goals per match of each generation's best attack against the defences it played.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from feaso_jax.engine import rollout
from feaso_jax.engine.measures import per_match
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.evaluation.pfem import Arena, style_of
from feaso_jax.studies import significance
from feaso_jax.teams import home_side
from feaso_jax.teams.styles import STYLES

REPORT_STREAM = 0xADF0
"""First index after the seed of the report's keys: (seed, REPORT_STREAM, attack, i)."""
MIN_FRESH = 16
"""The fewest fresh styles the archive is compared with."""


def check(arena: Arena, state, seed: int, matches: int, params: FitnessParams) -> dict:
    """KKBase against the archive's attacks and fresh styles (module doc); a JSON-able record."""
    archive = np.asarray(state.archive, np.float32)
    k = archive.shape[0]
    fresh_n = max(k, MIN_FRESH)
    fresh = np.asarray(
        style_of(rollout.match_keys(seed, REPORT_STREAM, 0x5EED, jnp.arange(fresh_n)))
    )
    attacks = np.concatenate([archive, fresh])
    a, i = np.meshgrid(np.arange(k + fresh_n), np.arange(matches), indexing="ij")
    keys = rollout.match_keys(seed, REPORT_STREAM, a.reshape(-1), i.reshape(-1))
    _, home = home_side("base", keys, team=arena.home)
    stats, _, _ = play_batches(
        arena.engine,
        arena.home,
        STYLES,
        home,
        jnp.asarray(attacks[a.reshape(-1)]),
        keys,
        arena.seconds,
        arena.batch_size,
        arena.mesh,
    )
    goals = per_match(stats, params)["goals_against"].reshape(k + fresh_n, matches)
    archived, random = goals[:k].reshape(-1), goals[k:].reshape(-1)
    return {
        "matches_per_attack": matches,
        "seconds": arena.seconds,
        "archive": [
            {
                "style": dict(zip(STYLES.space.names, map(float, x))),
                "entered": int(e),
                "kkbase_goals_against": float(goals[j].mean()),
            }
            for j, (x, e) in enumerate(zip(archive, np.asarray(state.archive_generation)))
        ],
        "fresh_styles": fresh_n,
        "kkbase_vs_archive": significance.mean_ci(archived),
        "kkbase_vs_fresh": significance.mean_ci(random),
        "difference": significance.welch_difference(archived, random),
        "best_attack_goals": [float(x) for x in np.asarray(state.attack_goals)],
    }


def markdown(record: dict) -> str:
    """The check as a short page."""
    d, a, f = record["difference"], record["kkbase_vs_archive"], record["kkbase_vs_fresh"]
    verdict = (
        "the adversary's attacks score more against KKBase than random styles do"
        if d["low"] > 0
        else "no better than random styles against KKBase"
        if d["high"] >= 0 and d["low"] <= 0
        else "the adversary's attacks score less against KKBase than random styles do"
    )
    lines = [
        "# The adversary's archive against KKBase",
        "",
        f"KKBase against each of the {len(record['archive'])} archived attacks and "
        f"{record['fresh_styles']} fresh styles, {record['matches_per_attack']} matches of "
        f"{record['seconds']:g} s each:",
        "",
        "| opponents | goals against per match [95 % CI] | matches |",
        "| --- | --- | --- |",
        f"| the archive | {a['mean']:.3f} [{a['low']:.3f}, {a['high']:.3f}] | {a['n']} |",
        f"| fresh styles | {f['mean']:.3f} [{f['low']:.3f}, {f['high']:.3f}] | {f['n']} |",
        "",
        f"Difference {d['mean']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}] goals per match, "
        f"Welch p = {significance.format_p(d['welch_p'])}: {verdict}.",
        "",
        "| archived attack | entered in generation | KKBase's goals against |",
        "| --- | --- | --- |",
    ]
    lines += [
        f"| {j} | {x['entered'] if x['entered'] >= 0 else 'start (a fresh style)'} | "
        f"{x['kkbase_goals_against']:.3f} |"
        for j, x in enumerate(record["archive"])
    ]
    return "\n".join(lines) + "\n"
