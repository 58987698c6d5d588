"""One EA run played to its end in a run directory (``feaso evolve``): the initial population, or
the restore of the newest good checkpoint; after every generation a checkpoint, history.csv,
best.json and a line of metrics.jsonl; then, for a config with a ``[race]``, the final race of the
run's best candidates and the seed on fresh matches (``studies.race``), whose winner is best.json,
or for a multi-objective run its front re-measured on fresh matches and the pick
(``studies.front``); and the run's figures. Under ``jax.distributed`` every process plays every
match and the primary alone writes.

The caller owns the presentation: ``Hooks`` receive the status lines, each generation's metrics
row, the race's rounds, and are asked between generations whether to stop (by raising).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Callable

import jax
import numpy as np

from feaso_jax.config import Config
from feaso_jax.engine.stats import FitnessParams
from feaso_jax.errors import UserError
from feaso_jax.evaluation import distributed
from feaso_jax.evaluation.pfem import engine_for, make_arena, match_mesh
from feaso_jax.evolution.generation import Run, advance, state_shape
from feaso_jax.evolution.step import objectives_of, optimizer_of
from feaso_jax.studies import adversary_report, checkpoints
from feaso_jax.studies import front as front_mod
from feaso_jax.studies import race as race_mod
from feaso_jax.studies import run_dir as run_mod
from feaso_jax.studies.figures import optional
from feaso_jax.studies.plots import front_figure, run_figures
from feaso_jax.studies.progress import Rate, quiet, warnings_to


@dataclasses.dataclass
class Hooks:
    say: Callable[[str], None] = quiet  # a status line (the run's header, compiling, resumed)
    warn: Callable[[str], None] = quiet  # a warning (a damaged checkpoint set aside)
    generation: Callable[[dict], None] = quiet  # a generation's metrics row, after its checkpoint
    race_round: Callable[[int, int, int], None] = quiet  # (round, contestants, matches each)
    # (contestant, contestants) of the front race, before it plays
    front: Callable[[int, int], None] = quiet
    between: Callable[[], None] = quiet  # between generations and before the race: raise to stop


def front_line(front) -> dict:
    """The front's pick and hypervolume in one flat record (the last line of a multi-objective
    ``feaso evolve``)."""
    pick = front["contestants"][front["pick"]["index"]]
    out = {
        "picked": front["pick"]["name"],
        "rule": front["pick"]["rule"],
        "front": len(front["hypervolume"]["front"]),
        "hypervolume": front["hypervolume"]["value"],
        "matches": pick["measures"]["goals_against"]["n"],
    }
    for m in ("goals_against", "goals_for", "goal_difference"):
        out[m], out[f"kkbase_{m}"] = (
            pick["measures"][m]["mean"],
            front["contestants"][0]["measures"][m]["mean"],
        )
    return out


def race_line(race) -> dict:
    """The race's result in one flat record (the last line of ``feaso evolve``)."""
    f, g = race["confirmation"]["fitness"], race["confirmation"]["goals_against"]
    return {
        "winner": race["winner"]["name"],
        "matches": f["winner"]["n"],
        "fitness": f["winner"]["mean"],
        "kkbase_fitness": f["kkbase"]["mean"],
        "difference": f["mean_difference"],
        "low": f["difference_low"],
        "high": f["difference_high"],
        "p": f["paired"]["p"],
        "goals_against": g["winner"]["mean"],
        "kkbase_goals_against": g["kkbase"]["mean"],
    }


def done_sentence(out, summary: dict, plots: list) -> str:
    """A finished run in one sentence: its directory, its BSF against KKBase's fitness after the
    matches it played (``summary``: ``run_dir.state_summary``), where its best strategy and its
    ``plots`` are."""
    return (
        f"done: {out}  BSF {summary['bsf']:.3f} (KKBase {summary['kkbase']:.3f}) after "
        f"{summary['matches']} matches; best strategy {out}/best.json; plots in {out}/plots "
        f"({len(plots)} files)"
    )


def race_sentence(line: dict) -> str:
    """The race's result (``race_line``) in one sentence: the winner against KKBase on fresh
    matches, the paired difference with its interval and p, and the goals against."""
    return (
        f"race: winner {line['winner']}; on {line['matches']} fresh matches fitness "
        f"{line['fitness']:.3f} vs KKBase {line['kkbase_fitness']:.3f}, difference "
        f"{line['difference']:+.3f} [{line['low']:+.3f}, {line['high']:+.3f}], paired p = "
        f"{line['p']:.3g}; goals against {line['goals_against']:.3f} vs "
        f"{line['kkbase_goals_against']:.3f} (race.md)"
    )


def front_sentence(line: dict) -> str:
    """The raced front (``front_line``) in one sentence: its size and hypervolume over KKBase,
    and the pick's goals against and for next to KKBase's on fresh matches."""
    return (
        f"front: {line['front']} strategies, hypervolume {line['hypervolume']:.4f} over "
        f"KKBase; picked {line['picked']}: on {line['matches']} fresh matches goals against "
        f"{line['goals_against']:.3f} vs KKBase {line['kkbase_goals_against']:.3f}, goals for "
        f"{line['goals_for']:.3f} vs {line['kkbase_goals_for']:.3f} (front.md; feaso pick "
        "chooses another)"
    )


