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
    front.json, .csv, .md  a multi-objective run's answer (``studies.front``): its front re-measured
                      on fresh matches, the hypervolume over KKBase, the pick (then best.json)
    front-progress.json  the front race's finished contestants (a resume goes on from there)
    checkpoints/<g>/  the optimizer state after generation g, written by orbax-checkpoint, plus
    checkpoints/<g>.sha256, a digest of the state checked on restore (``studies.checkpoints``)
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
import io
import json
import tomllib
from pathlib import Path

import jax
import numpy as np

from feaso_jax import config as config_mod
from feaso_jax.files import atomic_write, claim_locked, finite
from feaso_jax.studies import provenance
from feaso_jax.studies.checkpoints import RunError, checkpoint_steps
from feaso_jax.teams.strategy import save_strategy

VERSION = provenance.version() or "unknown"
"""The installed feaso_jax's version (package metadata)."""


RACE_PROGRESS = "race-progress.json"
FRONT_PROGRESS = "front-progress.json"
"""The final race's finished rounds, kept as it plays (``studies.race``)."""


def _identity(cfg: config_mod.Config, seed: int) -> dict:
    return {"seed": seed, "algorithm": cfg.ea.algorithm, "config": cfg.to_toml().split("\n", 1)[1]}


def _holds(path: Path, cfg: config_mod.Config, seed: int) -> bool:
    """Whether ``path``'s run.json is this run (seed, algorithm and resolved config, compared as
    values: a run recorded before a config key existed holds that key's default)."""
    info = json.loads((path / "run.json").read_text())
    if info.get("seed") != seed or info.get("algorithm") != cfg.ea.algorithm:
        return False
    try:
        return same_config(
            config_mod.from_dict(tomllib.loads(info["config"]), str(path / "run.json")), cfg
        )
    except (config_mod.ConfigError, tomllib.TOMLDecodeError, KeyError, TypeError, RecursionError):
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
    held = claim_locked(path, "run.json", lambda: _holds(path, cfg, seed), "run", RunError)
    (path / "checkpoints").mkdir(parents=True, exist_ok=True)
    atomic_write(path / "config.toml", cfg.to_toml())
    info = {
        **_identity(cfg, seed),
        "feaso_jax": VERSION,
        "source": cfg.source,
        "provenance": provenance.record(),
    }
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
    # refuses a different run or other contents; the sweep's own lock covers its cells
    create(path, cfg, seed).close()
    return False


RUN_FILES = (
    "run.json",
    "config.toml",
    "history.csv",
    "metrics.jsonl",
    "best.json",
    "race.json",
    "race.md",
    RACE_PROGRESS,
    "adversary.json",
    "adversary.md",
    "front.json",
    "front.csv",
    "front.md",
    FRONT_PROGRESS,
)
"""The files of a run directory (each written whole: ``files.atomic_write``)."""
RUN_FOLDERS = ("checkpoints", "plots")
"""Its folders."""


def check_layout(path: Path) -> None:
    """Refuse a run directory where one of the run's files is a directory, or a folder a file (a
    resume would fail half-way, naming a temporary file): one line naming it."""
    for name in RUN_FILES:
        if (Path(path) / name).is_dir():
            raise RunError(
                f"{path}/{name} is a directory where the run keeps a file; move it away and resume "
                "again"
            )
    for name in RUN_FOLDERS:
        if (Path(path) / name).exists() and not (Path(path) / name).is_dir():
            raise RunError(
                f"{path}/{name} is a file where the run keeps a folder; move it away and resume "
                "again"
            )


