"""Sweeps over EA settings and seeds (the paper's section 5.1 study), played as one batch.

A sweep file is an experiment config (its ``[ea]``, ``[evaluation]``, ``[es]`` and ``[cmaes]``
tables are the base setting every cell starts from) with a ``[sweep]`` table::

    [sweep]
    seeds = [0, 1, 2]                  # every setting runs once per seed
    design = "one_at_a_time"           # or "grid": every combination of the axes
    reevaluate_matches = 50            # fresh matches per opponent re-scoring each run's best
    batch_size = 0                     # matches per device call, 0 for a whole generation

    [sweep.axes.population]            # an axis: its name, then keys -> equal-length lists
    "ea.population" = [5, 10, 15]      # several keys move together (setting i takes value i)
    "ea.random_injections" = [1, 2, 3]
    [sweep.axes.mutation_rate]
    "ea.mutation_rate" = [0.1, 0.3, 0.5]

``one_at_a_time`` varies each axis alone with the others at the base setting, as section 5.1
did (population 5-15, then evaluations 1-5, then the mutation rate 0.1-0.5); a setting equal to
the base is the base. ``grid`` plays every combination.

Each (setting, seed) is a cell, and each cell is a ``feaso evolve`` run directory
(``cells/<setting>/seed=<s>/``: resumable with ``feaso evolve --resume``, benchmarkable with
``feaso benchmark --strategy``). All unfinished cells at the same generation that share opponents
and match length play that generation as one batched rollout (``evolution.generation.advance``); a
cell's matches do not depend on the pack, so each cell's history equals ``feaso evolve --seed s`` of
its setting. After the last generation every cell's best strategy and KKBase replay
``reevaluate_matches`` fresh matches per opponent on the benchmark's key stream (the same matches
for all): the EA's own BSF is the maximum of noisy estimates and overstates the best (the winner's
curse), the re-evaluation does not.

``run`` is the whole sweep in its directory: claimed (or, resumed, locked), every generation
played, the re-evaluation, the summary (``studies.sweep_report``). The caller owns the
presentation: ``Hooks`` receive the plan, the status lines and each generation's row, and are
asked before each generation whether to stop (by raising).
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax import config as config_mod
from feaso_jax import files
from feaso_jax.evaluation.pfem import engine_for, make_arena, match_mesh, play
from feaso_jax.evolution.generation import Run, advance, state_shape
from feaso_jax.studies import checkpoints, sweep_report
from feaso_jax.studies import run_dir as run_mod
from feaso_jax.studies.progress import Rate, quiet
from feaso_jax.studies.sweep_file import Setting, Sweep, SweepError, load


def create(root: Path, sw: Sweep):
    """A fresh sweep directory (refusing one that already holds a sweep or anything else); returns
    its lock (``files.lock``), to be held while the sweep writes it and its cells."""
    root = Path(root)

    def same():
        return (root / "sweep.toml").read_text() == sw.text and json.loads(
            (root / "sweep.json").read_text()
        ).get("overrides", []) == list(sw.overrides)

    held = files.claim_locked(root, "sweep.json", same, "sweep", SweepError)
    files.atomic_write(root / "sweep.toml", sw.text)
    info = {
        "source": sw.source,
        "design": sw.design,
        "seeds": list(sw.seeds),
        "axes": [a.name for a in sw.axes],
        "settings": [s.name for s in sw.settings],
        "overrides": list(sw.overrides),
        "feaso_jax": run_mod.VERSION,
        "provenance": run_mod.provenance.record(),
    }
    files.atomic_write(root / "sweep.json", json.dumps(info, indent=1) + "\n")
    return held


def open_existing(root: Path) -> Sweep:
    """The sweep in ``root`` (for --resume), read from its own copy of the sweep file."""
    root = Path(root)
    if not (root / "sweep.json").exists():
        raise SweepError(f"{root}: not a sweep directory (no sweep.json)")
    try:
        info = json.loads((root / "sweep.json").read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError, OSError) as e:
        raise SweepError(f"{root}/sweep.json: unreadable ({type(e).__name__})") from None
    overrides = info.get("overrides", []) if isinstance(info, dict) else None
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise SweepError(
            f"{root}/sweep.json: damaged (expected an object whose overrides are a list of "
            "TABLE.KEY=VALUE strings)"
        )
    return load(root / "sweep.toml", overrides)


@dataclasses.dataclass
class Cell:
    setting: Setting
    seed: int
    path: Path
    run: Run
    seconds: float = 0.0  # device time charged to this cell (its share of each batch, by env-steps)


def _arena_key(cfg: config_mod.Config):
    ev = cfg.evaluation
    reference = (ev.reference_matches, ev.penalty_fraction) if ev.tail_reference == "seed" else None
    return (
        ev.home,
        tuple(ev.opponents),
        ev.styles,
        cfg.adversary.columns,
        ev.match_seconds,
        ev.physics,
        reference,
    )


def open_cells(root: Path, sw: Sweep, mesh=None) -> tuple[list[Cell], dict]:
    """Every cell, restored from its newest good checkpoint where it has one (a damaged one is
    set aside with a warning, as ``feaso evolve --resume`` does), and the arenas by (home team,
    opponents, match length, physics)."""
    timing = _read_timing(root)
    arenas, templates, cells = {}, {}, []
    for setting in sw.settings:
        k = _arena_key(setting.cfg)
        if k not in arenas:
            arenas[k] = make_arena(
                engine_for(setting.cfg.evaluation),
                setting.cfg.evaluation,
                mesh,
                sw.batch_size,
                archive=setting.cfg.adversary.columns,
            )
        for seed in sw.seeds:
            path = sw.cell_dir(root, setting, seed)
            run = Run(setting.cfg, seed)
            try:
                resumable = run_mod.open_or_create(path, setting.cfg, seed)
            except run_mod.RunError as e:
                raise SweepError(str(e)) from None
            if resumable:
                if setting.cfg not in templates:
                    templates[setting.cfg] = jax.tree.map(
                        lambda a: np.zeros(a.shape, a.dtype), state_shape(run, arenas[k])
                    )
                try:
                    run.state = checkpoints.restore(path, templates[setting.cfg])
                    # in case the crash came between the two
                    run_mod.write_progress(path, run.state, arenas[k].home)
                except run_mod.RunError:  # every checkpoint damaged: the cell starts again
                    run.state = None
            cells.append(
                Cell(setting, seed, path, run, timing.get(str(path.relative_to(root)), 0.0))
            )
    return cells, arenas


def _read_timing(root: Path) -> dict:
    try:
        return json.loads((Path(root) / "timing.json").read_text())
    except (OSError, ValueError):
        return {}


def _game_seconds(cell: Cell, matches: int) -> float:
    """Game time of ``matches`` of the cell's (proportional to their env-steps)."""
    return matches * cell.setting.cfg.evaluation.match_seconds