def play(cfg: Config, seed: int, out, resume: bool, hooks: Hooks = Hooks()) -> dict:
    """Play the run ``seed`` of ``cfg`` in ``out`` (created and locked by the caller) to its end,
    from its newest good checkpoint when ``resume``. Returns {"state": the final state (host
    copy), "race": the race record or None, "plots": the figures written (primary only)}."""
    primary = distributed.is_primary()
    mesh = match_mesh()
    arena = make_arena(
        engine_for(cfg.evaluation), cfg.evaluation, mesh, archive=cfg.adversary.columns
    )
    run = Run(cfg, seed, distributed.replicate(jax.random.PRNGKey(seed), mesh))
    per_gen = run.matches_per_generation
    where = f"{jax.devices()[0].device_kind} x {arena.devices}" + (
        f" over {jax.process_count()} processes" if jax.process_count() > 1 else ""
    )

    def header():  # said once the run is known to go on: a refused resume is one error line
        hooks.say(
            f"{cfg.ea.algorithm} on {where}: {cfg.ea.generations} generations of {per_gen} matches "
            f"of {cfg.evaluation.match_seconds:g} s, run dir {out}"
        )
        if arena.reference is not None:
            hooks.say(
                "KKBase's reference fitness per match (the tail counts from it): "
                + ", ".join(f"{n} {x:.3f}" for n, x in zip(arena.opponent_names, arena.reference))
            )

    rate = Rate()

    def checkpoint(state):
        local = distributed.host_local(state)
        if primary:
            checkpoints.save(out, local)
            run_mod.write_progress(out, local, arena.home)
        return local

    def report(local):
        if not primary:
            return
        g = int(local.generation)
        row = {**run_mod.state_summary(local), "time": round(time.time(), 3)}
        rate_eta = rate.update(g * per_gen, (cfg.ea.generations - g) * per_gen) if g else None
        if rate_eta:
            row["matches_per_s"], row["eta_s"] = round(rate_eta[0], 3), round(rate_eta[1], 1)
        run_mod.append_metrics(out, row)
        hooks.generation(row)

    if resume and checkpoints.checkpoint_steps(out):
        local = _restore(run, arena, out, primary, hooks)
        header()
        run.state = distributed.replicate(local, mesh)
        if primary:
            # the outputs of the state resumed from, whatever a crash left
            run_mod.write_progress(out, local, arena.home)
            run_mod.resume_metrics(out, local)
        hooks.say(f"resumed at generation {int(local.generation)}")
    else:
        if resume and primary:
            # no checkpoint survived: the lines of the attempt before go
            run_mod.resume_metrics(out)
        header()
        hooks.say("compiling and playing the initial population ...")
        advance([run], arena)
        local = checkpoint(run.state)
        report(local)
    # rates from the end of the initial population (or the restore)
    rate.update(int(local.generation) * per_gen, 0)
    while int(local.generation) < cfg.ea.generations:
        hooks.between()
        advance([run], arena)
        local = checkpoint(jax.block_until_ready(run.state))
        report(local)
    hooks.between()  # before the race: a resume goes on from its last finished round
    race, front, params = None, None, FitnessParams(cfg.evaluation.penalty_fraction)
    if cfg.adversary.population:  # the race plays the final hall of fame too
        arena = dataclasses.replace(arena, archive=np.asarray(local.archive))
    objectives = objectives_of(cfg)
    if objectives:  # a front: every member of it re-measured
        strategies, names = front_mod.contestants(
            local, arena.home.space, objectives, optimizer_of(cfg)[1].start, cfg.nsga2.start
        )
        hooks.say(
            f"front of {len(names) - 1} strategies and KKBase on {cfg.race.confirm_matches} fresh "
            "matches each per opponent ..."
        )
        front = front_mod.race_front(
            arena,
            strategies,
            names,
            objectives,
            cfg.race.confirm_matches,
            seed,
            params,
            progress=Path(out) / run_mod.FRONT_PROGRESS,
            writes=primary,
            on_contestant=hooks.front,
            aim=cfg.race.front_aim,
            replace_start_p=cfg.race.replace_start_p,
        )
    elif cfg.race.candidates:
        strategies, names = race_mod.run_contestants(*optimizer_of(cfg), local, cfg.race.candidates)
        hooks.say(f"race of {len(names)} candidates (KKBase among them) on fresh matches ...")
        race = race_mod.race(
            arena,
            strategies,
            names,
            cfg.race,
            seed,
            params,
            on_round=hooks.race_round,
            progress=Path(out) / run_mod.RACE_PROGRESS,
            writes=primary,
        )
    check = None
    if cfg.adversary.population:
        hooks.say("KKBase against the adversary's archive and fresh styles ...")
        check = adversary_report.check(arena, local, seed, cfg.adversary.report_matches, params)
    plots = []
    if primary:
        if race is not None:
            run_mod.write_race(out, race, arena.home)
        if front is not None:
            run_mod.write_front(out, front, arena.home)
        if check is not None:
            run_mod.write_adversary(out, check)
        plots = (
            optional(
                run_figures,
                local,
                Path(out) / "plots",
                race,
                arena.home,
                check,
                None if front is None else front["pick"]["strategy"],
            )
            or []
        )
        drawn = (
            optional(front_figure, front, Path(out) / "plots" / "front.png")
            if front is not None
            else None
        )
        plots += [drawn] if drawn is not None else []
    return {"state": local, "race": race, "adversary": check, "front": front, "plots": plots}


def _restore(run: Run, arena, out, primary: bool, hooks: Hooks):
    """The newest good checkpoint, host copy: the primary sets damaged checkpoints aside first
    (each a warning), then the other processes read the good one."""
    template = jax.tree.map(lambda a: np.zeros(a.shape, a.dtype), state_shape(run, arena))
    state, error = None, None
    for turn in ("primary", "others"):
        if (turn == "primary") == primary:
            with warnings_to(hooks.warn):
                try:
                    state = checkpoints.restore(out, template)
                except checkpoints.RunError as e:
                    error = e
        distributed.barrier(f"restore-{turn}")
    if not distributed.agree(error is None):
        raise UserError(error or "another process could not restore the run")
    return state
