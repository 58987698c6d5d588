"""Persistent XLA compilation cache, so a second `feaso` run skips the match kernel's compile."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import jax

DEFAULT_DIR = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "feaso_jax" / "xla"


def enable(path: str | os.PathLike | None = None) -> Path | None:
    """Turn on JAX's persistent cache at ``path`` ($FEASO_CACHE_DIR, else ~/.cache/feaso_jax/xla).
    A directory that cannot be made or written leaves the cache off with a warning (None): a
    run is only slower to start without it."""
    path = Path(path or os.environ.get("FEASO_CACHE_DIR") or DEFAULT_DIR)
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError(f"{path} is not writable")
    except OSError as e:
        warnings.warn(f"compile cache off: cannot use {path} ({e.strerror or e})", stacklevel=2)
        return None
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path
