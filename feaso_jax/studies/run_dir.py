"""A run directory: what `feaso evolve` writes, and how it resumes after a crash.

    run.json          seed, algorithm, package version, the resolved config's text
    config.toml       the resolved config (every value, defaults included)
    history.csv       one row per generation: matches, BSF, ASF, KKBase, each individual's fitness
    metrics.jsonl     one JSON line per generation as it ended: those figures, the time, the rate
    best.json         the run's answer, a strategy file for `feaso match --home`: the winner of
                      the final race when the config has one, else the best strategy so far
    race.json, .md    the final race (``studies.race``): rounds, winner, and its confirmation
                      against KKBase on fresh matches
    race-progress.json  the race's finished rounds as it plays them (a resume goes on from there)
    checkpoints/<g>/  the optimizer state after generation g, written by orbax-checkpoint, plus
    checkpoints/<g>.sha256, a digest of the state checked on restore
    plots/            written when the run ends (``feaso_jax.studies.plots``)

A generation is one jitted step, so a crash loses at most the generation in progress (in the
race, the round in progress). Resuming
restores the newest checkpoint whose digest matches (warning about any newer one that does
not) and replays the same jitted steps from the same state: the history and the best strategy
are bit-identical to an uninterrupted run.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import os
import tempfile
import tomllib
import warnings
from pathlib import Path

import jax
import numpy as np

from feaso_jax import config as config_mod
from feaso_jax.errors import UserError
from feaso_jax.studies import provenance
from feaso_jax.teams.strategy import save_strategy

VERSION = provenance.version() or "unknown"
"""The installed feaso_jax's version (package metadata)."""


RACE_PROGRESS = "race-progress.json"
"""The final race's finished rounds, kept as it plays (``studies.race``)."""


class RunError(UserError):
    """A run directory that cannot be used as asked (one line; `feaso` exits with 2)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_umask()
"""The permissions of every file a run writes: what ``open`` would give under the process's umask
(a temporary file from ``mkstemp`` is private, 0600, and would stay so after the rename)."""


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all: into a temporary file beside it, synced,
    then renamed over it, so a crash leaves the old file or the new one, never half of one."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
        f.flush()
        os.fchmod(f.fileno(), FILE_MODE)
        os.fsync(f.fileno())
    os.replace(tmp, path)


def identity(vectors: np.ndarray, what: list) -> str:
    """A SHA-256 of ``vectors`` (float32 bytes) and the JSON of ``what``: the identity of a piece
    of work kept for a resume (a race's rounds, a benchmark's opponent), so that work kept for
    other strategies or settings is never taken back."""
    return hashlib.sha256(np.asarray(vectors, np.float32).tobytes() + json.dumps(what).encode()).hexdigest()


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


def _identity(cfg: config_mod.Config, seed: int) -> dict:
    return {"seed": seed, "algorithm": cfg.ea.algorithm, "config": cfg.to_toml().split("\n", 1)[1]}


LOCK = ".lock"
"""The file a live process holds an exclusive lock on (fcntl.flock) for as long as it writes the
directory; the kernel drops the lock when the process dies, however it dies."""


def lock(path: Path, what: str = "run", error=RunError):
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
        raise error(f"{path} is in use by another feaso process (pid {holder}); wait for it or choose another --out") from None
    f.seek(0)
    f.truncate()
    f.write(f"{os.getpid()}\n")
    f.flush()
    return f


def writable_output(path: Path, what: str = "--out", error=RunError, empty_dir: bool = True) -> Path:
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


def claim_locked(path: Path, marker: str, same, what: str, error=RunError):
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


def claim(path: Path, marker: str, same, what: str, error=RunError) -> None:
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


def _holds(path: Path, cfg: config_mod.Config, seed: int) -> bool:
    """Whether ``path``'s run.json is this run (seed, algorithm and resolved config, compared as
    values: a run recorded before a config key existed holds that key's default)."""
    info = json.loads((path / "run.json").read_text())
    if info.get("seed") != seed or info.get("algorithm") != cfg.ea.algorithm:
        return False
    try:
        return same_config(config_mod.from_dict(tomllib.loads(info["config"]), str(path / "run.json")), cfg)
    except (config_mod.ConfigError, tomllib.TOMLDecodeError, KeyError, TypeError):
        return False


def same_config(a: config_mod.Config, b: config_mod.Config) -> bool:
    """Whether two configs set the same values (wherever they were read from)."""
    return dataclasses.replace(a, source="") == dataclasses.replace(b, source="")


