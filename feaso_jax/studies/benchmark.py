"""The paper's benchmark protocol (section 5.3, Tables 10-14): does the evolved strategy defend
better?

Three variants of the home team, KKRandom (a new random strategy each match), KKBase (the seed
X_seed) and KKEvolved (a strategy file), play the same matches against each opponent: match i
against opponent o has the key ``match_keys(seed, BENCHMARK_STREAM, o, i)`` for all three
(common random numbers: the same kick-off, kick errors and falls wherever the play is the same),
so the difference between two home teams is tested match by match: a paired t-test, whose p
after Holm's correction over all the comparisons of the run decides "significant" (Table 11's
two-sample Welch test is reported beside it). The keys are a stream of their own, so no
benchmark match is one the EA saw: it is a re-evaluation on fresh matches, free of the winner's
curse of the EA's best-so-far.

The three teams' matches against one opponent are one batched rollout
(``evaluation.batching.play_batches``). Given a ``progress_dir``, each opponent's per-match measures
are kept there as soon as they are played, so a benchmark stopped by a crash or a kill and started
again goes on from the opponents it finished (an opponent played for another strategy or other
settings is played again).
"""

from __future__ import annotations

from pathlib import Path

import jax.numpy as jnp
import numpy as np

from feaso_jax import files
from feaso_jax.config import BenchmarkConfig
from feaso_jax.engine import rollout
from feaso_jax.engine.measures import MEASURES, per_match
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.studies import significance
from feaso_jax.teams import get_team, home_side, team_index

HOME_TEAMS = {"KKRandom": "random", "KKBase": "base", "KKEvolved": "file"}
"""The paper's three home variants -> ``teams.home_side`` spec."""

COMPARISONS = (("KKEvolved", "KKBase"), ("KKEvolved", "KKRandom"), ("KKBase", "KKRandom"))
"""Table 11's two comparisons, and Base vs Random (does this opponent punish a bad strategy?)."""

TESTED = ("goals_against", "goals_for", "goal_difference", "points", "fitness")
"""Measures compared between the home teams by t-tests (Table 11 tests the goals against; the
goals for say what a defence costs the attack, goal difference and points what it wins)."""

POWER = 0.8
"""The chance of detection behind each comparison's ``matches_needed``."""

BENCHMARK_STREAM = 0xBE4C
"""First index of every benchmark match key: (seed, BENCHMARK_STREAM, team, i), three indices
after the seed, while the EA's keys have four (generation, slot, replica, opponent), so the two
never meet."""


def match_keys(seed: int, opponent: str, matches: int):
    """The keys of the ``matches`` benchmark matches against ``opponent`` (the same whichever
    other opponents are benchmarked: the index is ``teams.team_index``)."""
    return rollout.match_keys(seed, BENCHMARK_STREAM, team_index(opponent), jnp.arange(matches))


def play_opponent(
    engine,
    opponent: str,
    strategy,
    matches: int,
    seconds: float,
    seed: int,
    params: FitnessParams,
    batch_size: int = 0,
    on_batch=None,
):
    """KKRandom, KKBase and KKEvolved (``strategy``, a ``teams.strategy.Strategy``: its team's
    random draws, its seed and its vector) against ``opponent`` on the same
    ``matches`` keys, as one batched rollout. Returns ({team: {measure: (matches,)}}, play s)."""
    keys = match_keys(seed, opponent, matches)
    params_per_team = [
        home_side(spec, keys, strategy.x, strategy.team)[1] for spec in HOME_TEAMS.values()
    ]
    stats, _, play_s = play_batches(
        engine,
        strategy.team,
        get_team(opponent),
        jnp.concatenate(params_per_team),
        (),
        jnp.concatenate([keys] * len(HOME_TEAMS)),
        seconds,
        batch_size,
        on_batch=on_batch,
    )
    values = per_match(stats, params)
    samples = {
        team: {m: v[i * matches : (i + 1) * matches] for m, v in values.items()}
        for i, team in enumerate(HOME_TEAMS)
    }
    return samples, play_s


def summarise(samples: dict, confidence: float, alpha: float) -> dict:
    """One opponent's table: per team, each measure's mean and CI (``significance.mean_ci``),
    the total goals against and the matches with a goal against; the ``COMPARISONS`` on the
    ``TESTED`` measures (``comparison``), which ``holm_correct`` then decides over the whole run."""
    teams = {}
    for team, s in samples.items():
        row = {m: significance.mean_ci(v[~np.isnan(v)], confidence) for m, v in s.items()}
        row["goals_against_total"] = int(s["goals_against"].sum())
        row["matches_with_goal_against"] = int(np.sum(~np.isnan(s["first_goal_against_s"])))
        teams[team] = row
    comparisons = [
        comparison(a, b, m, samples[a][m], samples[b][m], confidence, alpha)
        for a, b in COMPARISONS
        for m in TESTED
    ]
    return {"teams": teams, "comparisons": comparisons}


def comparison(a: str, b: str, measure: str, x, y, confidence: float, alpha: float) -> dict:
    """Home team ``a``'s per-match ``measure`` ``x`` against team ``b``'s ``y`` on the same
    seeds: ``significance.compare`` plus ``matches_needed``, the paired matches per team at
    which a paired t-test at ``alpha`` would see the observed mean difference with
    ``POWER`` (inf for no difference), from the sd of the per-match differences."""
    c = significance.compare(x, y, confidence)
    d = np.asarray(x, np.float64) - np.asarray(y, np.float64)
    needed = significance.matches_needed(float(d.std(ddof=1)), c["mean_difference"], alpha, POWER)
    return {"a": a, "b": b, "measure": measure, **c, "matches_needed": needed}


