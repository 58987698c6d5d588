"""Persistent XLA compilation cache, so a second `feaso` run skips the match kernel's compile."""

from __future__ import annotations

import os
from pathlib import Path

import jax

DEFAULT_DIR = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "feaso_jax" / "xla"


def enable(path: str | os.PathLike | None = None) -> Path:
    """Turn on JAX's persistent cache at ``path`` ($FEASO_CACHE_DIR, else ~/.cache/feaso_jax/xla)."""
    path = Path(path or os.environ.get("FEASO_CACHE_DIR") or DEFAULT_DIR)
    path.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path
