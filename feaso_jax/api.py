"""The library's way in (``import feaso_jax``; docs/api.md): evolve a defence into a run
directory, benchmark a strategy against KKBase on fresh matches, play matches and get their
measures as arrays, and score a batch of strategy vectors for an optimizer of one's own;
``search``, the map of the strategy box; ``sweep``, a grid of EA settings x seeds as one batch.

``feaso evolve``, ``feaso benchmark``, ``feaso search`` and ``feaso sweep`` are these functions
with a progress display; nothing here prints. Before the first match a caller who wants the
command's matches bit for bit (and its speed on a CPU) calls ``feaso_jax.configure_cpu()``.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
from pathlib import Path
from typing import Callable

import numpy as np

from feaso_jax import files
from feaso_jax.config import Config, ConfigError, EvaluationConfig, replace
from feaso_jax.config import load as load_config
from feaso_jax.errors import UserError


def _config(config: Config | str | Path) -> Config:
    """A ``Config``, a TOML file or the name of a shipped config (``quick``, ``paper``, ...)."""
    if isinstance(config, Config):
        return config
    from feaso_jax import shipped

    return load_config(shipped.resolve(str(config), "config"))


@dataclasses.dataclass(frozen=True)
class EvolveResult:
    """A finished run: its directory, its final optimizer state, its answer (``best``: the race's
    winner where the config has a race, the front's pick for a multi-objective run, else the best
    strategy evaluated), the race record, the adversary's check (a co-evolving run), the raced
    front (a multi-objective run, ``studies.front``) and the figures written."""

    out: Path
    state: object
    best: object  # teams.strategy.Strategy
    race: dict | None
    adversary: dict | None
    plots: list
    front: dict | None = None

    @property
    def history(self) -> dict[str, np.ndarray]:
        """Per generation (row 0 the initial population): matches played so far, BSF, ASF, and
        KKBase's fitness under the same evaluation (``ea.history``)."""
        import jax

        h = jax.device_get(self.state.history)
        g = int(self.state.generation) + 1
        return {
            "generation": np.arange(g),
            "matches": np.asarray(h.matches[:g]),
            "bsf": np.asarray(h.bsf[:g]),
            "asf": np.asarray(h.asf[:g]),
            "kkbase": np.full(g, float(h.seed_fitness)),
        }


def evolve(
    config: Config | str | Path | None = None,
    out: str | Path = "runs/evolve",
    seed: int = 0,
    resume: bool = False,
    hooks=None,
) -> EvolveResult:
    """Play the EA run ``seed`` of ``config`` (a ``Config``, a TOML file or a shipped config's
    name; default ``quick``) in the run directory ``out`` to its end (``studies.evolve``): a
    fresh directory, or with ``resume`` the run already in ``out``
    from its newest good checkpoint (its own config and seed; ``config`` and ``seed`` are
    then not used). The directory is locked while the run plays (a cell of a sweep, its sweep
    too): a second writer is refused.
    Under ``jax.distributed`` every process calls it with the same arguments and the first
    writes. ``hooks``: a ``studies.evolve.Hooks`` (status lines, each generation's metrics,
    the race's rounds, a chance to stop between generations)."""
    from feaso_jax.evaluation import distributed
    from feaso_jax.studies import evolve as evolve_mod
    from feaso_jax.studies import run_dir
    from feaso_jax.teams.strategy import load_strategy

    hooks = hooks or evolve_mod.Hooks()
    out, primary, held, error = Path(out), distributed.is_primary(), [], None
    try:
        if resume:
            cfg, seed = run_dir.open_existing(out)
            if primary:
                sweep = run_dir.sweep_of(out)
                if sweep is not None:  # a cell of a sweep: not while the sweep plays it
                    held.append(files.lock(sweep, "sweep", run_dir.RunError))
                held.append(files.lock(out, "run", run_dir.RunError))
                changed = run_dir.check_setup(out)
                if changed:
                    hooks.warn(
                        "resuming on another setup than the run began on ("
                        + "; ".join(changed)
                        + "): the rest of the run plays other matches than an uninterrupted run "
                        "would"
                    )
        else:
            cfg = _config("quick" if config is None else config)
            if primary:
                held.append(run_dir.create(out, cfg, seed))
    except (ConfigError, files.OutputError) as e:
        error = e
    if not distributed.agree(error is None):  # every process stops if any refuses
        for lock in held:
            lock.close()
        raise UserError(error or "another process refused the run (see its message)")
    try:
        result = evolve_mod.play(cfg, seed, out, resume, hooks)
    finally:
        for lock in held:
            lock.close()
    return EvolveResult(
        out,
        result["state"],
        load_strategy(out / "best.json") if primary else None,
        result["race"],
        result["adversary"],
        result["plots"],
        result["front"],
    )