def open_existing(path: Path) -> tuple[config_mod.Config, int]:
    """The config and seed of the run in ``path`` (for --resume). A run with no checkpoint yet
    (it died before its first generation ended) resumes from the start; a ``config.toml``
    edited since the run began is refused (the run's config is run.json's, and silently ignoring
    the edit would mislead)."""
    path = Path(path)
    meta = path / "run.json"
    if not meta.is_file() and not meta.is_dir():
        raise RunError(f"{path}: not a run directory (no run.json)")
    check_layout(path)
    try:
        info = json.loads(meta.read_text(encoding="utf-8"))
        cfg = config_mod.from_dict(tomllib.loads(info["config"]), str(path / "config.toml"))
        seed = int(info["seed"])
    except (
        ValueError,
        KeyError,
        TypeError,
        tomllib.TOMLDecodeError,
        UnicodeDecodeError,
        OSError,
        RecursionError,
    ) as e:
        raise RunError(
            f"{path}/run.json is unreadable: "
            f"{str(e).splitlines()[0][:200] if str(e) else type(e).__name__}"
        ) from None
    if not isinstance(info, dict) or not -(2**31) <= seed < 2**31:
        raise RunError(f"{path}/run.json is unreadable: bad seed")
    try:
        written = config_mod.from_dict(
            tomllib.loads((path / "config.toml").read_text(encoding="utf-8")),
            str(path / "config.toml"),
        )
    except (
        OSError,
        UnicodeDecodeError,
        tomllib.TOMLDecodeError,
        config_mod.ConfigError,
        RecursionError,
    ):
        written = None
    if written is None or not same_config(written, cfg):
        raise RunError(
            f"{path}/config.toml differs from the config the run began with (run.json); "
            "a run cannot change its config: start a new run with --config"
        )
    return cfg, seed


def sweep_of(path: Path) -> Path | None:
    """The sweep directory whose cell ``path`` is (``SWEEP/cells/<setting>/seed=<k>`` with the
    sweep's ``sweep.json``), or None: a cell resumed on its own takes the sweep's lock too, so it
    never runs while its sweep does."""
    path = Path(path).absolute()
    root = path.parent.parent.parent
    if (
        path.name.startswith("seed=")
        and path.parent.parent.name == "cells"
        and (root / "sweep.json").is_file()
    ):
        return root
    return None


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
    """history.csv and best.json (a strategy of the home ``team``) for the state just
    checkpointed."""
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


def resume_metrics(path: Path, state=None) -> None:
    """metrics.jsonl as a resume from ``state`` needs it: the lines of generations after it (played
    before a crash, to be played again) dropped, and its own line added if the crash came
    between its checkpoint and its line; with no state (a run that starts again from generation
    0: no checkpoint survived) no line is kept. Lines that do not parse (cut short by the crash,
    not UTF-8) are dropped."""
    f = Path(path) / "metrics.jsonl"
    g = -1 if state is None else int(state.generation)
    rows = []
    if f.exists():
        for line in f.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                rows.append(json.loads(line))
            except ValueError:
                continue
    rows = [
        r
        for r in rows
        if isinstance(r, dict) and isinstance(r.get("generation"), int) and r["generation"] <= g
    ]
    if state is not None and not any(r.get("generation") == g for r in rows):
        rows.append(state_summary(state))
    atomic_write(f, "".join(json.dumps(r) + "\n" for r in rows))


def write_race(path: Path, result: dict, team) -> None:
    """race.json and race.md, then best.json as the race's winner (in that order: a crash between
    leaves the race recorded, and --resume takes its result from race-progress.json)."""
    from feaso_jax.studies import race

    atomic_write(Path(path) / "race.json", json.dumps(finite(result), indent=1) + "\n")
    atomic_write(Path(path) / "race.md", race.markdown(result))
    save_strategy(
        Path(path) / "best.json", np.asarray(result["winner"]["strategy"], np.float32), team
    )


def write_front(path: Path, record: dict, team) -> None:
    """front.json, front.csv and front.md, then best.json as the front's pick
    (``studies.front``)."""
    from feaso_jax.studies import front_files

    atomic_write(Path(path) / "front.json", json.dumps(finite(record), indent=1) + "\n")
    atomic_write(Path(path) / "front.csv", front_files.csv_text(record, team.space))
    atomic_write(Path(path) / "front.md", front_files.markdown(record))
    save_strategy(
        Path(path) / "best.json", np.asarray(record["pick"]["strategy"], np.float32), team
    )


def write_adversary(path: Path, record: dict) -> None:
    """adversary.json and adversary.md: KKBase against the adversary's archive and fresh styles
    (``studies.adversary_report``)."""
    from feaso_jax.studies import adversary_report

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
    # a co-evolving run: its adversary's best attack this generation
    if hasattr(state, "attack_goals"):
        row["attack_goals"] = float(jax.device_get(state.attack_goals)[g])
    return row
