"""Several processes, on one host or many, as one JAX runtime (``jax.distributed``): the paper's
PFEM spread matches over workstations; here every process runs the same jitted EA step, the
generation's matches are sharded over the devices of all processes (``evaluation.pfem.match_mesh``),
and the EA state comes back replicated, so it is the same on every process.

A process learns its place from flags or the environment:

    --coordinator HOST:PORT   FEASO_COORDINATOR     process 0's address, the same for all
    --num-processes N         FEASO_NUM_PROCESSES   how many processes take part
    --process-id I            FEASO_PROCESS_ID      this process, 0 .. N-1

On SLURM, ``--coordinator slurm`` lets JAX read the job's nodes and task ids. Process 0 (the
primary) alone writes the run directory; the others only compute. A process waits at most
``FEASO_CONNECT_TIMEOUT`` seconds (default 120) for the others; then it stops with one line.
"""

from __future__ import annotations

import os
import socket
import time

import jax
import numpy as np

from feaso_jax.errors import UserError


class DistributedError(UserError):
    """Flags or environment that do not describe a valid set of processes."""


def initialize(
    coordinator: str | None = None,
    num_processes: int | None = None,
    process_id: int | None = None,
    say=None,
) -> bool:
    """Join the processes named by the arguments or ``FEASO_*`` variables; False when neither
    names a coordinator (a single process). Call before anything touches a device. ``say``
    (a status line) is told when the flags are good and the wait for the others begins."""
    coordinator = coordinator or os.environ.get("FEASO_COORDINATOR")
    if not coordinator:
        return False
    # CPU devices of several processes
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    timeout = _connect_timeout()
    say = say or (lambda message: None)
    if coordinator == "slurm":
        if "SLURM_JOB_ID" not in os.environ:
            raise DistributedError(
                "--coordinator slurm: not inside a SLURM job (no SLURM_JOB_ID); give HOST:PORT "
                "instead"
            )
        say(f"joining the job's other processes (waiting up to {timeout} s) ...")
        _join("--coordinator slurm", timeout, cluster_detection_method="slurm")
        return True
    try:
        n = int(num_processes if num_processes is not None else os.environ["FEASO_NUM_PROCESSES"])
        i = int(process_id if process_id is not None else os.environ["FEASO_PROCESS_ID"])
    except KeyError as e:
        raise DistributedError(
            f"--coordinator {coordinator} needs --num-processes and --process-id (or ${e.args[0]})"
        ) from None
    except ValueError as e:
        raise DistributedError(f"--num-processes and --process-id must be integers ({e})") from None
    if not (n >= 1 and 0 <= i < n):
        raise DistributedError(f"--process-id must be in [0, {n}), got {i}")
    if ":" not in coordinator:
        raise DistributedError(f"--coordinator must be HOST:PORT, got {coordinator!r}")
    say(f"joining {n} processes at {coordinator} as process {i} (waiting up to {timeout} s) ...")
    if i != 0:  # JAX aborts the whole process when the coordinator does not answer: ask first
        _wait_for(coordinator, timeout)
    _join(
        f"--coordinator {coordinator}",
        timeout,
        coordinator_address=coordinator,
        num_processes=n,
        process_id=i,
    )
    return True


def _connect_timeout() -> int:
    text = os.environ.get("FEASO_CONNECT_TIMEOUT", "120")
    try:
        seconds = int(text)
    except ValueError:
        seconds = 0
    if not 1 <= seconds <= 86_400:
        raise DistributedError(
            f"FEASO_CONNECT_TIMEOUT must be whole seconds in [1, 86400], got {text!r}"
        )
    return seconds


def _wait_for(coordinator: str, timeout: int) -> None:
    """Return once something listens at the coordinator's HOST:PORT; a ``DistributedError`` after
    ``timeout`` seconds of nobody there."""
    host, _, port = coordinator.rpartition(":")
    try:
        address = (host.strip("[]"), int(port))
    except ValueError:
        raise DistributedError(f"--coordinator must be HOST:PORT, got {coordinator!r}") from None
    deadline = time.monotonic() + timeout
    while True:
        try:
            socket.create_connection(address, timeout=1.0).close()
            return
        except OSError:
            if time.monotonic() > deadline:
                raise DistributedError(
                    f"--coordinator {coordinator}: no process 0 listening there within {timeout} s "
                    "(is it started, with the same address, and is the port open?)"
                ) from None
            time.sleep(0.5)


def _join(what: str, timeout: int, **how) -> None:
    """``jax.distributed.initialize(**how)``, every failure (no coordinator within ``timeout``
    s, not inside a SLURM job) one line naming ``what``."""
    try:
        jax.distributed.initialize(initialization_timeout=timeout, **how)
    except Exception as e:  # JAX raises RuntimeError, ValueError or its runtime's own errors
        text = str(e).strip().splitlines()
        raise DistributedError(
            f"{what}: could not join the other processes within {timeout} s "
            f"({type(e).__name__}: {text[0][:160] if text else ''})"
        ) from None


def is_primary() -> bool:
    return jax.process_index() == 0


def barrier(name: str) -> None:
    """Wait until every process gets here (a no-op for one process)."""
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices(name)


def agree(ok: bool) -> bool:
    """True on every process only when ``ok`` is true on all of them (so all stop when any one
    refuses a run, e.g. the primary finding ``--out`` taken or another missing its config)."""
    if jax.process_count() == 1:
        return ok
    from jax.experimental import multihost_utils

    return bool(np.all(multihost_utils.process_allgather(np.int32(ok))))


def host_local(tree):
    """A replicated state as NumPy arrays of this process (a device's full copy of each leaf)."""
    return jax.tree.map(
        lambda a: np.asarray(a.addressable_data(0)) if isinstance(a, jax.Array) else a, tree
    )


def replicate(tree, mesh):
    """NumPy or local arrays as arrays replicated on every device of ``mesh`` (all processes)."""
    if mesh is None:
        return tree
    from jax.sharding import NamedSharding, PartitionSpec

    # each process holds the whole (replicated) value; device_put would compare the processes'
    # copies, and a state's nan placeholders (unplayed generations) never compare equal
    sharding = NamedSharding(mesh, PartitionSpec())
    return jax.tree.map(
        lambda a: jax.make_array_from_process_local_data(sharding, np.asarray(a)), tree
    )
