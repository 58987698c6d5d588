"""Strategy files: JSON objects with the nine names of Table 1 (design.md §4), in metres.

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

from feaso_jax.teams.home import LOWER, STRATEGY_NAMES, UPPER


class StrategyFileError(ValueError):
    """A strategy file that cannot be used; the message is one line for the user."""


def load_strategy(path: str | os.PathLike) -> np.ndarray:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise StrategyFileError(f"{path}: no such strategy file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise StrategyFileError(f"{path}: cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise StrategyFileError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from None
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


def strategy_dict(x) -> dict:
    return {name: round(float(v), 6) for name, v in zip(STRATEGY_NAMES, np.asarray(x).tolist())}


def save_strategy(path: str | os.PathLike, x) -> None:
    """Write ``x`` atomically (a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(strategy_dict(x), indent=2) + "\n")
    os.replace(tmp, path)
