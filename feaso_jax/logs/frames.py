"""What a log reader yields: one ``LogFrame`` per logged moment, and a ``LogInfo`` about the match.

Coordinates are the simulator's: metres, x along the pitch towards the right team's goal, the
centre spot at the origin; the left team defends x < 0 (as the engine's home team does).
"""

from __future__ import annotations

import bz2
import dataclasses
import gzip
import io
import zlib
from pathlib import Path

import numpy as np

from feaso_jax import userfiles
from feaso_jax.logs.sexp import LogFormatError


@dataclasses.dataclass
class LogFrame:
    line: int  # line of the log it was read from
    time: float  # game time, s
    play_mode: str  # as the simulator names it
    stopped: bool  # ball dead (before kick-off, goal, game over): statistics are not counted
    score: tuple[int, int]  # (left, right)
    ball: tuple[float, float]  # x, y, m
    left: np.ndarray  # (n, 2) positions of the left team's connected players, by uniform number
    right: np.ndarray  # (m, 2)


@dataclasses.dataclass
class LogInfo:
    format: str  # "simspark" (rcssserver3d monitor log) or "rcg" (rcssserver 2D game log)
    field_length: float = 30.0
    field_width: float = 20.0
    teams: list = dataclasses.field(default_factory=lambda: [None, None])  # left, right names
    # uniform numbers seen
    players: list = dataclasses.field(default_factory=lambda: [set(), set()])
    # the sequence of modes, repeats merged
    play_modes: list = dataclasses.field(default_factory=list)
    score: tuple = (0, 0)
    frames: int = 0

    def saw(self, frame: LogFrame, left: dict, right: dict) -> None:
        """Count ``frame``, whose players by uniform number were ``left`` and ``right``."""
        self.players[0].update(left)
        self.players[1].update(right)
        self.frames += 1
        self.score = frame.score
        if not self.play_modes or self.play_modes[-1] != frame.play_mode:
            self.play_modes.append(frame.play_mode)


MAX_LINE = 16 << 20
"""16 MiB: the longest log line read (a full SimSpark scene is ~100 kB); a longer one is an error,
not a read without bound."""


def open_binary(path, stream=None):
    """A log's bytes, decompressed by its first bytes (gzip, bzip2 or plain): the regular file at
    ``path`` or, when given, ``stream``, an open buffered binary stream (an archive member) that
    ``path`` only names."""
    if stream is None:
        path = Path(path)
        head = userfiles.read_regular(
            path,
            3,
            "log",
            lambda message: LogFormatError(path, None, message),
            missing="no such file",
        )
    else:
        head = stream.peek(3)[:3]
    source = path if stream is None else stream
    codec = gzip if head[:2] == b"\x1f\x8b" else bz2 if head == b"BZh" else None
    if codec is not None:
        return codec.open(source, "rb")
    return path.open("rb") if stream is None else stream


def open_text(path, stream=None):
    """A log as a text stream of lines (``open_binary`` decoded as UTF-8)."""
    return io.TextIOWrapper(
        open_binary(path, stream), encoding="utf-8", errors="replace", newline=None
    )


def positions(players: dict[int, tuple[float, float]]) -> np.ndarray:
    """{uniform number: (x, y)} as an (n, 2) array in uniform-number order."""
    return np.array([players[k] for k in sorted(players)], np.float64).reshape(-1, 2)


def lines(path, stream=None):
    """(line number, text) of each line of a plain, gzip or bzip2 log (``open_text``); a damaged
    compressed stream is a ``LogFormatError`` at the line it breaks off."""
    with open_text(path, stream) as f:
        n = 0
        try:
            while True:
                text = f.readline(MAX_LINE + 1)
                if not text:
                    return
                n += 1
                if len(text) > MAX_LINE:
                    raise LogFormatError(
                        path, n, f"a line longer than {MAX_LINE >> 20} MiB: not a match log"
                    )
                yield n, text
        except (EOFError, OSError, zlib.error) as e:
            raise LogFormatError(path, n + 1, f"cannot read: {e}") from None
