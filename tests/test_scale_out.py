"""One generation's matches over several devices and several processes give the same evolution.

Real `feaso evolve` processes on the CPU: emulated devices (XLA's host device count) and two
processes joined by `jax.distributed` on localhost, each compared with one process on one device.
"""

import os
import socket
import subprocess
import sys

import pytest


def _env(devices=1):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}
    flags = [f for f in env.get("XLA_FLAGS", "").split() if "device_count" not in f]
    env["XLA_FLAGS"] = " ".join(flags + [f"--xla_force_host_platform_device_count={devices}"])
    return env


def _evolve(args, env):
    return subprocess.Popen([sys.executable, "-m", "feaso_jax", "evolve", *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(p):
    out, err = p.communicate(timeout=900)
    assert p.returncode == 0, err[-3000:]
    return out


def _results(run):
    return (run / "history.csv").read_text(), (run / "best.json").read_text()


@pytest.fixture(scope="module")
def one_device(reference):
    """conftest's tiny run (seed 3), played on one device."""
    return _results(reference[0])


@pytest.fixture(scope="module")
def emulated_runs(tiny, tmp_path_factory):
    """The tiny run on 2 and on 4 emulated devices, as two processes at once (their compiles
    are single-threaded, so the two CPU cores take one each)."""
    runs = {d: tmp_path_factory.mktemp(f"dev{d}") / "run" for d in (2, 4)}
    procs = {d: _evolve(["--config", str(tiny), "--out", str(run), "--seed", "3"], _env(d)) for d, run in runs.items()}
    for p in procs.values():
        _finish(p)
    return {d: _results(run) for d, run in runs.items()}


@pytest.mark.parametrize("devices", [2, 4])
def test_emulated_devices_evolve_like_one(emulated_runs, one_device, devices):
    assert emulated_runs[devices] == one_device


def _free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def test_two_processes_with_jax_distributed_evolve_like_one(tiny, one_device, tmp_path):
    run, port = tmp_path / "run", _free_port()
    procs = [
        _evolve(["--config", str(tiny), "--out", str(run), "--seed", "3", "--coordinator", f"localhost:{port}",
                 "--num-processes", "2", "--process-id", str(i)], _env(1))
        for i in range(2)
    ]
    outs = [_finish(p) for p in procs]
    assert _results(run) == one_device
    assert "done:" in outs[0] and "done:" not in outs[1]  # process 0 alone reports and writes


@pytest.mark.parametrize(
    "args,message",
    [
        (["--coordinator", "localhost:1"], "needs --num-processes and --process-id"),
        (["--coordinator", "localhost:1", "--num-processes", "2", "--process-id", "2"], "--process-id must be in [0, 2)"),
        (["--coordinator", "nohost", "--num-processes", "2", "--process-id", "0"], "HOST:PORT"),
        (["--coordinator", "slurm"], "not inside a SLURM job"),
        (["--coordinator", "127.0.0.1:1", "--num-processes", "2", "--process-id", "1"], "no process 0 listening there within 2 s"),
    ],
)
def test_bad_distributed_flags_give_one_line(tiny, tmp_path, args, message):
    """Bad flags, no SLURM job, nobody at the coordinator's address: exit 2 and the error line
    (after the status line that the wait began, for the last), never a hang or an abort."""
    env = {**{k: v for k, v in _env(1).items() if not k.startswith(("FEASO_", "SLURM_"))}, "FEASO_CONNECT_TIMEOUT": "2"}
    p = _evolve(["--config", str(tiny), "--out", str(tmp_path / "run"), *args], env)
    out, err = p.communicate(timeout=120)
    lines = err.strip().splitlines()
    assert p.returncode == 2 and message in lines[-1] and len(lines) <= 2 and "Traceback" not in err, err
    assert len(lines) == 1 or lines[0].startswith("feaso evolve: joining 2 processes")
    assert not (tmp_path / "run").exists()
