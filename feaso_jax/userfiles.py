"""Reading a file the user names (a config, a sweep file, a strategy): a regular file only (not
a FIFO, a device or a directory), at most ``MAX_BYTES``, UTF-8; each failure is one line."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from feaso_jax.errors import UserError

MAX_BYTES = 1 << 20
"""1 MiB: a config or strategy file is a few hundred bytes; anything larger is a mistake."""

FLOAT32_MAX = 3.4028234663852886e38
"""The largest float32: every number of a config or a strategy file ends up in float32 arrays,
so a larger one is refused where it is read."""


def read_regular(
    path: str | os.PathLike, limit: int, what: str, fail, missing: str | None = None
) -> bytes:
    """Up to ``limit`` bytes of ``path``, a regular file (opened without blocking: a FIFO would
    wait for a writer forever); each failure is ``fail(message)``, an exception to raise, with
    ``missing`` (default "no such {what}") for a path that does not exist."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise fail(f"not a regular file (a {what} must be one)")
            with open(fd, "rb", buffering=0, closefd=False) as f:
                return f.read(limit)
        finally:
            os.close(fd)
    except FileNotFoundError:
        raise fail(missing or f"no such {what}") from None
    except OSError as e:
        raise fail(f"cannot read: {e.strerror or e}") from None


def read_text(
    path: str | os.PathLike,
    what: str,
    error: type[UserError] = UserError,
    max_bytes: int = MAX_BYTES,
) -> str:
    """The text of ``path``, or ``error`` naming the file and the problem."""
    data = read_regular(path, max_bytes + 1, what, lambda message: error(f"{path}: {message}"))
    if len(data) > max_bytes:
        raise error(f"{path}: larger than {max_bytes} bytes; not a {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start})") from None