def matches_total(cell: Cell) -> int:
    r = cell.run
    return r.matches_initial + r.cfg.ea.generations * r.matches_per_generation


def matches_done(cell: Cell) -> int:
    return 0 if cell.run.state is None else int(cell.run.state.history.matches[cell.run.generation])


def play_generation(
    root: Path, sw: Sweep, cells: list[Cell], arenas: dict
) -> tuple[int, list[Cell]]:
    """The next generation of the unfinished cells furthest behind (all of them, after a clean
    start), one batched rollout per arena; each cell's history and best strategy are written,
    and its state checkpointed every ``checkpoint_every`` generations and at the last. Returns
    (the generation played, the cells that played it)."""
    pending = [c for c in cells if not c.run.done]
    g = min(c.run.generation for c in pending)
    now = [c for c in pending if c.run.generation == g]
    for k in dict.fromkeys(_arena_key(c.setting.cfg) for c in now):
        group = [c for c in now if _arena_key(c.setting.cfg) == k]
        sizes = [c.run.matches_next() for c in group]
        t0 = time.perf_counter()
        advance([c.run for c in group], arenas[k])
        jax.block_until_ready([c.run.state for c in group])
        elapsed = time.perf_counter() - t0
        total = sum(_game_seconds(c, n) for c, n in zip(group, sizes))
        for c, n in zip(group, sizes):
            c.seconds += elapsed * _game_seconds(c, n) / total
    for c in now:
        local = jax.device_get(c.run.state)
        if c.run.done or (g + 1) % sw.checkpoint_every == 0:
            checkpoints.save(c.path, local)
        run_mod.write_progress(c.path, local, c.run.home)
    files.atomic_write(
        Path(root) / "timing.json",
        json.dumps({str(c.path.relative_to(root)): c.seconds for c in cells}, indent=1) + "\n",
    )
    return g + 1, now


# --- re-evaluation on fresh matches ----------------------------------------------------------


