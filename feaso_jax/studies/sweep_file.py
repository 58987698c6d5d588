"""A sweep file (docs/guide.md): an experiment config whose ``[sweep]`` table
(``config.SweepTable``) names the seeds, the design and the axes, read into the cells' settings
(``parse``, ``load``).

``one_at_a_time`` varies each axis alone with the others at the base setting, as the paper's
section 5.1 did; a setting equal to the base is the base. ``grid`` plays every combination.
Axis and cell names become directory names, so they are checked to stay inside the sweep's
directory (``AXIS_NAME``, ``UNSAFE``, ``MAX_CELL_NAME``).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import re
from pathlib import Path

from feaso_jax import config as config_mod
from feaso_jax.errors import UserError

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
    # --set TABLE.KEY=VALUE applied to the file (kept in sweep.json)
    overrides: tuple[str, ...] = ()

    def cell_dir(self, root: Path, setting: Setting, seed: int) -> Path:
        return Path(root) / "cells" / setting.name / f"seed={seed}"

    def values(self, setting: Setting) -> dict:
        """{axis name: its value in the setting}."""
        return {a.name: a.label(setting.cfg) for a in self.axes}


def _fail(source: str, what: str):
    raise SweepError(f"{source}: {what}")


def _axes(source: str, table) -> tuple[Axis, ...]:
    if not isinstance(table, dict) or not table:
        _fail(
            source,
            "empty grid: [sweep.axes] names no axis (add e.g. [sweep.axes.mutation_rate] with "
            '"ea.mutation_rate" = [0.1, 0.3, 0.5])',
        )
    known = {t: [f.name for f in dataclasses.fields(config_mod.TABLES[t])] for t in SWEPT_TABLES}
    axes, seen = [], {}
    for name, keys in table.items():
        if not AXIS_NAME.fullmatch(name):
            _fail(
                source,
                f"axis {name!r}: an axis name is a file name of the sweep's plots and cells: "
                "letters, digits, '_' and '-', starting with a letter, at most 64 characters",
            )
        if not isinstance(keys, dict) or not keys:
            _fail(
                source,
                f"empty grid: axis {name!r} moves no key (expected [sweep.axes.{name}] with "
                '"table.key" = [values])',
            )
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
            _fail(
                source,
                f"axis {name!r}: its keys' lists differ in length "
                f"({', '.join(f'{k}: {len(v)}' for k, v in zip(keys, lists))})",
            )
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


def _settings(
    source: str, data: dict, axes: tuple[Axis, ...], design: str
) -> tuple[config_mod.Config, tuple[Setting, ...]]:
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
        return (
            _cell_name(",".join(f"{a.name}={_format(a.values[i][0])}" for a, i in assignments))
            if assignments
            else "base"
        )

    if design == "grid":
        combos = [
            list(zip(axes, idx)) for idx in itertools.product(*(range(len(a.values)) for a in axes))
        ]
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
            _fail(
                source,
                f"two settings would share the cell {name!r} (values that differ only in "
                "characters a directory name cannot hold); give the axis values that differ in "
                "letters or digits",
            )
        by_cfg[key] = name
        settings.append(Setting(name, dataclasses.replace(cfg, source=source)))
    return base, tuple(settings)


def parse(text: str, source: str, overrides=()) -> Sweep:
    """A ``Sweep`` from a sweep file's text with the ``--set`` ``overrides`` applied (any table,
    ``sweep`` included, e.g. ``sweep.seeds=[0, 1]``); every problem is a one-line ``SweepError``."""
    data = config_mod.parse_toml(text, source, SweepError)
    overrides = tuple(overrides)
    if overrides:
        try:
            data = config_mod.apply_overrides(data, overrides)
        except config_mod.ConfigError as e:
            raise SweepError(str(e)) from None
        source = f"{source} with --set {' '.join(overrides)}"
    sweep = data.pop("sweep", None)
    if not isinstance(sweep, dict):
        _fail(
            source,
            "no [sweep] table (a sweep file is an experiment config plus [sweep]; see "
            "experiments/sweep_quick.toml)",
        )
    try:
        table = config_mod.read_table(
            config_mod.SweepTable, "sweep", sweep, source, nested=("axes",)
        )
    except config_mod.ConfigError as e:
        raise SweepError(str(e)) from None
    axes_table = sweep.get("axes")
    if axes_table is None:
        _fail(source, "empty grid: [sweep] has no axes (add [sweep.axes.<name>] tables)")
    seeds = table.seeds
    if len(set(seeds)) != len(seeds):
        _fail(source, f"sweep.seeds: lists a seed twice: {list(seeds)}")
    if not all(-(2**31) <= s < 2**31 for s in seeds):
        _fail(source, "sweep.seeds: every seed must be in [-2^31, 2^31)")
    # a key's seed is 32 bits: 2^32 would alias seed 0
    if not -(2**31) <= table.reevaluate_seed < 2**31:
        _fail(
            source, f"sweep.reevaluate_seed: must be in [-2^31, 2^31), got {table.reevaluate_seed}"
        )
    if table.design not in DESIGNS:
        _fail(source, f'sweep.design: must be "grid" or "one_at_a_time", got {table.design!r}')
    for key, low in (("reevaluate_matches", 0), ("batch_size", 0), ("checkpoint_every", 1)):
        if getattr(table, key) < low:
            _fail(source, f"sweep.{key}: must be >= {low}, got {getattr(table, key)}")
    if table.reevaluate_matches == 1:
        _fail(
            source,
            "sweep.reevaluate_matches: must be 0 (no re-evaluation) or >= 2 (a confidence interval "
            "needs two)",
        )
    if "race" in data:
        _fail(
            source,
            "a sweep re-evaluates each cell's best itself (sweep.reevaluate_matches); drop the "
            "[race] table",
        )
    axes = _axes(source, axes_table)
    base, settings = _settings(source, data, axes, table.design)
    return Sweep(
        source,
        text,
        base,
        axes,
        table.design,
        seeds,
        table.reevaluate_matches,
        table.reevaluate_seed,
        table.batch_size,
        table.checkpoint_every,
        settings=settings,
        overrides=overrides,
    )


def load(path: str | Path, overrides=()) -> Sweep:
    return parse(config_mod.read_text(path, "sweep file", SweepError), str(path), overrides)


# --- the sweep directory ---------------------------------------------------------------------
