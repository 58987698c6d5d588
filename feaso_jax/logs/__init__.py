"""Real-simulator match logs: rcssserver3d (SimSpark) monitor logs and rcssserver 2D ``.rcg``
game logs, read into ``LogFrame``s and scored with the engine's statistics (docs/design.md §9)."""

from __future__ import annotations

import itertools

from feaso_jax.logs import rcg, simspark
from feaso_jax.logs.frames import LogInfo, open_text
from feaso_jax.logs.sexp import LogFormatError


def _format(first: str, path) -> str:
    if first.startswith("ULG"):
        return "rcg"
    if first.startswith("((") or first.startswith("["):
        return "simspark"
    raise LogFormatError(
        path, 1, "neither a SimSpark monitor log ('((...') nor an rcssserver game log ('ULG...')"
    )


def detect(path) -> str:
    """ "rcg" or "simspark" from the first line of the (plain, gzip or bzip2) file."""
    with open_text(path) as f:
        try:
            first = f.readline(64)
        except (OSError, EOFError) as e:  # a truncated gzip stream
            raise LogFormatError(path, 1, f"cannot read: {e}") from None
    return _format(first, path)


def read(path, rows=None):
    """(``LogInfo``, iterator of ``LogFrame``); the info fills in as the frames are read.

    ``rows``, when given, are the (line number, text) lines of the log that ``path`` names
    (``frames.lines`` of a file or an archive member, as ``logs.sources.match_logs`` yields
    them); they are read once, instead of opening ``path``."""
    if rows is None:
        fmt = detect(path)
    else:
        rows = iter(rows)
        first = next(rows, None)
        fmt = _format(first[1] if first else "", path)
        rows = itertools.chain([first], rows)
    info = LogInfo(fmt)
    return info, (rcg if fmt == "rcg" else simspark).read(path, info, rows)
