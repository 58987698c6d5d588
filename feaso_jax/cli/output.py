"""What the subcommands print while they work: progress, status lines, warnings, Ctrl-C."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
import warnings

from feaso_jax.studies.progress import Rate


@contextlib.contextmanager
def warnings_as_lines(prog: str):
    """Every warning raised inside (a damaged checkpoint set aside, an unusable cache, a
    library's) as a ``prog: warning: ...`` line on stderr as it happens, not Python's
    ``file:line: UserWarning:`` form; each message once per place it is raised from."""
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = lambda message, *_, **__: print(
            f"{prog}: warning: {message}", file=sys.stderr, flush=True
        )
        yield


class MatchProgress:
    """``done/total matches, matches/s, ETA`` on stderr: one line rewritten in place on a
    terminal; elsewhere (a log file, nohup) a plain line at most every ``PLAIN_EVERY_S`` seconds
    and at the end, so a long benchmark in a log is not silent.

    Several ``play_batches`` calls can share one display (``batches(label)`` gives each its
    callback). The rate is timed from the end of the first device call, which includes a compile.
    """

    PLAIN_EVERY_S = 60.0

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self._rate = Rate()
        self._plain_at = time.monotonic()

    def skip(self, matches: int) -> None:
        """Count ``matches`` as done without playing them (taken from an interrupted run)."""
        self.done += matches
        self._rate = Rate()  # the rate is of matches played here

    def batches(self, label: str = ""):
        base = self.done

        def on_batch(done, _total):
            self.done = base + done
            self._show(label)

        return on_batch

    def _show(self, label: str) -> None:
        line = f"{label + ': ' if label else ''}{self.done}/{self.total} matches"
        rate_eta = self._rate.update(self.done, self.total - self.done)
        if rate_eta:
            line += f", {rate_eta[0]:.1f} matches/s, ETA {fmt_seconds(rate_eta[1])}"
        if self.stream.isatty():
            self.stream.write("\r" + line + "\033[K" + ("\n" if self.done == self.total else ""))
        elif self.done == self.total or time.monotonic() - self._plain_at >= self.PLAIN_EVERY_S:
            self._plain_at = time.monotonic()
            self.stream.write(line + "\n")
        self.stream.flush()


def status(msg: str) -> None:
    """A status line on stderr, on a terminal or not (the run's header, "compiling ..."): a
    command piped to a log says what it is doing before its first generation or batch ends."""
    print(msg, file=sys.stderr, flush=True)


def progress(msg: str) -> None:
    """A progress line on stderr, on a terminal or not (a generation's line, a race's round)."""
    print(msg, file=sys.stderr, flush=True)


class StopAtGeneration:
    """Ctrl-C during a run: the first asks it to stop once the generation in progress is
    checkpointed (nothing is lost, and no exception lands inside JAX's own callbacks, where
    Python would only print it and carry on); a second stops at once."""

    def __init__(self, prog: str):
        self.prog, self.asked = prog, False

    def __enter__(self):
        self._before = signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def _on_sigint(self, signum, frame):
        if self.asked:
            raise KeyboardInterrupt
        self.asked = True
        print(
            f"{self.prog}: stopping after this generation (Ctrl-C again to stop now)",
            file=sys.stderr,
            flush=True,
        )

    def check(self) -> None:
        """Called between generations: stop here if asked."""
        if self.asked:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        signal.signal(signal.SIGINT, self._before)
        return False


def fmt_seconds(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def speed(rate_eta) -> str:
    """``"  R matches/s  ETA T"`` of a (matches per second, seconds left) pair, or "" where there
    is none yet (a progress line's tail)."""
    return f"  {rate_eta[0]:.1f} matches/s  ETA {fmt_seconds(rate_eta[1])}" if rate_eta else ""


class Interrupts:
    """Ctrl-C from the first moment: raised as KeyboardInterrupt where Python can (``main`` then
    prints the line that says how to go on and ends the process). Raised inside a callback
    (JAX's garbage-collection callback and importlib's run in the first seconds) Python would
    report it as unraisable and carry on: such a report is dropped, and the process ends
    ``SWALLOWED_S`` later, unless ``main`` handled the interrupt, with the line ``PROG:
    interrupted`` and exit code 130. Every output is written whole or not at all, so ending
    there loses only the work in progress."""

    SWALLOWED_S = 3.0

    def __init__(self, prog: str):
        self.prog, self.handled = prog, False

    def install(self) -> None:
        signal.signal(signal.SIGINT, self._on_sigint)
        default = sys.unraisablehook
        sys.unraisablehook = lambda report: (
            None if isinstance(report.exc_value, KeyboardInterrupt) else default(report)
        )

    def _on_sigint(self, signum, frame):
        timer = threading.Timer(self.SWALLOWED_S, self._swallowed)
        timer.daemon = True
        timer.start()
        raise KeyboardInterrupt

    def _swallowed(self) -> None:
        if not self.handled:
            print(f"{self.prog}: interrupted", file=sys.stderr, flush=True)
            os._exit(130)
