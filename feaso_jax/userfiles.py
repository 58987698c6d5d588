"""Reading a file the user names (a config, a sweep file, a strategy): a regular file only (not
a FIFO, a device or a directory), at most ``MAX_BYTES``, UTF-8; each failure is one line."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from feaso_jax.errors import UserError

MAX_BYTES = 1 << 20
"""1 MiB: a config or strategy file is a few hundred bytes; anything larger is a mistake."""


def read_text(path: str | os.PathLike, what: str, error: type[UserError] = UserError, max_bytes: int = MAX_BYTES) -> str:
    """The text of ``path``, or ``error`` naming the file and the problem."""
    path = Path(path)
    try:
        # opened without blocking: a FIFO would otherwise wait for a writer forever
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with open(fd, "rb", buffering=0) as f:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise error(f"{path}: not a regular file (a {what} must be one)")
            data = f.read(max_bytes + 1)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what}") from None
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    if len(data) > max_bytes:
        raise error(f"{path}: larger than {max_bytes} bytes; not a {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start})") from None
