"""Where a result came from: the package and library versions, the JAX backend and devices,
``XLA_FLAGS``, the git commit, the command line and the start time. CPU and GPU runs of one seed
play different matches (docs/design.md §10), so a run directory, a benchmark and a search
record this, and ``feaso evolve --resume`` warns when the setup it resumes on differs."""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

PACKAGES = (
    "feaso_jax",
    "jax",
    "jaxlib",
    "mujoco",
    "mujoco-mjx",
    "numpy",
    "optax",
    "orbax-checkpoint",
    "evosax",
    "scipy",
)

SETUP_KEYS = ("versions", "backend", "device_kind", "device_count", "process_count", "xla_flags")
"""What must agree for a resumed run to replay the same matches."""


def version(package: str = "feaso_jax") -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def _git() -> dict:
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        if commit.returncode != 0:
            return {}
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
        )
        return {"commit": commit.stdout.strip(), "dirty": bool(dirty.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        return {}


def record(argv=None) -> dict:
    """The provenance of work started now, as JSON-able values."""
    import jax

    devices = jax.devices()
    return {
        "versions": {p: version(p) for p in PACKAGES},
        "python": platform.python_version(),
        "backend": jax.default_backend(),
        "device_kind": devices[0].device_kind,
        "device_count": len(devices),
        "process_count": jax.process_count(),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "git": _git(),
        "argv": list(sys.argv if argv is None else argv),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "host": platform.node(),
    }


def differences(then: dict, now: dict) -> list[str]:
    """The setup keys on which ``now`` differs from ``then``, as readable phrases."""
    out = []
    for key in SETUP_KEYS:
        a, b = then.get(key), now.get(key)
        if key == "versions" and isinstance(a, dict) and isinstance(b, dict):
            out += [
                f"{p} {a.get(p)} -> {b.get(p)}"
                for p in sorted(set(a) | set(b))
                if a.get(p) != b.get(p)
            ]
        elif a != b:
            out.append(f"{key} {a!r} -> {b!r}")
    return out