def benchmark(
    strategy,
    config: Config | str | Path | None = None,
    out: str | Path = "runs/benchmark",
    progress: Callable | None = None,
    on_kept: Callable | None = None,
    strategy_path: str | None = None,
    **settings,
) -> dict:
    """The paper's benchmark protocol (``studies.benchmark``) of ``strategy`` (a
    ``teams.strategy.Strategy``, a strategy file or a shipped strategy's name) written to the new
    directory ``out`` (benchmark.md, .json, .csv, matches.csv, the figures) and returned as a
    record. ``config``: a config with a ``[benchmark]`` table (default: the table's defaults);
    ``settings`` override its values (``opponents``, ``matches``, ``seconds``, ``seed``,
    ``styles``, ...). Each opponent's matches are kept in ``.OUT.partial`` as they are played,
    so the same call after a crash goes on from the opponents it finished (``on_kept(label)``
    is told of each); ``progress(label)`` gives an ``on_batch(done, total)`` callback per
    batch of matches; ``strategy_path`` is where the record says the strategy came from."""
    import jax

    from feaso_jax.engine.stats import FitnessParams
    from feaso_jax.evaluation.pfem import engine_for
    from feaso_jax.studies import benchmark as benchmark_mod
    from feaso_jax.studies import benchmark_report, provenance
    from feaso_jax.teams.strategy import strategy_dict

    strategy, path = _strategy(strategy)
    cfg = Config() if config is None else _config(config)
    cfg = replace(cfg, "benchmark", "benchmark()", **settings) if settings else cfg
    out = files.writable_output(Path(out))
    # the opponents played so far, until out is written
    partial = out.with_name(f".{out.name}.partial")
    held = files.lock(partial, "benchmark")
    try:
        t0 = time.perf_counter()
        result = benchmark_mod.run(
            engine_for(cfg.evaluation),
            strategy,
            cfg.benchmark,
            FitnessParams(cfg.evaluation.penalty_fraction),
            progress or (lambda label: None),
            progress_dir=partial,
            on_kept=on_kept,
        )
        result = {
            "strategy_path": strategy_path or path,
            "strategy": strategy_dict(strategy.x, strategy.team),
            "config": {
                **dataclasses.asdict(cfg.benchmark),
                "penalty_fraction": cfg.evaluation.penalty_fraction,
                "physics": cfg.evaluation.physics,
                "source": cfg.source,
            },
            "device": jax.devices()[0].device_kind,
            "wall_seconds": round(time.perf_counter() - t0, 3),
            "provenance": provenance.record(),
            **result,
        }
        benchmark_report.write(out, result)
    finally:
        held.close()
    shutil.rmtree(partial, ignore_errors=True)
    return result


