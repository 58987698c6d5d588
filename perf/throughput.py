"""Full matches (policies + referee + statistics) vs the bare physics, for each physics backend.

For each backend (``--physics``: mjx, ball) full matches and the backend's bare physics step
are measured in the same process at the same batch, each as one jitted ``lax.scan`` vmapped
over the batch, so their ratios (full/bare, and each backend's full matches to MJX's:
``speedup_vs_mjx``) are meaningful on a noisy machine. An env-step is one physics step (0.02 s)
of one match. Prints one JSON document.

    python perf/throughput.py --batch 256 1024 --seconds 20
    python perf/throughput.py --batch 32768 --decision-steps 1 5 10   # on a GPU
"""

from __future__ import annotations

import feaso_jax

feaso_jax.configure_cpu()  # the CLI's CPU set-up, before the engine's modules start JAX

import argparse
import copy
import dataclasses
import itertools
import json
import platform
import time

import jax
import jax.numpy as jnp
import mujoco

from feaso_jax import compile_cache
from feaso_jax.engine import physics, rollout
from feaso_jax.engine.model import load_engine
from feaso_jax.engine.params import PHYSICS, EngineParams
from feaso_jax.evaluation import batching
from feaso_jax.teams import get_team


def _compile(fn, *args):
    t0 = time.perf_counter()
    compiled = fn.lower(*args).compile()
    return compiled, time.perf_counter() - t0


def _timed(compiled, compile_s, *args, repeats):
    jax.block_until_ready(compiled(*args))  # warm-up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        best = min(best, time.perf_counter() - t0)
    return compile_s, best


def bare_physics(engine, batch, n_physics, repeats, contacts=True):
    """Env-steps/s of the engine's physics backend alone: the ball rolling among the 22 players
    standing in their kick-off formation.

    With ``contacts=False`` (the ``mjx`` backend only) MuJoCo's contact flag is off, which leaves
    the smooth dynamics and integration: the difference is the cost of collision detection and
    the contact solve."""
    backend = engine.physics
    if not contacts:
        m = copy.copy(engine.mj_model)
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        backend = physics.MjxPhysics(m)

    def roll(v):
        s = rollout.init(engine, jax.random.PRNGKey(0), ball_vel=jnp.stack([v, 0.5 * v]))

        def body(b, _):
            return backend.step(b, s.pos), None

        b, _ = jax.lax.scan(body, s.ball, None, length=n_physics)
        return b.pos

    speeds = jnp.linspace(-8.0, 8.0, batch)
    compile_s, run_s = _timed(*_compile(jax.jit(jax.vmap(roll)), speeds), speeds, repeats=repeats)
    return {"env_steps_per_s": batch * n_physics / run_s, "run_s": run_s, "compile_s": compile_s}


def full_matches(engine, batch, seconds, repeats, home, away):
    keys = rollout.match_keys(0, jnp.arange(batch))
    compiled = batching.compile_matches(engine, home, away, (), (), keys, seconds)
    compile_s, run_s = _timed(*compiled, (), (), keys, repeats=repeats)
    n_physics = engine.steps_for(seconds) * engine.params.decision_steps
    return {"env_steps_per_s": batch * n_physics / run_s, "run_s": run_s, "compile_s": compile_s, "n_physics": n_physics}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, nargs="+", default=[256])
    ap.add_argument("--seconds", type=float, default=20.0, help="game time per measured match, s")
    ap.add_argument("--decision-steps", type=int, nargs="+", default=[EngineParams().decision_steps])
    ap.add_argument("--physics", nargs="+", default=list(PHYSICS), help="physics backends to measure")
    ap.add_argument("--home", default="chaser")
    ap.add_argument("--opponent", default="chaser")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--no-cache", action="store_true", help="measure compile time without the persistent cache")
    args = ap.parse_args(argv)
    if not args.no_cache:
        compile_cache.enable()
    home, away = get_team(args.home), get_team(args.opponent)
    results = []
    for name, k, b in itertools.product(args.physics, args.decision_steps, args.batch):
        engine = load_engine(dataclasses.replace(EngineParams(), decision_steps=k, physics=name))
        full = full_matches(engine, b, args.seconds, args.repeats, home, away)
        bare = bare_physics(engine, b, full["n_physics"], args.repeats)
        row = {"physics": name, "batch": b, "decision_steps": k, "match_seconds": args.seconds, "full": full, "bare": bare,
               "ratio_full_to_bare": full["env_steps_per_s"] / bare["env_steps_per_s"]}
        if name == "mjx":
            no_contacts = bare_physics(engine, b, full["n_physics"], args.repeats, contacts=False)
            row["bare_without_contacts"] = no_contacts
            row["contact_share_of_bare"] = 1.0 - bare["env_steps_per_s"] / no_contacts["env_steps_per_s"]
        results.append(row)
    for row in results:  # each backend's full matches as a ratio to MJX's at the same batch, same process
        ref = next((r for r in results if r["physics"] == "mjx" and r["batch"] == row["batch"]
                    and r["decision_steps"] == row["decision_steps"]), None)
        if ref is not None:
            row["speedup_vs_mjx"] = row["full"]["env_steps_per_s"] / ref["full"]["env_steps_per_s"]
    dev = jax.devices()[0]
    print(
        json.dumps(
            {
                "device": dev.device_kind,
                "platform": dev.platform,
                "device_count": jax.device_count(),
                "jax": jax.__version__,
                "host": platform.node(),
                "home": args.home,
                "opponent": args.opponent,
                "results": results,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
