"""Between the shipped robust-general (F) and the search's wings winner (W): which of the nine
distances make W concede less against `wings`, and is there a point between them that beats KKBase
against all five built-ins and the fresh styles at once?

128 points of the koalas box: KKBase, F, W, the segment F -> W at t = 1/8 .. 7/8, F with each one of
W's distances, W with each one of F's, and 100 random points (50 around F, 50 around the segment's
middle). Every point plays the benchmark's own matches of seed SEED (benchmark.match_keys and the
generalisation benchmark's style keys), so KKBase's numbers equal `feaso benchmark --seed SEED`'s:
MATCHES[opponent] per built-in and STYLE_MATCHES against each of STYLES fresh styles.

    python docs/results/wings-bridge/study.py SEED OUT.npz [--points N] [--against wings,...]
        [--scale F] [--strategies FILE...]

Writes every match's goals against and goals for per point and opponent (npz), and the points."""

import argparse
import json
from pathlib import Path

import feaso_jax

feaso_jax.configure_cpu()  # before JAX starts (the feaso command's CPU set-up; no-op on a GPU)

import jax.numpy as jnp
import numpy as np

from feaso_jax.config.tables import EvaluationConfig
from feaso_jax.engine.measures import per_match
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.evaluation.batching import play_batches
from feaso_jax.evaluation.pfem import engine_for
from feaso_jax.studies import benchmark, generalisation
from feaso_jax.teams import get_team
from feaso_jax.teams.home import HOME, SPACE, STRATEGY_NAMES
from feaso_jax.teams.styles import STYLES

MATCHES = {"wings": 1000, "direct": 500, "swarm": 500, "passing": 500, "champion": 500}
STYLES_N, STYLE_MATCHES, BATCH = 64, 16, 32768
HERE = "docs/results"


def vector(path):
    d = json.load(open(path))
    return np.array([d[n] for n in STRATEGY_NAMES], np.float32)


def points():
    f = vector("strategies/robust-general.json")
    w = vector(f"{HERE}/search-wings-passing-h200/wings-winner.json")
    lo, hi = np.asarray(SPACE.lo), np.asarray(SPACE.hi)
    rows, names = [np.asarray(SPACE.x_seed), f, w], ["KKBase", "F", "W"]
    for k in range(1, 8):
        rows.append(f + k / 8 * (w - f))
        names.append(f"t={k}/8")
    for g, n in enumerate(STRATEGY_NAMES):
        a, b = f.copy(), w.copy()
        a[g], b[g] = w[g], f[g]
        rows += [a, b]
        names += [f"F+W.{n}", f"W+F.{n}"]
    rng = np.random.default_rng(34)
    for j in range(100):
        centre = f if j < 50 else f + rng.uniform(0.3, 0.7) * (w - f)
        rows.append(
            np.clip(centre + rng.normal(0, 0.08 if j < 50 else 0.05, 9) * (hi - lo), lo, hi)
        )
        names.append(f"near F #{j}" if j < 50 else f"near mid #{j - 50}")
    return np.stack(rows).astype(np.float32), names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("seed", type=int, help="the benchmark seed whose matches are played")
    ap.add_argument("out", help="the .npz file written")
    ap.add_argument("--points", type=int, default=128, help="the first this many points")
    ap.add_argument("--against", default=",".join([*MATCHES, "styles"]), help="comma-separated")
    ap.add_argument("--scale", type=float, default=1.0, help="every match count times this")
    ap.add_argument("--strategies", nargs="*", help="KKBase, F and these files instead")
    args = ap.parse_args()
    x, names = points()
    if args.strategies:
        x = np.stack([x[0], x[1], *(vector(f) for f in args.strategies)])
        names = ["KKBase", "F", *(Path(f).stem for f in args.strategies)]
    x, names = x[: args.points], names[: args.points]
    p, against = len(x), args.against.split(",")
    engine = engine_for(EvaluationConfig())
    result = {"points": x, "names": np.array(names)}
    for opp in against:
        if opp == "styles":
            continue
        m = int(MATCHES[opp] * args.scale)
        keys = benchmark.match_keys(args.seed, opp, m)
        home = jnp.repeat(jnp.asarray(x), m, axis=0)
        stats, c, s = play_batches(
            engine, HOME, get_team(opp), home, (), jnp.tile(keys, (p, 1)), 300.0, BATCH
        )
        v = per_match(stats, FitnessParams())
        for meas in ("goals_against", "goals_for"):
            result[f"{opp}.{meas}"] = np.asarray(v[meas]).reshape(p, m)
        print(opp, p * m, "matches", f"compile {c:.0f} s play {s:.0f} s", flush=True)
        np.savez_compressed(args.out, **result)
    if "styles" in against:
        n_styles = max(1, int(STYLES_N * args.scale))
        per_style = max(1, int(STYLE_MATCHES * args.scale))
        styles = generalisation.draw_styles(args.seed, n_styles)
        keys, away = generalisation.style_matches(styles, per_style, args.seed)
        n = n_styles * per_style
        stats, c, s = play_batches(
            engine,
            HOME,
            STYLES,
            jnp.repeat(jnp.asarray(x), n, axis=0),
            jnp.tile(away, (p, 1)),
            jnp.tile(keys, (p, 1)),
            300.0,
            BATCH,
        )
        v = per_match(stats, FitnessParams())
        for meas in ("goals_against", "goals_for"):
            result[f"styles.{meas}"] = np.asarray(v[meas]).reshape(p, n_styles, per_style)
        result["styles"] = styles
        print("styles", p * n, "matches", f"compile {c:.0f} s play {s:.0f} s", flush=True)
        np.savez_compressed(args.out, **result)


if __name__ == "__main__":
    main()
