"""Sweeps over EA settings and seeds (the paper's section 5.1 study), played as one batch.

A sweep file is an experiment config (its ``[ea]``, ``[evaluation]``, ``[es]`` and ``[cmaes]`` tables are the
base setting every cell starts from) with a ``[sweep]`` table::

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
``feaso benchmark --strategy``). All unfinished cells at the same generation that share
opponents and match length play that generation as one batched rollout
(``evolution.generation.advance``); a cell's matches do not depend on the pack, so each cell's history
equals ``feaso evolve --seed s`` of its setting. After the last generation every cell's best
strategy and KKBase replay ``reevaluate_matches`` fresh matches per opponent on the benchmark's
key stream (the same matches for all): the EA's own BSF is the maximum of noisy estimates and
overstates the best (the winner's curse), the re-evaluation does not.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import re
import time
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from feaso_jax import config as config_mod
from feaso_jax import files
from feaso_jax.errors import UserError
from feaso_jax.evaluation.pfem import engine_for, make_arena, play
from feaso_jax.evolution.generation import Run, advance, state_shape
from feaso_jax.studies import run_dir as run_mod

SWEPT_TABLES = ("ea", "evaluation", "es", "cmaes")
"""Tables whose keys an axis may move (a run's whole config)."""

DESIGNS = ("grid", "one_at_a_time")


class SweepError(UserError):
    """A sweep file or directory that cannot be used (one line; `feaso sweep` exits with 2)."""


@dataclasses.dataclass(frozen=True)
class Axis:
    name: str
    keys: tuple[str, ...]  # dotted "table.key"
    values: tuple[tuple, ...]  # setting i sets keys[j] to values[i][j]

    def label(self, cfg: config_mod.Config):
        """This axis's value in ``cfg`` (its first key's): a summary column, a plot's x."""
        table, key = self.keys[0].split(".")
        return getattr(getattr(cfg, table), key)


@dataclasses.dataclass(frozen=True)
class Setting:
    name: str  # the cell directory's name: "base" or "axis=value,axis=value"
    cfg: config_mod.Config


@dataclasses.dataclass(frozen=True)
class Sweep:
    source: str
    text: str  # the sweep file's text (copied into the sweep directory)
    base: config_mod.Config
    axes: tuple[Axis, ...]
    design: str
    seeds: tuple[int, ...]
    reevaluate_matches: int
    reevaluate_seed: int
    batch_size: int
    checkpoint_every: int
    settings: tuple[Setting, ...]
    overrides: tuple[str, ...] = ()  # --set TABLE.KEY=VALUE applied to the file (kept in sweep.json)

    def cell_dir(self, root: Path, setting: Setting, seed: int) -> Path:
        return Path(root) / "cells" / setting.name / f"seed={seed}"

    def values(self, setting: Setting) -> dict:
        """{axis name: its value in the setting}."""
        return {a.name: a.label(setting.cfg) for a in self.axes}


def _fail(source: str, what: str):
    raise SweepError(f"{source}: {what}")


def _axes(source: str, table) -> tuple[Axis, ...]:
    if not isinstance(table, dict) or not table:
        _fail(source, "empty grid: [sweep.axes] names no axis (add e.g. [sweep.axes.mutation_rate] with \"ea.mutation_rate\" = [0.1, 0.3, 0.5])")
    known = {t: [f.name for f in dataclasses.fields(config_mod.TABLES[t])] for t in SWEPT_TABLES}
    axes, seen = [], {}
    for name, keys in table.items():
        if not AXIS_NAME.fullmatch(name):
            _fail(source, f"axis {name!r}: an axis name is a file name of the sweep's plots and cells: letters, digits, "
                          "'_' and '-', starting with a letter, at most 64 characters")
        if not isinstance(keys, dict) or not keys:
            _fail(source, f"empty grid: axis {name!r} moves no key (expected [sweep.axes.{name}] with \"table.key\" = [values])")
        lists = []
        for dotted, vals in keys.items():
            table_name, _, key = dotted.partition(".")
            if table_name not in known or key not in known[table_name]:
                options = ", ".join(f"{t}.{k}" for t in SWEPT_TABLES for k in known[t])
                _fail(source, f"axis {name!r}: unknown axis key {dotted!r} (known: {options})")
            if dotted in seen:
                _fail(source, f"axis {name!r}: {dotted} is already moved by axis {seen[dotted]!r}")
            seen[dotted] = name
            if not isinstance(vals, list):
                _fail(source, f"axis {name!r}: {dotted}: expected a list of values, got {vals!r}")
            if not vals:
                _fail(source, f"empty grid: axis {name!r} has no values for {dotted}")
            lists.append(vals)
        if len({len(v) for v in lists}) != 1:
            _fail(source, f"axis {name!r}: its keys' lists differ in length ({', '.join(f'{k}: {len(v)}' for k, v in zip(keys, lists))})")
        values = tuple(zip(*lists))
        if len(set(map(repr, values))) != len(values):
            _fail(source, f"axis {name!r}: a value is listed twice")
        axes.append(Axis(name, tuple(keys), values))
    return tuple(axes)


AXIS_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
"""What an axis may be called: its name is a file name (plots/<axis>.png, cells/<axis>=<value>)."""

UNSAFE = re.compile(r"[^A-Za-z0-9._+=,-]")
"""Characters a cell's directory name does not take from a value (a path separator, a colon, a
space, ...): each becomes '_'."""

MAX_CELL_NAME = 200
"""The longest cell directory name, in characters (a file name holds 255 bytes); a longer one is
cut and ends with a digest of the whole."""


def _format(v) -> str:
    """A value as part of a cell's directory name: numbers as written, lists joined by '+',
    anything that is not a letter, a digit or one of ``._+=,-`` as '_'."""
    if isinstance(v, float):
        text = f"{v:g}"
    elif isinstance(v, (list, tuple)):
        text = "+".join(map(str, v))
    else:
        text = str(v)
    return UNSAFE.sub("_", text)


def _cell_name(text: str) -> str:
    """``text`` as one directory name under ``cells/``: never "." or "..", at most
    ``MAX_CELL_NAME`` characters."""
    if len(text) > MAX_CELL_NAME:
        text = text[: MAX_CELL_NAME - 17] + "~" + hashlib.sha256(text.encode()).hexdigest()[:16]
    return "_" + text if text.strip(".") == "" else text


def _settings(source: str, data: dict, axes: tuple[Axis, ...], design: str) -> tuple[config_mod.Config, tuple[Setting, ...]]:
    """The base config and every distinct setting (validated like an experiment file)."""

    def build(assignments: list[tuple[Axis, int]], name: str) -> config_mod.Config:
        d = copy.deepcopy(data)
        for axis, i in assignments:
            for dotted, v in zip(axis.keys, axis.values[i]):
                table, key = dotted.split(".")
                d.setdefault(table, {})[key] = v
        try:
            return config_mod.from_dict(d, f"{source} [{name}]", config_mod.REQUIRED)
        except config_mod.ConfigError as e:
            raise SweepError(str(e)) from None

    base = build([], "base")

    def name_of(assignments):
        return _cell_name(",".join(f"{a.name}={_format(a.values[i][0])}" for a, i in assignments)) if assignments else "base"

    if design == "grid":
        combos = [list(zip(axes, idx)) for idx in itertools.product(*(range(len(a.values)) for a in axes))]
    else:
        combos = [[]] + [[(a, i)] for a in axes for i in range(len(a.values))]
    settings, by_cfg = [], {}
    for assignments in combos:
        name = name_of(assignments)
        cfg = build(assignments, name)
        key = dataclasses.replace(cfg, source="")
        if key in by_cfg:  # one_at_a_time: an axis value equal to the base is the base
            continue
        if name in by_cfg.values():
            _fail(source, f"two settings would share the cell {name!r} (values that differ only in characters a "
                          "directory name cannot hold); give the axis values that differ in letters or digits")
        by_cfg[key] = name
        settings.append(Setting(name, dataclasses.replace(cfg, source=source)))
    return base, tuple(settings)


def parse(text: str, source: str, overrides=()) -> Sweep:
    """A ``Sweep`` from a sweep file's text with the ``--set`` ``overrides`` applied (any table,
    ``sweep`` included, e.g. ``sweep.seeds=[0, 1]``); every problem is a one-line ``SweepError``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{source}: not valid TOML: {e}") from None
    except ValueError:  # a number of more than 4 300 digits
        raise SweepError(f"{source}: holds a number too long to read") from None
    overrides = tuple(overrides)
    if overrides:
        try:
            data = config_mod.apply_overrides(data, overrides)
        except config_mod.ConfigError as e:
            raise SweepError(str(e)) from None
        source = f"{source} with --set {' '.join(overrides)}"
    sweep = data.pop("sweep", None)
    if not isinstance(sweep, dict):
        _fail(source, "no [sweep] table (a sweep file is an experiment config plus [sweep]; see experiments/sweep_quick.toml)")
    try:
        table = config_mod.read_table(config_mod.SweepTable, "sweep", sweep, source, nested=("axes",))
    except config_mod.ConfigError as e:
        raise SweepError(str(e)) from None
    axes_table = sweep.get("axes")
    if axes_table is None:
        _fail(source, "empty grid: [sweep] has no axes (add [sweep.axes.<name>] tables)")
    seeds = table.seeds
    if len(set(seeds)) != len(seeds):
        _fail(source, f"sweep.seeds: lists a seed twice: {list(seeds)}")
    if not all(-2**31 <= s < 2**31 for s in seeds):
        _fail(source, "sweep.seeds: every seed must be in [-2^31, 2^31)")
    if not -2**31 <= table.reevaluate_seed < 2**31:  # a key's seed is 32 bits: 2^32 would alias seed 0
        _fail(source, f"sweep.reevaluate_seed: must be in [-2^31, 2^31), got {table.reevaluate_seed}")
    if table.design not in DESIGNS:
        _fail(source, f'sweep.design: must be "grid" or "one_at_a_time", got {table.design!r}')
    for key, low in (("reevaluate_matches", 0), ("batch_size", 0), ("checkpoint_every", 1)):
        if getattr(table, key) < low:
            _fail(source, f"sweep.{key}: must be >= {low}, got {getattr(table, key)}")
    if table.reevaluate_matches == 1:
        _fail(source, "sweep.reevaluate_matches: must be 0 (no re-evaluation) or >= 2 (a confidence interval needs two)")
    if "race" in data:
        _fail(source, "a sweep re-evaluates each cell's best itself (sweep.reevaluate_matches); drop the [race] table")
    axes = _axes(source, axes_table)
    base, settings = _settings(source, data, axes, table.design)
    return Sweep(source, text, base, axes, table.design, seeds, table.reevaluate_matches, table.reevaluate_seed,
                 table.batch_size, table.checkpoint_every, settings=settings, overrides=overrides)


def load(path: str | Path, overrides=()) -> Sweep:
    return parse(config_mod.read_text(path, "sweep file", SweepError), str(path), overrides)


# --- the sweep directory ---------------------------------------------------------------------


def create(root: Path, sw: Sweep):
    """A fresh sweep directory (refusing one that already holds a sweep or anything else); returns
    its lock (``files.lock``), to be held while the sweep writes it and its cells."""
    root = Path(root)
    def same():
        return (root / "sweep.toml").read_text() == sw.text and json.loads((root / "sweep.json").read_text()).get("overrides", []) == list(sw.overrides)

    held = files.claim_locked(root, "sweep.json", same, "sweep", SweepError)
    files.atomic_write(root / "sweep.toml", sw.text)
    info = {"source": sw.source, "design": sw.design, "seeds": list(sw.seeds), "axes": [a.name for a in sw.axes],
            "settings": [s.name for s in sw.settings], "overrides": list(sw.overrides), "feaso_jax": run_mod.VERSION,
            "provenance": run_mod.provenance.record()}
    files.atomic_write(root / "sweep.json", json.dumps(info, indent=1) + "\n")
    return held


def open_existing(root: Path) -> Sweep:
    """The sweep in ``root`` (for --resume), read from its own copy of the sweep file."""
    root = Path(root)
    if not (root / "sweep.json").exists():
        raise SweepError(f"{root}: not a sweep directory (no sweep.json)")
    try:
        overrides = json.loads((root / "sweep.json").read_text()).get("overrides", [])
    except ValueError:
        raise SweepError(f"{root}/sweep.json: not valid JSON") from None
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
    return (ev.home, tuple(ev.opponents), ev.styles, cfg.adversary.columns, ev.match_seconds, ev.physics, reference)


def open_cells(root: Path, sw: Sweep, mesh=None) -> tuple[list[Cell], dict]:
    """Every cell, restored from its newest good checkpoint where it has one (a damaged one is
    set aside with a warning, as ``feaso evolve --resume`` does), and the arenas by (home team,
    opponents, match length, physics)."""
    timing = _read_timing(root)
    arenas, templates, cells = {}, {}, []
    for setting in sw.settings:
        k = _arena_key(setting.cfg)
        if k not in arenas:
            arenas[k] = make_arena(engine_for(setting.cfg.evaluation), setting.cfg.evaluation, mesh, sw.batch_size,
                                   archive=setting.cfg.adversary.columns)
        for seed in sw.seeds:
            path = sw.cell_dir(root, setting, seed)
            run = Run(setting.cfg, seed)
            try:
                resumable = run_mod.open_or_create(path, setting.cfg, seed)
            except run_mod.RunError as e:
                raise SweepError(str(e)) from None
            if resumable:
                if setting.cfg not in templates:
                    templates[setting.cfg] = jax.tree.map(lambda a: np.zeros(a.shape, a.dtype), state_shape(run, arenas[k]))
                try:
                    run.state = run_mod.restore(path, templates[setting.cfg])
                    run_mod.write_progress(path, run.state, arenas[k].home)  # in case the crash came between the two
                except run_mod.RunError:  # every checkpoint damaged: the cell starts again
                    run.state = None
            cells.append(Cell(setting, seed, path, run, timing.get(str(path.relative_to(root)), 0.0)))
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


def play_generation(root: Path, sw: Sweep, cells: list[Cell], arenas: dict) -> tuple[int, list[Cell]]:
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
            run_mod.save(c.path, local)
        run_mod.write_progress(c.path, local, c.run.home)
    files.atomic_write(Path(root) / "timing.json", json.dumps({str(c.path.relative_to(root)): c.seconds for c in cells}, indent=1) + "\n")
    return g + 1, now


# --- re-evaluation on fresh matches ----------------------------------------------------------


def reevaluate(sw: Sweep, cells: list[Cell], arenas: dict) -> dict:
    """KKBase and each cell's best strategy on ``reevaluate_matches`` fresh matches per opponent,
    the same keys for all (common random numbers). Returns {cell path: {"best": measures,
    "kkbase": measures}} with each measure per match (``engine.stats.per_match``)."""
    from feaso_jax.engine.stats import FitnessParams, per_match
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
        strategies = jnp.stack([arena.home.space.x_seed] + [jnp.asarray(c.run.state.history.best) for c in group])
        m, tiles = keys.shape[0], len(strategies)
        away = jax.tree.map(lambda a: jnp.tile(a, (tiles,) + (1,) * (a.ndim - 1)), away)
        stats = jax.device_get(play(arena, jnp.repeat(strategies, m, axis=0), away, jnp.tile(keys, (tiles, 1))))
        for i, c in enumerate(group):
            values = per_match(stats, FitnessParams(c.setting.cfg.evaluation.penalty_fraction))
            out[str(c.path)] = {"kkbase": {q: v[:m] for q, v in values.items()},
                                "best": {q: v[(i + 1) * m:(i + 2) * m] for q, v in values.items()}}
    return out
