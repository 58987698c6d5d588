"""Real-simulator match logs: rcssserver3d (SimSpark) monitor logs and rcssserver 2D ``.rcg``
game logs, read into ``LogFrame``s and scored with the engine's statistics (docs/design.md §9)."""

from __future__ import annotations

from feaso_jax.logs import rcg, simspark
from feaso_jax.logs.frames import LogInfo, open_text
from feaso_jax.logs.sexp import LogFormatError


def detect(path) -> str:
    """"rcg" or "simspark" from the first line of the (plain or gzip) file."""
    with open_text(path) as f:
        try:
            first = f.readline(64)
        except (OSError, EOFError) as e:  # a truncated gzip stream
            raise LogFormatError(path, 1, f"cannot read: {e}") from None
    if first.startswith("ULG"):
        return "rcg"
    if first.startswith("((") or first.startswith("["):
        return "simspark"
    raise LogFormatError(path, 1, "neither a SimSpark monitor log ('((...') nor an rcssserver game log ('ULG...')")


def read(path):
    """(``LogInfo``, iterator of ``LogFrame``); the info fills in as the frames are read."""
    fmt = detect(path)
    info = LogInfo(fmt)
    return info, (rcg if fmt == "rcg" else simspark).read(path, info)