def reevaluate(sw: Sweep, cells: list[Cell], arenas: dict) -> dict:
    """KKBase and each cell's best strategy on ``reevaluate_matches`` fresh matches per opponent,
    the same keys for all (common random numbers). Returns {cell path: {"best": measures,
    "kkbase": measures}} with each measure per match (``engine.measures.per_match``)."""
    from feaso_jax.engine.measures import per_match
    from feaso_jax.engine.stats import FitnessParams
    from feaso_jax.studies.benchmark import match_keys

    out = {}
    n = sw.reevaluate_matches
    if n == 0:
        return out
    for k, arena in arenas.items():
        group = [c for c in cells if _arena_key(c.setting.cfg) == k]
        keys = jnp.concatenate([match_keys(sw.reevaluate_seed, o, n) for o in arena.opponent_names])
        column = jnp.repeat(jnp.arange(len(arena.opponent_names), dtype=jnp.int32), n)
        away = arena.away(column, keys)  # the named opponents only
        strategies = jnp.stack(
            [arena.home.space.x_seed] + [jnp.asarray(c.run.state.history.best) for c in group]
        )
        m, tiles = keys.shape[0], len(strategies)
        away = jax.tree.map(lambda a: jnp.tile(a, (tiles,) + (1,) * (a.ndim - 1)), away)
        stats = jax.device_get(
            play(arena, jnp.repeat(strategies, m, axis=0), away, jnp.tile(keys, (tiles, 1)))
        )
        for i, c in enumerate(group):
            values = per_match(stats, FitnessParams(c.setting.cfg.evaluation.penalty_fraction))
            out[str(c.path)] = {
                "kkbase": {q: v[:m] for q, v in values.items()},
                "best": {q: v[(i + 1) * m : (i + 2) * m] for q, v in values.items()},
            }
    return out


# --- the whole sweep -------------------------------------------------------------------------


@dataclasses.dataclass
class Hooks:
    """What the caller of ``run`` is told while the sweep plays; each does nothing unless given."""

    # the plan, once the cells are open: settings, seeds, runs, generations (the most any run
    # plays), matches (of every run, in all) and device
    start: Callable[[dict], None] = quiet
    say: Callable[[str], None] = quiet  # a status line (the plan, the re-evaluation)
    generation: Callable[[dict], None] = quiet  # a generation's row, once its cells are written
    # before each generation and before the re-evaluation: raise to stop
    between: Callable[[], None] = quiet


def run(root: Path, sw: Sweep | None, resume: bool = False, hooks: Hooks = Hooks()) -> dict:
    """The sweep ``sw`` in the new directory ``root``, or with ``resume`` the sweep already in
    ``root`` with its own sweep file and settings (``sw`` is then not used), each cell from its
    newest good checkpoint. The directory is claimed (``create``) or locked for the whole call: a
    second writer is refused. Every generation is played (``play_generation``), each cell's best
    re-evaluated (``reevaluate``) and the summary written (``sweep_report.write``). Returns
    {"root", "sweep", "cells", "files": the summary's files, "summary": summary.json's path}."""
    root = Path(root)
    if resume:
        sw = open_existing(root)
        held = files.lock(root, "sweep", SweepError)  # one process per sweep
    else:
        held = create(root, sw)
    try:
        # a cell's damaged checkpoint is set aside with a warning (``warnings.warn``)
        cells, arenas = open_cells(root, sw, match_mesh())
        device = f"{jax.devices()[0].device_kind} x {len(jax.devices())}"
        total = sum(matches_total(c) for c in cells)
        plan = {
            "settings": len(sw.settings),
            "seeds": len(sw.seeds),
            "runs": len(cells),
            "generations": max(c.run.cfg.ea.generations for c in cells),
            "matches": total,
            "device": device,
        }
        hooks.start(plan)
        hooks.say(
            f"sweep of {plan['settings']} settings x {plan['seeds']} seeds = {plan['runs']} runs "
            f"on {device}: {total} matches, dir {root}"
        )
        # the rate is timed from the end of the first batch (its compile), the wall time from here
        rate, t0 = Rate(), time.perf_counter()
        while not all(c.run.done for c in cells):
            hooks.between()
            g, played = play_generation(root, sw, cells, arenas)
            done = sum(matches_done(c) for c in cells)
            rate_eta = rate.update(done, total - done)
            row = {
                "generation": g,
                "runs": len(played),
                "runs_done": sum(c.run.done for c in cells),
                "matches": done,
                "total_matches": total,
                "best_bsf": max(float(c.run.state.history.best_fitness) for c in played),
            }
            if rate_eta:
                row["matches_per_s"], row["eta_s"] = round(rate_eta[0], 3), round(rate_eta[1], 1)
            hooks.generation(row)
        hooks.between()
        if sw.reevaluate_matches:
            hooks.say(
                f"re-evaluating {len(cells)} best strategies and KKBase on "
                f"{sw.reevaluate_matches} fresh matches per opponent ..."
            )
        fresh = reevaluate(sw, cells, arenas)
        written = sweep_report.write(root, sw, cells, fresh, time.perf_counter() - t0, device)
    finally:
        held.close()
    return {
        "root": root,
        "sweep": sw,
        "cells": cells,
        "files": written,
        "summary": root / "summary.json",
    }