def create(path: Path, cfg: config_mod.Config, seed: int):
    """Make a fresh run directory (refusing one that already holds a run or anything else) and
    return its lock (``lock``), to be held while the run writes it. The claim is checked again
    under the lock, so of two processes started on one directory at once exactly one gets it."""
    path = Path(path)
    meta = path / "run.json"
    held = claim_locked(path, "run.json", lambda: _holds(path, cfg, seed), "run")
    (path / "checkpoints").mkdir(parents=True, exist_ok=True)
    atomic_write(path / "config.toml", cfg.to_toml())
    info = {**_identity(cfg, seed), "feaso_jax": VERSION, "source": cfg.source, "provenance": provenance.record()}
    atomic_write(meta, json.dumps(info, indent=1) + "\n")
    return held


def check_setup(path: Path) -> list[str]:
    """Record this resume's provenance in run.json (``resumes``) and return how its setup differs
    from the run's start (versions, backend, devices, XLA_FLAGS), for a warning: a run resumed
    on another setup no longer replays the matches an uninterrupted run would have played."""
    meta = Path(path) / "run.json"
    info = json.loads(meta.read_text(encoding="utf-8"))
    now = provenance.record()
    diff = provenance.differences(info.get("provenance", {}), now) if "provenance" in info else []
    info["resumes"] = [*info.get("resumes", []), now]
    atomic_write(meta, json.dumps(info, indent=1) + "\n")
    return diff


def open_or_create(path: Path, cfg: config_mod.Config, seed: int) -> bool:
    """A sweep cell's run directory: this same run already there (True when it has checkpoints
    to resume from), else a fresh one (False); a different run there is a ``RunError``."""
    path = Path(path)
    try:
        this = (path / "run.json").exists() and _holds(path, cfg, seed)
    except (OSError, ValueError):
        this = False
    if this:
        return bool(checkpoint_steps(path))
    create(path, cfg, seed).close()  # refuses a different run or other contents; the sweep's own lock covers its cells
    return False


