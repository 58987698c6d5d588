"""The map of the strategy box: is there a better defence than KKBase, and how much better?

``feaso search`` samples the nine-distance box with a scrambled Sobol sequence (scipy.stats.qmc),
adds KKBase, and races all the points against each opponent on fresh common matches
(``studies.race``: successive halving, then the winner against KKBase on confirmation matches
the race did not select on). It answers, per opponent, with a paired confidence interval on the
fitness and on the goals against, and the number of matches per candidate a difference of that
size needs to be seen (a two-sided paired test at 5 % with 80 % power).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats as sps
from scipy.stats import qmc

from feaso_jax.config import EvaluationConfig, RaceConfig
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.pfem import make_arena
from feaso_jax.studies import race
from feaso_jax.teams.home import KKBASE, LOWER, UPPER


def sobol_points(n: int, seed: int) -> np.ndarray:
    """``n`` scrambled Sobol points in the strategy box (n, 9), metres."""
    with warnings.catch_warnings():  # balance needs n a power of 2; any n is still a fine sample
        warnings.simplefilter("ignore", UserWarning)
        unit = qmc.Sobol(d=KKBASE.shape[0], scramble=True, seed=seed).random(n)
    return np.asarray(LOWER) + unit * (np.asarray(UPPER) - np.asarray(LOWER))


def matches_needed(difference: float, sd: float, alpha: float = 0.05, power: float = 0.8) -> int | None:
    """Paired matches for a two-sided t-test at ``alpha`` to see ``difference`` with ``power``
    (normal approximation, sd the standard deviation of the per-match differences)."""
    if not (math.isfinite(difference) and math.isfinite(sd)) or difference == 0 or sd <= 0:
        return None
    z = sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power)
    return int(math.ceil((z * sd / abs(difference)) ** 2))


def search(engine, opponents, points: int, rc: RaceConfig, seconds: float, seed: int, penalty_fraction: float = 0.5,
           batch_size: int = 0, mesh=None, on_round=None) -> dict:
    """Sobol ``points`` and KKBase raced against each opponent alone. Returns a JSON-able record
    with every opponent's race and its headline (difference, CI, p, matches needed)."""
    strategies = np.concatenate([np.asarray(KKBASE, np.float32)[None], sobol_points(points, seed).astype(np.float32)])
    names = ["KKBase"] + [f"sobol {i}" for i in range(points)]
    params = FitnessParams(penalty_fraction)
    out = {"points": points, "seconds": seconds, "seed": seed, "races": {}}
    for opp in opponents:
        cfg = EvaluationConfig(opponents=(opp,), match_seconds=seconds, penalty_fraction=penalty_fraction, batch_size=batch_size)
        arena = make_arena(engine, cfg, mesh)
        result = race.race(arena, strategies, names, rc, seed, params,
                           on_round=None if on_round is None else (lambda r, n, m, o=opp: on_round(o, r, n, m)))
        f = result["confirmation"]["fitness"]
        g = result["confirmation"]["goals_against"]
        result["headline"] = {
            "winner": result["winner"]["name"],
            "fitness_difference": f["mean_difference"], "fitness_low": f["difference_low"], "fitness_high": f["difference_high"],
            "fitness_p": f["paired"]["p"],
            "goals_against_difference": g["mean_difference"], "goals_against_low": g["difference_low"],
            "goals_against_high": g["difference_high"], "goals_against_p": g["paired"]["p"],
            "matches": f["winner"]["n"],
            "matches_needed": matches_needed(f["mean_difference"], f["difference_sd"]),
        }
        out["races"][opp] = result
    return out


def markdown(result: dict) -> str:
    lines = [f"# Search of {result['points']} Sobol points and KKBase ({result['seconds']:g} s matches, seed {result['seed']})", "",
             "Winner of each opponent's race against KKBase on fresh confirmation matches (paired, 95 % CI):", "",
             "| opponent | winner | matches | fitness difference | p | goals against difference | p | matches needed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for opp, r in result["races"].items():
        h = r["headline"]
        lines.append(f"| {opp} | {h['winner']} | {h['matches']} | {h['fitness_difference']:+.3f} [{h['fitness_low']:+.3f}, "
                     f"{h['fitness_high']:+.3f}] | {race.format_p(h['fitness_p'])} | {h['goals_against_difference']:+.3f} "
                     f"[{h['goals_against_low']:+.3f}, {h['goals_against_high']:+.3f}] | {race.format_p(h['goals_against_p'])} | "
                     f"{h['matches_needed'] if h['matches_needed'] is not None else '–'} |")
    lines.append("")
    for opp, r in result["races"].items():
        lines += [f"## {opp}", "", race.markdown(r)]
    return "\n".join(lines)