def search(
    out: str | Path = "runs/search",
    resume: bool = False,
    on_start: Callable | None = None,
    on_round: Callable | None = None,
    source: str = "search()",
    **settings,
) -> tuple[dict, list[Path]]:
    """The map of the strategy box (``studies.search``): Sobol points of the home team's box and
    its seed (KKBase) raced against each opponent on fresh common matches, written to the new
    directory ``out`` (search.json, search.md, search.png) and returned as a record, with the
    files written. ``settings``: ``points``, ``home``, ``opponents``, ``matches``, ``eta``,
    ``confirm``, ``seconds``, ``seed``, ``batch_size``, ``physics`` (default
    ``studies.search.DEFAULTS``; ``source`` names where they came from in an error). With
    ``resume`` the search already in ``out`` goes on from its races' last finished rounds, with
    its own settings. The directory is locked while the search plays: a second writer is
    refused. ``on_start(setup, device)`` is told the settings and the device kind before the
    first match, ``on_round(opponent, round, contestants, matches each)`` of every round."""
    from feaso_jax.studies import search as search_mod

    unknown = sorted(set(settings) - set(search_mod.DEFAULTS))
    if unknown:
        raise UserError(
            f"search: unknown settings {', '.join(unknown)} (expected "
            f"{', '.join(search_mod.DEFAULTS)})"
        )
    if resume and settings:
        raise UserError(
            f"search: a resumed search keeps its own settings; drop {', '.join(settings)}"
        )
    setup = {**search_mod.DEFAULTS, **settings}
    setup["opponents"] = tuple(setup["opponents"])
    return search_mod.run(Path(out), setup, resume, source, on_start, on_round)


def sweep(
    config: str | Path | None = None,
    out: str | Path = "runs/sweep",
    resume: bool = False,
    hooks=None,
    overrides=(),
) -> tuple[dict, list[Path]]:
    """A grid (or one-at-a-time design) of EA settings x seeds played as one batch of matches
    (``studies.sweep``): ``config`` a sweep file (an experiment config plus a ``[sweep]`` table)
    or a shipped one's name (default ``sweep_quick``), ``overrides`` its ``TABLE.KEY=VALUE``
    changes (``--set``; kept in sweep.json), played into the new directory ``out`` (each cell a
    run directory under cells/), each cell's best re-evaluated against KKBase on fresh matches
    and summarised (summary.md, .csv, .json, plots/). With ``resume`` the sweep already in
    ``out`` goes on from its cells' last good checkpoints, with its own sweep file and
    settings. The directory is locked while the sweep plays: a second writer is refused.
    ``hooks``: a ``studies.sweep.Hooks`` (the plan, status lines, each generation's row, a
    chance to stop between generations). Returns the record of summary.json and the files
    written."""
    from feaso_jax import shipped
    from feaso_jax.studies import sweep as sweep_mod
    from feaso_jax.studies import sweep_file

    if resume and (config is not None or overrides):
        raise UserError(
            "sweep: a resumed sweep keeps its own sweep file and settings; drop config/overrides"
        )
    sw = None
    if not resume:
        path = shipped.resolve(str("sweep_quick" if config is None else config), "config")
        sw = sweep_file.load(str(path), (overrides,) if isinstance(overrides, str) else overrides)
    result = sweep_mod.run(Path(out), sw, resume, hooks or sweep_mod.Hooks())
    return json.loads(result["summary"].read_text()), result["files"]


def _strategy(strategy):
    """(the ``Strategy``, where it came from) of a Strategy, a strategy file, a run directory (its
    best.json) or a shipped strategy's name."""
    from feaso_jax.teams.strategy import Strategy, named_strategy

    if isinstance(strategy, Strategy):
        return strategy, f"a {strategy.team.name} strategy"
    file, loaded, _ = named_strategy(strategy)
    return loaded, str(file)


def _home(home, keys):
    """The home team and its per-match parameters: "base" (KKBase), "random" (KKRandom), a
    ``Strategy``, a strategy file or shipped strategy, or any team name."""
    from feaso_jax.teams import TEAMS, home_side, is_file_spec

    if isinstance(home, str) and (
        home in ("base", "random") or home in TEAMS or is_file_spec(home)
    ):
        return home_side(home, keys)
    strategy, _ = _strategy(home)
    return home_side("file", keys, strategy.x, strategy.team)