def open_existing(path: Path) -> tuple[config_mod.Config, int]:
    """The config and seed of the run in ``path`` (for --resume). A run with no checkpoint yet
    (it died before its first generation ended) resumes from the start; a ``config.toml``
    edited since the run began is refused (the run's config is run.json's, and silently ignoring
    the edit would mislead)."""
    path = Path(path)
    meta = path / "run.json"
    if not meta.is_file():
        raise RunError(f"{path}: not a run directory (no run.json)")
    try:
        info = json.loads(meta.read_text(encoding="utf-8"))
        cfg = config_mod.from_dict(tomllib.loads(info["config"]), str(path / "config.toml"))
        seed = int(info["seed"])
    except (ValueError, KeyError, TypeError, tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as e:
        raise RunError(f"{path}/run.json is unreadable: {str(e).splitlines()[0][:200] if str(e) else type(e).__name__}") from None
    if not isinstance(info, dict) or not -2**31 <= seed < 2**31:
        raise RunError(f"{path}/run.json is unreadable: bad seed")
    try:
        written = config_mod.from_dict(tomllib.loads((path / "config.toml").read_text(encoding="utf-8")), str(path / "config.toml"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, config_mod.ConfigError, RecursionError):
        written = None
    if written is None or not same_config(written, cfg):
        raise RunError(f"{path}/config.toml differs from the config the run began with (run.json); "
                       "a run cannot change its config: start a new run with --config")
    return cfg, seed


def check_restored(path: Path, state, template) -> None:
    """Refuse a restored state whose arrays do not have the shapes the run's config gives (a
    run.json edited by hand): before anything is saved over the good checkpoints."""
    got = jax.tree.map(lambda a: tuple(a.shape), state)
    want = jax.tree.map(lambda a: tuple(a.shape), template)
    if got != want:
        raise RunError(f"{path}: the checkpoints do not fit the run's config in run.json (was it edited?); "
                       "nothing was changed")


# --- checkpoints -----------------------------------------------------------------------------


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
        max_to_keep=3, create=False, enable_async_checkpointing=False,
        multiprocessing_options=ocp.options.MultiprocessingOptions(primary_host=me, active_processes={me}),
    )
    return ocp.CheckpointManager(root, options=options)


def checkpoint_steps(path: Path) -> list[int]:
    d = Path(path) / "checkpoints"
    return sorted(int(p.name) for p in d.iterdir() if p.is_dir() and p.name.isdigit()) if d.exists() else []


def save(path: Path, state) -> None:
    """Checkpoint ``state`` as step ``state.generation`` (synchronously: done when this returns),
    then record the digest of its files."""
    import orbax.checkpoint as ocp

    step = int(state.generation)
    ckpt = Path(path) / "checkpoints"
    mngr = _manager(path)
    try:
        mngr.save(step, args=ocp.args.StandardSave(state))
        mngr.wait_until_finished()
    finally:
        mngr.close()
    atomic_write(ckpt / f"{step}.sha256", _digest(ckpt / str(step)) + "\n")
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
    warnings.warn(f"checkpoint {step} in {path} is damaged ({why}); moved to {target.name}, using an older one", stacklevel=3)


def restore(path: Path, abstract_state):
    """The newest checkpoint whose files match their digest; a damaged newer one (no digest, or
    files that differ from it) is set aside with a warning. An intact checkpoint that does not
    fit ``abstract_state`` is a ``RunError`` and stays where it is."""
    import orbax.checkpoint as ocp

    ckpt = Path(path) / "checkpoints"
    for step in reversed(checkpoint_steps(path)):
        digest_file = ckpt / f"{step}.sha256"
        if not digest_file.exists():
            _set_aside(path, step, "no digest: it was being written")
            continue
        if digest_file.read_text().strip() != _digest(ckpt / str(step)):
            _set_aside(path, step, "its files do not match their digest")
            continue
        mngr = _manager(path)
        try:
            state = mngr.restore(step, args=ocp.args.StandardRestore(abstract_state))
        except Exception as e:  # orbax raises many kinds; the files are intact (their digest matched)
            why = f"{type(e).__name__}: {str(e).splitlines()[0][:160] if str(e) else ''}"
            raise RunError(f"{path}: checkpoint {step} does not fit the run's config in run.json (was it edited?); "
                           f"nothing was changed ({why})") from None
        finally:
            mngr.close()
        check_restored(path, state, abstract_state)
        return state
    raise RunError(f"{path}: no usable checkpoint (all damaged)")


# --- history, best strategy -----------------------------------------------------------------


def history_rows(state) -> list[dict]:
    """One row per finished generation (0 = the initial population)."""
    h = jax.device_get(state.history)
    rows = []
    for i in range(int(state.generation) + 1):
        row = {
            "generation": i,
            "matches": int(h.matches[i]),
            "bsf": float(h.bsf[i]),
            "asf": float(h.asf[i]),
            "kkbase": float(h.seed_fitness),
        }
        row.update({f"fitness_{j}": float(v) for j, v in enumerate(h.fitness[i])})
        rows.append(row)
    return rows


def write_progress(path: Path, state, team) -> None:
    """history.csv and best.json (a strategy of the home ``team``) for the state just checkpointed."""
    rows = history_rows(state)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write(Path(path) / "history.csv", buf.getvalue())
    save_strategy(Path(path) / "best.json", np.asarray(jax.device_get(state.history.best)), team)


def append_metrics(path: Path, row: dict) -> None:
    """One generation's line (generation, matches, BSF, ASF, KKBase, time, rate) appended to
    metrics.jsonl."""
    with open(Path(path) / "metrics.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")


def resume_metrics(path: Path, state) -> None:
    """metrics.jsonl as a resume from ``state`` needs it: the lines of generations after it (played
    before a crash, to be played again) dropped, and its own line added if the crash came
    between its checkpoint and its line."""
    f = Path(path) / "metrics.jsonl"
    g = int(state.generation)
    rows = []
    if f.exists():
        for line in f.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except ValueError:
                continue  # a line cut short by the crash
    rows = [r for r in rows if isinstance(r, dict) and r.get("generation", -1) <= g]
    if not any(r.get("generation") == g for r in rows):
        rows.append(state_summary(state))
    atomic_write(f, "".join(json.dumps(r) + "\n" for r in rows))


def write_race(path: Path, result: dict, team) -> None:
    """race.json and race.md, then best.json as the race's winner (in that order: a crash between
    leaves the race recorded, and --resume takes its result from race-progress.json)."""
    from feaso_jax.studies import race
    from feaso_jax.studies.benchmark import finite

    atomic_write(Path(path) / "race.json", json.dumps(finite(result), indent=1) + "\n")
    atomic_write(Path(path) / "race.md", race.markdown(result))
    save_strategy(Path(path) / "best.json", np.asarray(result["winner"]["strategy"], np.float32), team)


def write_adversary(path: Path, record: dict) -> None:
    """adversary.json and adversary.md: KKBase against the adversary's archive and fresh styles
    (``studies.adversary_report``)."""
    from feaso_jax.studies import adversary_report
    from feaso_jax.studies.benchmark import finite

    atomic_write(Path(path) / "adversary.json", json.dumps(finite(record), indent=1) + "\n")
    atomic_write(Path(path) / "adversary.md", adversary_report.markdown(record))


def state_summary(state) -> dict:
    h = jax.device_get(state.history)
    g = int(state.generation)
    row = {
        "generation": g,
        "matches": int(h.matches[g]),
        "bsf": float(h.bsf[g]),
        "asf": float(h.asf[g]),
        "kkbase": float(h.seed_fitness),
    }
    if hasattr(state, "attack_goals"):  # a co-evolving run: its adversary's best attack this generation
        row["attack_goals"] = float(jax.device_get(state.attack_goals)[g])
    return row
