"""A run's checkpoints: ``checkpoints/<g>/``, the optimizer state after generation g written by
orbax-checkpoint, and ``checkpoints/<g>.sha256``, the digest of its files and the key of the run
it belongs to. A resume restores the newest checkpoint whose digest and run key match, setting
aside (with a warning) any newer one that does not, so a crash costs at most the generation in
progress and a checkpoint copied from another run is never mixed into this one.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

import jax

from feaso_jax.files import OutputError, atomic_write


class RunError(OutputError):
    """A run directory that cannot be used as asked (one line; `feaso` exits with 2)."""


def check_restored(path: Path, state, template) -> None:
    """Refuse a restored state whose arrays do not have the shapes the run's config gives (a
    run.json edited by hand): before anything is saved over the good checkpoints."""
    got = jax.tree.map(lambda a: tuple(a.shape), state)
    want = jax.tree.map(lambda a: tuple(a.shape), template)
    if got != want:
        raise RunError(
            f"{path}: the checkpoints do not fit the run's config in run.json (was it edited?); "
            "nothing was changed"
        )


def _digest(step_dir: Path) -> str:
    """SHA-256 over every file of a checkpoint (relative names and contents)."""
    h = hashlib.sha256()
    for f in sorted(p for p in step_dir.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(step_dir)).encode() + b"\0")
        h.update(f.read_bytes())
    return h.hexdigest()


def _manager(path: Path):
    import orbax.checkpoint as ocp

    # Under jax.distributed every process reads checkpoints on its own and the primary alone
    # writes them (a host-local copy of the replicated state), so orbax acts single-process.
    # The directory is made here: newer orbax refuses ``create=True`` with active_processes.
    me = jax.process_index()
    root = (Path(path) / "checkpoints").absolute()
    root.mkdir(exist_ok=True)
    options = ocp.CheckpointManagerOptions(
        max_to_keep=3,
        create=False,
        enable_async_checkpointing=False,
        multiprocessing_options=ocp.options.MultiprocessingOptions(
            primary_host=me, active_processes={me}
        ),
    )
    return ocp.CheckpointManager(root, options=options)


def run_key(path: Path) -> str:
    """A digest of the run ``path`` holds (run.json's seed, algorithm and config): written beside
    every checkpoint's digest, so that a checkpoint of another run (copied in, or left by a
    run.json edited since) is never restored into this one."""
    info = json.loads((Path(path) / "run.json").read_text(encoding="utf-8"))
    return hashlib.sha256(
        json.dumps({k: info.get(k) for k in ("seed", "algorithm", "config")}).encode()
    ).hexdigest()


def checkpoint_steps(path: Path) -> list[int]:
    d = Path(path) / "checkpoints"
    return (
        sorted(int(p.name) for p in d.iterdir() if p.is_dir() and p.name.isdigit())
        if d.exists()
        else []
    )


def save(path: Path, state) -> None:
    """Checkpoint ``state`` as step ``state.generation`` (synchronously: done when this returns),
    then record the digest of its files and the run it belongs to (``run_key``)."""
    import orbax.checkpoint as ocp

    step = int(state.generation)
    ckpt = Path(path) / "checkpoints"
    mngr = _manager(path)
    try:
        mngr.save(step, args=ocp.args.StandardSave(state))
        mngr.wait_until_finished()
    finally:
        mngr.close()
    atomic_write(ckpt / f"{step}.sha256", _digest(ckpt / str(step)) + "\n" + run_key(path) + "\n")
    kept = set(checkpoint_steps(path))
    for old in ckpt.glob("*.sha256"):
        if old.stem.isdigit() and int(old.stem) not in kept:
            old.unlink()


def _set_aside(path: Path, step: int, why: str) -> None:
    """Move a damaged checkpoint out of orbax's way (kept as checkpoints/damaged-<g>)."""
    ckpt = Path(path) / "checkpoints"
    target = ckpt / f"damaged-{step}"
    n = 1
    while target.exists():
        target, n = ckpt / f"damaged-{step}.{n}", n + 1
    os.replace(ckpt / str(step), target)
    (ckpt / f"{step}.sha256").unlink(missing_ok=True)
    warnings.warn(
        f"checkpoint {step} in {path} is damaged ({why}); moved to {target.name}, using an older "
        "one",
        stacklevel=3,
    )


def restore(path: Path, abstract_state):
    """The newest checkpoint whose files match their digest; a damaged newer one (no digest, or
    files that differ from it) is set aside with a warning. An intact checkpoint of another run
    (``run_key``), or one that does not fit ``abstract_state``, is a ``RunError`` and stays where
    it is."""
    import orbax.checkpoint as ocp

    ckpt = Path(path) / "checkpoints"
    this_run = run_key(path)
    for step in reversed(checkpoint_steps(path)):
        digest_file = ckpt / f"{step}.sha256"
        if not digest_file.exists():
            _set_aside(path, step, "no digest: it was being written")
            continue
        try:
            recorded = digest_file.read_text(encoding="utf-8").split()
        except (OSError, UnicodeDecodeError):
            recorded = []
        if not recorded or recorded[0] != _digest(ckpt / str(step)):
            _set_aside(path, step, "its files do not match their digest")
            continue
        # a checkpoint written before run keys has none
        if len(recorded) > 1 and recorded[1] != this_run:
            raise RunError(
                f"{path}: checkpoint {step} was written by another run (another seed or config "
                "than run.json's); resuming would mix two runs' histories, so nothing was changed"
            )
        mngr = _manager(path)
        try:
            state = mngr.restore(step, args=ocp.args.StandardRestore(abstract_state))
        # orbax raises many kinds; the files are intact (their digest matched)
        except Exception as e:
            why = f"{type(e).__name__}: {str(e).splitlines()[0][:160] if str(e) else ''}"
            raise RunError(
                f"{path}: checkpoint {step} does not fit the run's config in run.json (was it "
                f"edited?); nothing was changed ({why})"
            ) from None
        finally:
            mngr.close()
        check_restored(path, state, abstract_state)
        return state
    raise RunError(f"{path}: no usable checkpoint (all damaged)")
