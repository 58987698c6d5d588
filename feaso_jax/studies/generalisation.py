"""The generalisation benchmark: a strategy and KKBase against styles that no run trained on.

Five opponents are five points of how teams attack; a defence evolved against them can be
worse than KKBase between them. ``feaso benchmark --styles N`` draws N styles of the
attack-style space (``teams.styles``) from a stream of its own, (benchmark seed,
``STYLES_STREAM``, j), which no EA run, race or benchmark table plays (their keys have other
lengths or streams), and plays KKBase and the strategy on the same ``matches`` keys against each
(seed, ``STYLES_STREAM``, j, i): per style a paired test of goals against (and for, and the
fitness), Holm-corrected over the styles, then what a team facing an unknown opponent asks:

- the mean over all styles (every match paired, one paired t-test),
- the worst style of each (the style where it concedes most) and their goals against there,
- the share of styles where the strategy concedes significantly more, or fewer, after Holm,
- which style dimensions the difference follows (the rank correlation of each with it).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats as sps

from feaso_jax.engine import rollout
from feaso_jax.engine.measures import per_match
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.studies import significance
from feaso_jax.teams import home_side
from feaso_jax.teams.styles import STYLES

STYLES_STREAM = 0x57E5
"""First index after the seed of the generalisation benchmark's keys (benchmark tables use
``benchmark.BENCHMARK_STREAM``)."""

MEASURED = ("goals_against", "goals_for", "goal_difference", "points", "fitness")
"""The per-match measures kept per style (goals against decide; goals for say what it cost)."""


def draw_styles(seed: int, n: int) -> np.ndarray:
    """The benchmark's ``n`` styles (n, 13): style j uniform in the box from key (seed,
    STYLES_STREAM, j), so the first k styles are the same for every n >= k."""
    keys = rollout.match_keys(seed, STYLES_STREAM, jnp.arange(n))
    return np.asarray(jax.vmap(lambda k: STYLES.space.random(k, 1)[0])(keys))


def style_matches(styles: np.ndarray, matches: int, seed: int):
    """The generalisation benchmark's matches of seed ``seed``: ``matches`` keys per style, style
    by style, and each match's style (its away parameters), so that any home team played on
    them is paired with the benchmark's KKBase. Returns (keys (n x matches, 2), away (n x
    matches, 13))."""
    j, i = np.meshgrid(np.arange(styles.shape[0]), np.arange(matches), indexing="ij")
    keys = rollout.match_keys(seed, STYLES_STREAM, j.reshape(-1), i.reshape(-1))
    return keys, jnp.asarray(styles, jnp.float32)[j.reshape(-1)]


def play(
    engine,
    strategy,
    styles: np.ndarray,
    matches: int,
    seconds: float,
    seed: int,
    params: FitnessParams,
    batch_size: int = 0,
    on_batch=None,
) -> tuple[dict, float]:
    """KKBase and ``strategy`` (a ``teams.strategy.Strategy``) against every style, ``matches``
    common keys per style, as one batched rollout. Returns ({"KKBase" | "KKEvolved": {measure:
    (styles, matches)}}, play seconds)."""
    n = styles.shape[0]
    keys, away = style_matches(styles, matches, seed)
    home = jnp.concatenate(
        [home_side(spec, keys, strategy.x, strategy.team)[1] for spec in ("base", "file")]
    )
    stats, _, play_s = play_batches(
        engine,
        strategy.team,
        STYLES,
        home,
        jnp.concatenate([away, away]),
        jnp.concatenate([keys, keys]),
        seconds,
        batch_size,
        on_batch=on_batch,
    )
    values = per_match(stats, params)
    out = {
        team: {
            m: values[m][t * n * matches : (t + 1) * n * matches].reshape(n, matches)
            for m in MEASURED
        }
        for t, team in enumerate(("KKBase", "KKEvolved"))
    }
    return out, play_s


def summarise(styles: np.ndarray, samples: dict, confidence: float, alpha: float) -> dict:
    """Per style the paired comparisons of ``MEASURED`` (KKEvolved - KKBase), goals against
    Holm-corrected over the styles; and the summary of the module doc."""
    base, evolved = samples["KKBase"], samples["KKEvolved"]
    n = styles.shape[0]
    per_style = []
    for j in range(n):
        row = {"style": {k: round(float(v), 4) for k, v in zip(STYLES.space.names, styles[j])}}
        for m in MEASURED:
            row[m] = significance.compare(evolved[m][j], base[m][j], confidence)
            row[m]["kkbase"], row[m]["evolved"] = (
                float(base[m][j].mean()),
                float(evolved[m][j].mean()),
            )
        per_style.append(row)
    p_holm = significance.holm([r["goals_against"]["paired"]["p"] for r in per_style])
    for r, p in zip(per_style, p_holm.tolist()):
        d = r["goals_against"]["mean_difference"]
        r["p_holm"] = p
        r["verdict"] = (
            "worse" if p < alpha and d > 0 else "better" if p < alpha and d < 0 else "no difference"
        )
    overall = {
        m: significance.compare(evolved[m].reshape(-1), base[m].reshape(-1), confidence)
        for m in MEASURED
    }
    for m in MEASURED:
        overall[m]["kkbase"], overall[m]["evolved"] = (
            float(base[m].mean()),
            float(evolved[m].mean()),
        )
    against_b, against_e = base["goals_against"].mean(-1), evolved["goals_against"].mean(-1)
    diff = against_e - against_b
    worst = {
        "kkbase": {"style": int(np.argmax(against_b)), "goals_against": float(against_b.max())},
        "evolved": {"style": int(np.argmax(against_e)), "goals_against": float(against_e.max())},
        "largest_loss": {"style": int(np.argmax(diff)), "difference": float(diff.max())},
    }
    rho = {}
    for d, name in enumerate(STYLES.space.names):
        r = (
            sps.spearmanr(styles[:, d], diff).statistic
            if n > 2 and np.ptp(diff) > 0
            else float("nan")
        )
        rho[name] = float(r)
    verdicts = [r["verdict"] for r in per_style]
    return {
        "styles": n,
        "matches_per_style": int(base["goals_against"].shape[1]),
        "overall": overall,
        "worst": worst,
        "share_worse": verdicts.count("worse") / n,
        "share_better": verdicts.count("better") / n,
        "dimension_correlation": rho,
        "per_style": per_style,
    }


def axes_that_matter(summary: dict) -> tuple[str, str]:
    """The two style dimensions whose rank correlation with the difference is largest."""
    rho = summary["dimension_correlation"]
    order = sorted(rho, key=lambda k: -abs(rho[k]) if np.isfinite(rho[k]) else 0.0)
    return order[0], order[1]


def markdown(summary: dict, alpha: float) -> str:
    """The generalisation section of ``benchmark.md``."""
    o, w = summary["overall"], summary["worst"]
    ga, gf = o["goals_against"], o["goals_for"]

    def diff(c):
        return (
            f"{c['mean_difference']:+.3f} [{c['difference_low']:+.3f}, {c['difference_high']:+.3f}]"
        )

    n, m = summary["styles"], summary["matches_per_style"]
    lines = [
        f"## Fresh styles: {n} styles of the attack-style space, {m} matches each per team",
        "",
        "| over all styles | KKBase | KKEvolved | difference [CI] | paired p |",
        "| --- | --- | --- | --- | --- |",
        f"| goals against per match | {ga['kkbase']:.3f} | {ga['evolved']:.3f} | {diff(ga)} | "
        f"{significance.format_p(ga['paired']['p'])} |",
        f"| goals for per match | {gf['kkbase']:.3f} | {gf['evolved']:.3f} | {diff(gf)} | "
        f"{significance.format_p(gf['paired']['p'])} |",
        *(
            f"| {label} | {o[m]['kkbase']:.3f} | {o[m]['evolved']:.3f} | {diff(o[m])} | "
            f"{significance.format_p(o[m]['paired']['p'])} |"
            for m, label in (
                ("goal_difference", "goal difference per match"),
                ("points", "points per match"),
                ("fitness", "fitness per match"),
            )
        ),
        "",
        f"Worst style: KKBase concedes {w['kkbase']['goals_against']:.2f} per match (style "
        f"{w['kkbase']['style']}), KKEvolved {w['evolved']['goals_against']:.2f} (style "
        f"{w['evolved']['style']}); its largest loss to KKBase is "
        f"{w['largest_loss']['difference']:+.2f} goals against (style "
        f"{w['largest_loss']['style']}).",
        "",
        f"Styles where KKEvolved concedes significantly more (paired t-test, Holm over the {n} "
        f"styles, p < {alpha:g}): **{100 * summary['share_worse']:.0f} %**; significantly fewer: "
        f"**{100 * summary['share_better']:.0f} %**.",
    ]
    if gf["paired"]["p"] < alpha and gf["mean_difference"] < 0:
        lines += [
            "",
            f"It scores fewer goals than KKBase ({diff(gf)} per match): part of what it saves in "
            "defence it gives up in attack.",
        ]
    rho = summary["dimension_correlation"]
    top = [k for k in sorted(rho, key=lambda k: -abs(rho[k]) if np.isfinite(rho[k]) else 0.0)][:4]
    lines += [
        "",
        "The difference in goals against follows "
        + ", ".join(f"{k} (Spearman {rho[k]:+.2f})" for k in top)
        + ".",
    ]
    return "\n".join(lines) + "\n"