def play(
    home="base",
    opponent: str = "direct",
    n: int = 8,
    seconds: float = 300.0,
    seed: int = 0,
    physics: str = "ball",
    batch_size: int = 0,
) -> dict[str, np.ndarray]:
    """``n`` matches of ``home`` ("base", "random", a strategy file, a shipped strategy, a
    ``Strategy`` or any team name) against ``opponent``, match i with the key of ``feaso match
    --seed SEED``'s match i, in one batch. Returns each per-match measure
    (``engine.measures.MEASURES``: goals against and for, goal difference, points, fitness, ...)
    as an array (n,)."""
    import jax.numpy as jnp

    from feaso_jax.engine import rollout
    from feaso_jax.engine.measures import per_match
    from feaso_jax.engine.stats import FitnessParams
    from feaso_jax.evaluation.batching import play_batches
    from feaso_jax.evaluation.pfem import engine_for
    from feaso_jax.teams import get_team

    if not 1 <= n <= 10_000_000 or not 0 < seconds <= 3600:
        raise UserError(
            f"play: n must be in [1, 10000000] and seconds in (0, 3600], got n={n}, "
            f"seconds={seconds}"
        )
    engine = engine_for(EvaluationConfig(physics=physics))
    keys = rollout.match_keys(seed, jnp.arange(n))
    team, params = _home(home, keys)
    stats, _, _ = play_batches(
        engine, team, get_team(opponent), params, (), keys, seconds, batch_size
    )
    return per_match(stats, FitnessParams())


def fitness_function(
    opponents=("direct",),
    matches: int = 4,
    seconds: float = 120.0,
    home: str = "koalas",
    physics: str = "ball",
    batch_size: int = 0,
) -> Callable:
    """A batch fitness function for an optimizer of one's own (evosax, DEAP, pymoo, scipy):
    ``f(X, key) -> (n,)``, the mean fitness per match (Eq. 4; higher is better) of each row of
    ``X`` (n, d), a strategy of ``home``'s space (``home_space(...)`` gives its bounds), over
    ``matches`` matches of ``seconds`` s against each of ``opponents``. Every row plays the same
    matches, drawn from the JAX PRNG ``key`` (common random numbers: rows differ by their
    strategies alone); a new key gives new matches. Rows outside the box are clipped to it."""
    import jax
    import jax.numpy as jnp

    from feaso_jax.engine.stats import FitnessParams, fitness
    from feaso_jax.evaluation.pfem import engine_for, make_arena
    from feaso_jax.evaluation.pfem import play as play_arena

    ev = EvaluationConfig(
        home=home,
        opponents=tuple(opponents),
        match_seconds=seconds,
        physics=physics,
        batch_size=batch_size,
    )
    # the config's checks: teams, ranges
    replace(Config(evaluation=ev), "evaluation", "fitness_function()")
    if not 1 <= matches <= 100_000:
        raise UserError(f"fitness_function: matches must be in [1, 100000], got {matches}")
    arena = make_arena(engine_for(ev), ev)
    space, columns = arena.home.space, len(ev.opponents)

    def f(X, key) -> np.ndarray:
        x = jnp.atleast_2d(jnp.asarray(X, jnp.float32))
        if x.ndim != 2 or x.shape[-1] != space.dim:
            raise UserError(
                f"fitness_function: each row must have the {space.dim} parameters of {home} "
                f"({', '.join(space.names)})"
            )
        x = space.clip(x)
        n = x.shape[0]
        keys = jax.random.split(key, columns * matches)
        keys = jnp.asarray(
            jax.random.key_data(keys) if jnp.issubdtype(keys.dtype, jax.dtypes.prng_key) else keys
        )
        column = jnp.repeat(jnp.arange(columns), matches)
        cand = jnp.repeat(jnp.arange(n), columns * matches)
        all_keys, all_columns = jnp.tile(keys, (n, 1)), jnp.tile(column, n)
        stats = play_arena(arena, x[cand], arena.away(all_columns, all_keys), all_keys)
        return (
            np.asarray(fitness(stats, FitnessParams(ev.penalty_fraction)), np.float64)
            .reshape(n, -1)
            .mean(-1)
        )

    return f


def home_space(home: str = "koalas"):
    """The strategy space of ``home`` (names, units, bounds, X_seed): the box an outside optimizer
    searches (``space.lower``, ``space.upper``, ``space.x_seed``)."""
    from feaso_jax.teams import home_team

    return home_team(home).space
