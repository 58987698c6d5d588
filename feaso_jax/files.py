"""Writing results safely, for every study and command: a file whole or not at all (``atomic_write``
for text, ``atomic_output`` for a figure, a log or anything a writer makes, ``atomic_directory`` for
a set of files), work kept for a resume under an identity (``identity``, ``keep``, ``kept``), one
writer per directory (``lock``), outputs checked before any match is played (``writable_output``),
directories claimed for one piece of work (``claim``, ``claim_locked``), and JSON without nan
(``finite``).

Every error here is an ``OutputError`` (or the ``error`` class the caller passes), one line
naming the path."""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from feaso_jax.errors import UserError


class OutputError(UserError):
    """An output that cannot be written as asked (one line; `feaso` exits with 2)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_umask()
"""The permissions of every file a run writes: what ``open`` would give under the process's umask
(a temporary file from ``mkstemp`` is private, 0600, and would stay so after the rename)."""


@contextlib.contextmanager
def atomic_output(path: Path):
    """A temporary path beside ``path`` (the same suffixes, for writers that choose a format by
    them: matplotlib, gzip, a GIF writer) to write the whole output to; renamed over ``path``
    when the block ends, removed if it raises, so a failed write (a full disk, ``ulimit -f``, a
    crash) leaves the old file as it was, never half of a new one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix="".join(path.suffixes[-2:])
    )
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as written:
            os.fchmod(written.fileno(), FILE_MODE)
            os.fsync(written.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (``atomic_output``): a crash leaves the old
    file or the new one, never half of one."""
    with atomic_output(path) as tmp:
        tmp.write_text(text)


@contextlib.contextmanager
def atomic_directory(path: Path):
    """A temporary directory beside ``path`` to write a whole set of files into; renamed to
    ``path`` (which must be absent or empty) when the block ends, removed however it ends, so
    ``path`` holds every file or none."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        yield tmp
        if path.exists():
            path.rmdir()  # empty: the caller checked it before any work (``writable_output``)
        os.replace(tmp, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def identity(vectors: np.ndarray, what: list) -> str:
    """A SHA-256 of ``vectors`` (float32 bytes) and the JSON of ``what``: the identity of a piece
    of work kept for a resume (a race's rounds, a benchmark's opponent), so that work kept for
    other strategies or settings is never taken back."""
    return hashlib.sha256(
        np.asarray(vectors, np.float32).tobytes() + json.dumps(what).encode()
    ).hexdigest()


def keep(path: Path, identity: str, record: dict) -> None:
    """Write ``record`` with its ``identity`` to ``path`` atomically, for ``kept`` to take back
    (NaN kept as JSON's extension, which Python reads back)."""
    atomic_write(Path(path), json.dumps({"identity": identity, **record}) + "\n")


def kept(path: Path, identity: str) -> dict | None:
    """The record ``keep`` wrote to ``path`` for ``identity``; None when there is none or it is
    another identity's; ``ValueError`` when the file is unreadable."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ValueError(str(e)) from None
    if not isinstance(saved, dict) or "identity" not in saved:
        raise ValueError("no identity")
    return saved if saved["identity"] == identity else None


LOCK = ".lock"
"""The file a live process holds an exclusive lock on (fcntl.flock) for as long as it writes the
directory; the kernel drops the lock when the process dies, however it dies."""


def lock(path: Path, what: str = "run", error=OutputError):
    """Take ``path``'s exclusive lock (making the directory if need be) and return its open file,
    to be kept for the process's life; a second process gets ``error``, before it writes
    anything."""
    import fcntl

    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        f = open(path / LOCK, "a+")
    except OSError as e:
        raise error(f"{path}: cannot write there: {e.strerror or e}") from None
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or "?"
        f.close()
        raise error(
            f"{path} is in use by another feaso process (pid {holder}); wait for it or choose "
            "another --out"
        ) from None
    f.seek(0)
    f.truncate()
    f.write(f"{os.getpid()}\n")
    f.flush()
    return f


def writable_output(
    path: Path, what: str = "--out", error=OutputError, empty_dir: bool = True
) -> Path:
    """Check, before any match is played, that results can be written at ``path``: an empty (or
    new) directory whose parent accepts files (``empty_dir``), or a file in a writable
    directory. Nothing is left behind."""
    path = Path(path)
    parent = path if empty_dir else path.parent
    if empty_dir and path.exists() and not path.is_dir():
        raise error(f"{what} {path} is a file, not a directory; choose another {what}")
    if empty_dir and path.exists() and any(path.iterdir()):
        raise error(f"{what} {path} exists and is not empty; choose another {what}")
    if not empty_dir and path.is_dir():
        raise error(f"{what} {path} is a directory; give a file name")
    if not empty_dir and not parent.is_dir():
        raise error(f"{what} {path}: no directory {parent}")
    probe_dir = parent
    while not probe_dir.exists() and probe_dir != probe_dir.parent:
        probe_dir = probe_dir.parent
    try:
        fd, probe = tempfile.mkstemp(dir=probe_dir, prefix=".feaso-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise error(f"{what} {path}: cannot write there: {e.strerror or e}") from None
    return path


def claim_locked(path: Path, marker: str, same, what: str, error=OutputError):
    """``claim`` under ``path``'s lock, returned held. A directory that has a lock file is locked
    first (a live writer is "in use", whatever it has written so far); any other is claimed
    before the lock file is made, so a refused directory of the user's gets no stray file."""
    if not (Path(path) / LOCK).exists():
        claim(path, marker, same, what, error)
    held = lock(path, what, error)
    try:
        claim(path, marker, same, what, error)
    except error:
        held.close()
        raise
    return held


def _contents(path: Path) -> list[Path]:
    return [p for p in path.iterdir() if p.name != LOCK] if path.is_dir() else []


def claim(path: Path, marker: str, same, what: str, error=OutputError) -> None:
    """Refuse ``path`` for a fresh ``what`` (a run, a sweep) if it holds one already (its
    ``marker`` file: "continue it with --resume" when ``same()`` says it is this one) or holds
    anything else."""
    if (path / marker).exists():
        try:
            this = same()
        except (OSError, ValueError):
            this = False
        if this:
            raise error(f"{path} already holds this {what}; continue it with --resume {path}")
        raise error(f"{path} already holds a different {what}; choose another --out")
    if path.exists() and not path.is_dir():
        raise error(f"{path} is a file, not a directory; choose another --out")
    if _contents(path):
        raise error(f"{path} is not empty and holds no {what}; choose another --out")


def finite(x):
    """``x`` with every non-finite float as ``None`` (JSON has no nan or inf)."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
