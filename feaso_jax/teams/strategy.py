"""Strategy files: JSON objects with the nine names of Table 1 (docs/design.md §4), in metres.

    {"lm_x": 9.0, "rm_x": 9.0, "ld_x": 4.0, "rd_x": 4.0, "ld_dy": 3.0, "rd_dy": 3.0,
     "cd_ball": 3.0, "ls_ball": 3.0, "rs_ball": 3.0}

``load_strategy`` refuses anything else with one line naming the file and the field.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from feaso_jax import userfiles
from feaso_jax.errors import UserError
from feaso_jax.teams.home import LOWER, STRATEGY_NAMES, UPPER


class StrategyFileError(UserError):
    """A strategy file that cannot be used; the message is one line for the user."""


def load_strategy(path: str | os.PathLike) -> np.ndarray:
    path = Path(path)
    text = userfiles.read_text(path, "strategy file", StrategyFileError)
    try:
        data = json.loads(text, object_pairs_hook=_unique_keys(path))
    except json.JSONDecodeError as e:
        raise StrategyFileError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from None
    except RecursionError:
        raise StrategyFileError(f"{path}: nested too deeply to be a strategy file") from None
    if not isinstance(data, dict):
        raise StrategyFileError(f"{path}: expected a JSON object with the fields {', '.join(STRATEGY_NAMES)}")
    unknown = sorted(set(data) - set(STRATEGY_NAMES))
    if unknown:
        raise StrategyFileError(f"{path}: field {unknown[0]!r}: unknown (expected {', '.join(STRATEGY_NAMES)})")
    x = []
    for name, lo, hi in zip(STRATEGY_NAMES, LOWER.tolist(), UPPER.tolist()):
        if name not in data:
            raise StrategyFileError(f"{path}: field {name!r}: missing")
        v = data[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise StrategyFileError(f"{path}: field {name!r}: expected a number of metres, got {json.dumps(v)}")
        if not lo <= v <= hi:
            raise StrategyFileError(f"{path}: field {name!r}: {v} is outside the bounds [{lo:g}, {hi:g}] m")
        x.append(float(v))
    return np.array(x, np.float32)


def _unique_keys(path):
    """A JSON object hook that refuses a field given twice (JSON would silently keep the last)."""

    def hook(pairs):
        seen = set()
        for k, _ in pairs:
            if k in seen:
                raise StrategyFileError(f"{path}: field {k!r}: given twice")
            seen.add(k)
        return dict(pairs)

    return hook


def strategy_dict(x) -> dict:
    return {name: round(float(v), 6) for name, v in zip(STRATEGY_NAMES, np.asarray(x).tolist())}


def save_strategy(path: str | os.PathLike, x) -> None:
    """Write ``x`` atomically (a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(strategy_dict(x), indent=2) + "\n")
    os.replace(tmp, path)
