"""Experiment configs: TOML files in ``experiments/`` with these tables, every value named,
with a unit and a default (the paper's Table 9 where it gives one).

    [ea]          the optimizer: the paper's GA ("feaso"), an evolution strategy ("es") or
                  CMA-ES ("cmaes"), and whether survivors are re-evaluated
    [evaluation]  how a candidate is scored: opponents, replicas p, match length (PFEM, Table 4),
                  common random numbers, the aggregate selection uses
    [es]          the evolution strategy's own settings (used when ea.algorithm = "es")
    [cmaes]       CMA-ES's own settings (used when ea.algorithm = "cmaes")
    [nsga2]       NSGA-II's objectives and settings (used when ea.algorithm = "nsga2")
    [race]        the final race of a run's best candidates on fresh matches (its answer)
    [adversary]   co-evolution: an attack population on the attack-style space that searches
                  for what beats the current defences, and its hall of fame
    [benchmark]   ``feaso benchmark``: the paper's section 5.3 protocol (opponents, matches)

An unknown table or key, a missing required key, a value of the wrong type or out of range is a
``ConfigError`` naming the file and the key (``feaso`` turns it into one line and exit code 2).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from feaso_jax import userfiles
from feaso_jax.config.check import ConfigError, check
from feaso_jax.config.tables import (
    DOCUMENTED,
    TABLES,
    AdversaryConfig,
    BenchmarkConfig,
    CMAESConfig,
    Config,
    EAConfig,
    ESConfig,
    EvaluationConfig,
    NSGA2Config,
    RaceConfig,
    SearchTable,
    SweepTable,
    toml_value,
)
from feaso_jax.userfiles import FLOAT32_MAX

__all__ = [
    "AdversaryConfig",
    "BenchmarkConfig",
    "CMAESConfig",
    "Config",
    "ConfigError",
    "EAConfig",
    "ESConfig",
    "EvaluationConfig",
    "NSGA2Config",
    "RaceConfig",
    "SearchTable",
    "SweepTable",
    "TABLES",
    "apply_overrides",
    "field_docs",
    "from_dict",
    "load",
    "parse_toml",
    "read_table",
    "read_text",
    "reference_markdown",
    "replace",
]


def _short(value) -> str:
    """``value`` for an error line: its repr, cut at 80 characters (a number of more than
    4 300 digits has none)."""
    try:
        text = repr(value)
    except ValueError:
        return "a value holding a number too long to print"
    return text if len(text) <= 80 else text[:77] + "..."


def _coerce(where: str, f: dataclasses.Field, value: Any):
    want = f.type
    if want == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {_short(value)}")
        return value
    if want == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_short(value)}")
        if abs(value) >= 2**63:
            raise ConfigError(
                f"{where}: expected an integer of at most 19 digits, got one of "
                f"{len(str(abs(value)))}"
            )
        return value
    if want == "float":
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise ConfigError(f"{where}: expected a number, got {_short(value)}")
        if abs(value) > FLOAT32_MAX:
            raise ConfigError(
                f"{where}: {float(value):g} is more than float32 holds (±{FLOAT32_MAX:.4g})"
            )
        return float(value)
    if want == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_short(value)}")
        return value
    if want == "tuple[int, ...]":
        if (
            not isinstance(value, list)
            or not value
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in value)
        ):
            raise ConfigError(
                f"{where}: expected a non-empty list of integers, got {_short(value)}"
            )
        if any(abs(x) >= 2**63 for x in value):
            raise ConfigError(f"{where}: expected integers of at most 19 digits")
        return tuple(value)
    if want == "tuple[str, ...]":
        if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
            raise ConfigError(f"{where}: expected a non-empty list of strings, got {_short(value)}")
        return tuple(value)
    raise AssertionError(f"unhandled config type {want}")


def read_table(cls, table: str, value, source: str, nested: tuple[str, ...] = ()):
    """The TOML table ``[table]`` as the frozen dataclass ``cls``: every key one of its fields
    or one of the ``nested`` sub-tables (read by the caller, skipped here), every value of the
    field's type (the one reader of experiment configs and sweep files; ranges are checked by
    their owners)."""
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: {table}: expected a table [{table}]")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in value:
        if key not in fields and key not in nested:
            raise ConfigError(
                f"{source}: unknown key {table}.{key} (known: {', '.join([*fields, *nested])})"
            )
    return cls(
        **{
            key: _coerce(f"{source}: {table}.{key}", fields[key], v)
            for key, v in value.items()
            if key in fields
        }
    )


def from_dict(data: dict, source: str = "<dict>", required=()) -> Config:
    """Build and validate a ``Config`` from parsed TOML: every table and key must be known, the
    ``required`` ones ("table.key") present, every value of its type and in range."""
    for table in data:
        if table not in TABLES:
            raise ConfigError(
                f"{source}: unknown table [{table}] (expected "
                f"{', '.join(f'[{t}]' for t in TABLES)})"
            )
    tables = {
        table: read_table(TABLES[table], table, value, source) for table, value in data.items()
    }
    for dotted in required:
        table, key = dotted.split(".")
        if key not in data.get(table, {}):
            raise ConfigError(f"{source}: missing key {dotted}")
    cfg = Config(**tables, source=source)
    check(cfg, source)
    return cfg


REQUIRED = ("ea.generations", "evaluation.opponents")
"""Keys an experiment file must state (the others default to Table 9's values)."""


def replace(cfg: Config, table: str, source: str, **values) -> Config:
    """``cfg`` with some values of one table replaced (command-line flags), validated again;
    ``source`` names where the values came from in an error."""
    new = dataclasses.replace(cfg, **{table: dataclasses.replace(getattr(cfg, table), **values)})
    check(new, source)
    return new


def read_text(path: str | Path, what: str = "config file", error=ConfigError) -> str:
    """The text of ``path`` (``userfiles.read_text``: a regular UTF-8 file of at most 1 MiB), or
    ``error`` with one line."""
    return userfiles.read_text(path, what, error)


def apply_overrides(data: dict, overrides, source: str = "--set") -> dict:
    """``data`` (parsed TOML) with each ``TABLE.KEY=VALUE`` of ``overrides`` set (``--set``): the
    value is read as TOML (``50``, ``0.3``, ``true``, ``"direct"``, ``["direct", "champion"]``), a
    bare word as a string. Validated afterwards like the file itself."""
    data = {t: dict(v) if isinstance(v, dict) else v for t, v in data.items()}
    for item in overrides:
        key, eq, value = item.partition("=")
        table, dot, name = key.strip().partition(".")
        if not eq or not dot or not table or not name or "." in name:
            raise ConfigError(f"{source} {item!r}: expected TABLE.KEY=VALUE, e.g. ea.population=50")
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = value.strip()
        except ValueError:  # a number of more than 4 300 digits
            raise ConfigError(f"{source} {key.strip()}: a number too long to read") from None
        if not isinstance(data.setdefault(table, {}), dict):
            raise ConfigError(f"{source} {item!r}: {table} is not a table")
        data[table][name] = parsed
    return data


def load(path: str | Path, required=REQUIRED, overrides=()) -> Config:
    """Read and validate an experiment TOML file that states the ``required`` keys, with the
    ``--set`` ``overrides`` applied (the config's ``source`` names them)."""
    path = Path(path)
    data = parse_toml(read_text(path), str(path))
    source = str(path) + "".join(f" --set {o}" for o in overrides)
    return from_dict(apply_overrides(data, overrides), source, required)


def parse_toml(text: str, source: str, error=ConfigError) -> dict:
    """``text`` as TOML, or ``error`` with one line naming ``source``: not TOML, nested too deeply
    for Python's parser, or a number too long to read (the one reader of configs and sweep
    files)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{source}: not valid TOML: {e}") from None
    except RecursionError:
        raise error(f"{source}: nested too deeply to be a config") from None
    except ValueError:  # a number of more than 4 300 digits
        raise error(f"{source}: holds a number too long to read") from None


def field_docs() -> dict[str, list[tuple[str, str, Any, str]]]:
    """Every documented table's fields as (name, type, default, docstring), read from
    ``config.tables``' source (a field's docstring is the string literal under it): the source
    of docs/config.md."""
    import ast
    import inspect

    from feaso_jax.config import tables

    tree = ast.parse(inspect.getsource(tables))
    classes = {node.name: node for node in tree.body if isinstance(node, ast.ClassDef)}
    out = {}
    for table, cls in DOCUMENTED.items():
        body = classes[cls.__name__].body
        docs = {}
        for a, b in zip(body, body[1:]):
            if (
                isinstance(a, ast.AnnAssign)
                and isinstance(b, ast.Expr)
                and isinstance(b.value, ast.Constant)
            ):
                docs[a.target.id] = " ".join(b.value.value.split())
        out[table] = [
            (f.name, f.type, f.default, docs.get(f.name, "")) for f in dataclasses.fields(cls)
        ]
    return out


def reference_markdown() -> str:
    """The config reference table of docs/config.md, generated from the dataclasses."""
    lines = []
    for table, fields in field_docs().items():
        lines += [
            f"### [{table}]",
            "",
            "| key | type | default | meaning |",
            "| --- | --- | --- | --- |",
        ]
        for name, typ, default, doc in fields:
            lines.append(
                f"| `{name}` | {typ} | `{toml_value(default)}` | {doc.replace('|', '/')} |"
            )
        lines.append("")
    return "\n".join(lines)