def holm_correct(tables: list[dict], alpha: float) -> list[dict]:
    """``tables`` with every comparison's ``p_holm``: its paired p (``paired.p``) after Holm's
    step-down correction over all the comparisons of all the tables (one benchmark run), and
    ``significant``: p_holm < ``alpha``. The paired test decides, since the home teams play
    the same seeds; the correction keeps the chance of any false "significant" in the run at
    most alpha. Returns new dicts; the input is not changed."""
    adjusted = iter(
        significance.holm([c["paired"]["p"] for t in tables for c in t["comparisons"]]).tolist()
    )
    out = []
    for t in tables:
        comparisons = []
        for c in t["comparisons"]:
            p = next(adjusted)
            comparisons.append({**c, "p_holm": p, "significant": bool(p < alpha)})
        out.append({**t, "comparisons": comparisons})
    return out


def opponent_plan(cfg: BenchmarkConfig) -> list[tuple[str, int]]:
    """(opponent, matches per home team), the training opponent first (Tables 10-11), the rest
    in the config's order (Tables 12-14)."""
    order = sorted(cfg.opponents, key=lambda o: o != cfg.training_opponent)
    return [
        (o, (cfg.training_matches or cfg.matches) if o == cfg.training_opponent else cfg.matches)
        for o in order
    ]


def _identity(
    engine, strategy, opponent: str, matches: int, seconds: float, seed: int, params: FitnessParams
) -> str:
    """A digest of everything that decides one opponent's benchmark matches."""
    return files.identity(
        strategy.x,
        [
            strategy.team.name,
            opponent,
            matches,
            seconds,
            seed,
            repr(params),
            repr(engine.params),
            list(MEASURES),
        ],
    )


def _kept(path: Path, identity: str):
    """The (samples, play seconds) kept in ``path`` for this identity, or None (an unreadable
    file too: the opponent is played again)."""
    try:
        saved = files.kept(path, identity)
        if saved is None:
            return None
        return {
            t: {m: np.asarray(v, np.float64) for m, v in s.items()}
            for t, s in saved["samples"].items()
        }, saved["play_seconds"]
    except (ValueError, KeyError, TypeError, AttributeError):
        return None


def run(
    engine,
    strategy,
    cfg: BenchmarkConfig,
    params: FitnessParams,
    progress=None,
    progress_dir: Path | None = None,
    on_kept=None,
) -> dict:
    """The whole protocol, then (``cfg.styles``) the generalisation benchmark
    (``studies.generalisation``). ``progress(label)`` gives an ``on_batch`` callback per
    opponent; ``progress_dir`` keeps each opponent's measures once played and takes back those
    of this benchmark (module doc), each announced by ``on_kept(opponent)``.

    Returns the result (``benchmark.json``'s content, with ``samples``: the per-match measures).
    """
    tables, samples, play_total = [], {}, 0.0
    for i, (opponent, matches) in enumerate(opponent_plan(cfg)):
        path = None if progress_dir is None else Path(progress_dir) / f"opponent-{i}.json"
        identity = _identity(engine, strategy, opponent, matches, cfg.seconds, cfg.seed, params)
        s, play_s, was_kept = _played(
            path,
            identity,
            lambda o=opponent, m=matches: play_opponent(
                engine,
                o,
                strategy,
                m,
                cfg.seconds,
                cfg.seed,
                params,
                cfg.batch_size,
                progress(o) if progress else None,
            ),
        )
        if was_kept and on_kept is not None:
            on_kept(opponent)
        samples[opponent] = s
        play_total += play_s
        tables.append(
            {
                "opponent": opponent,
                "training": opponent == cfg.training_opponent,
                "matches": matches,
                **summarise(s, cfg.confidence, cfg.alpha),
            }
        )
    result = {"tables": holm_correct(tables, cfg.alpha), "samples": samples}
    if cfg.styles:
        from feaso_jax.studies import generalisation

        styles = generalisation.draw_styles(cfg.seed, cfg.styles)
        path = None if progress_dir is None else Path(progress_dir) / "styles.json"
        identity = _identity(
            engine,
            strategy,
            f"styles {cfg.styles}",
            cfg.style_matches,
            cfg.seconds,
            cfg.seed,
            params,
        )
        label = f"{cfg.styles} styles"
        s, play_s, was_kept = _played(
            path,
            identity,
            lambda: generalisation.play(
                engine,
                strategy,
                styles,
                cfg.style_matches,
                cfg.seconds,
                cfg.seed,
                params,
                cfg.batch_size,
                progress(label) if progress else None,
            ),
        )
        if was_kept and on_kept is not None:
            on_kept(label)
        play_total += play_s
        result["generalisation"] = generalisation.summarise(styles, s, cfg.confidence, cfg.alpha)
        result["style_samples"] = s
    return {**result, "play_seconds": play_total}


def _played(path: Path | None, identity: str, play):
    """(samples, play seconds, True) kept in ``path`` under ``identity``, else ``play()``'s (kept
    there) and False."""
    kept = None if path is None else _kept(path, identity)
    if kept is not None:
        return (*kept, True)
    s, play_s = play()
    if path is not None:  # NaN first-goal times (no goal) kept as such
        files.keep(
            path,
            identity,
            {
                "play_seconds": play_s,
                "samples": {
                    t: {m: np.asarray(v).tolist() for m, v in x.items()} for t, x in s.items()
                },
            },
        )
    return s, play_s, False
