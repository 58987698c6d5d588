"""Where match logs come from: files, directories and competition archives, read as streams.

``match_logs`` turns the paths a user names into one (name, lines) pair per match log:

- a log file (plain, ``.gz`` or ``.bz2``) is itself, named as given;
- a directory is every file below it, sorted by path: logs by name (``.log``/``.rcg``, plain,
  ``.gz`` or ``.bz2``) and the archives among them;
- an archive (``.zip``, ``.tar``, ``.tar.gz``/``.tgz``, ``.tar.bz2``/``.tbz2``, or a ``.gz``/
  ``.bz2`` file that holds a tar) is each member named like a log, in archive order, as
  ``ARCHIVE:MEMBER``. Members are streamed (a tar in stream mode), never extracted to disk.

Only regular files and regular members are read; an absolute or ``..`` member name is not used.
Inside directories and archives, a file or member that is not one of these is skipped with a
``warn`` line (as is an archive there that cannot be read); an archive named explicitly that
cannot be read is a ``LogFormatError``. Whether a named log really is one, ``logs.read`` says.
"""

from __future__ import annotations

import io
import os
import re
import stat
import tarfile
import zipfile
import zlib
from pathlib import Path

from feaso_jax import userfiles
from feaso_jax.logs.frames import lines, open_binary
from feaso_jax.logs.sexp import LogFormatError

TAR_SUFFIXES = (".tar", ".tar.gz", ".tgz", ".tar.bz2", ".tbz2", ".tbz")
LOG_SUFFIXES = tuple(s + c for s in (".log", ".rcg") for c in ("", ".gz", ".bz2"))
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")


def match_logs(paths, warn):
    """Yield (name, lines) for each match log in ``paths`` (files, directories, archives; see the
    module's doc), where lines are its (line number, text) pairs (``frames.lines``) for
    ``logs.read(name, lines)``. Read each log's lines before taking the next: an archive member
    is a window on the archive's one stream. ``warn(message)`` reports what is skipped."""
    for p in paths:
        path = Path(p)
        if path.is_dir():
            yield from _directory(path, warn)
            continue
        kind = _kind(path)
        if kind == "log":
            yield os.fspath(p), lines(p)
        else:
            yield from _archive(path, kind, warn)


def _kind(path: Path) -> str:
    """ "zip", "tar" or "log" (anything else: the log reader says what is wrong with it)."""
    name = path.name.lower()
    if name.endswith(".zip"):
        return "zip"
    if name.endswith(TAR_SUFFIXES):
        return "tar"
    try:
        if userfiles.read_regular(path, 4, "log", OSError) in _ZIP_MAGIC:
            return "zip"
        with open_binary(path) as f:
            block = f.read(512)  # a tar's first header: "ustar" at byte 257
    except (OSError, EOFError, zlib.error, LogFormatError):
        return "log"
    return "tar" if len(block) == 512 and block[257:262] == b"ustar" else "log"


def _directory(root: Path, warn):
    found = []
    for folder, _, files in os.walk(root):  # symlinked directories are not followed
        found.extend(Path(folder) / f for f in files)
    for path in sorted(found):
        try:
            regular = stat.S_ISREG(path.stat().st_mode)
        except OSError as e:
            warn(f"{path}: skipped, cannot read: {e.strerror or e}")
            continue
        if not regular:
            warn(f"{path}: skipped, not a regular file")
            continue
        kind = _kind(path)
        if kind != "log":
            try:
                yield from _archive(path, kind, warn)
            except LogFormatError as e:
                warn(f"{e}; the rest of it skipped")
        elif path.name.lower().endswith(LOG_SUFFIXES):
            yield str(path), lines(path)
        else:
            warn(f"{path}: skipped, not a .log or .rcg log (plain, .gz or .bz2) or an archive")


def _unusable(member: str) -> str | None:
    """Why an archive member of this name is not read, or None."""
    parts = re.split(r"[/\\]", member)
    if member.startswith(("/", "\\")) or re.match(r"[A-Za-z]:", member) or ".." in parts:
        return "an absolute or '..' member name"
    if not member.lower().endswith(LOG_SUFFIXES):
        return "not a .log or .rcg log (plain, .gz or .bz2)"
    return None


class _Member(io.RawIOBase):
    """An archive member's stream whose archive errors (a damaged block, a bad CRC) are
    ``OSError``s, as a damaged gzip stream's are, so that ``frames.lines`` reports them."""

    def __init__(self, f):
        self._f = f

    def readable(self):
        return True

    def readinto(self, b):
        try:
            data = self._f.read(len(b))
        except (tarfile.TarError, zipfile.BadZipFile) as e:
            raise OSError(f"damaged archive member ({e})") from None
        b[: len(data)] = data
        return len(data)

    def close(self):
        self._f.close()
        super().close()


def _member(name, f):
    stream = io.BufferedReader(_Member(f))
    rows = lines(name, stream)
    try:
        yield name, rows
    finally:
        rows.close()
        stream.close()


def _archive(path: Path, kind: str, warn):
    fail = lambda message: LogFormatError(path, None, message)
    userfiles.read_regular(path, 0, "log archive", fail, missing="no such file")
    try:
        with path.open("rb") as f:
            if kind == "tar":
                with tarfile.open(fileobj=f, mode="r|*") as tf:
                    for m in tf:
                        name = f"{path}:{m.name}"
                        if m.isdir():
                            continue
                        why = "not a regular file" if not m.isreg() else _unusable(m.name)
                        if why:
                            warn(f"{name}: skipped, {why}")
                            continue
                        yield from _member(name, tf.extractfile(m))
            else:
                with zipfile.ZipFile(f) as zf:
                    for info in zf.infolist():
                        name = f"{path}:{info.filename}"
                        if info.is_dir():
                            continue
                        # Unix file type, 0 when not recorded
                        kind_bits = stat.S_IFMT(info.external_attr >> 16)
                        why = (
                            "not a regular file"
                            if kind_bits not in (0, stat.S_IFREG)
                            else _unusable(info.filename)
                        )
                        if why:
                            warn(f"{name}: skipped, {why}")
                            continue
                        try:
                            member = zf.open(info)
                        # encrypted, unknown method
                        except (RuntimeError, NotImplementedError, zipfile.BadZipFile) as e:
                            warn(f"{name}: skipped, {e}")
                            continue
                        yield from _member(name, member)
    except (tarfile.TarError, zipfile.BadZipFile, EOFError, OSError, zlib.error) as e:
        raise fail(f"not a readable {kind} archive ({e})") from None
