"""Progress figures of long work (an EA run, a sweep, a benchmark): pure Python, no JAX, so the
command line can use them before any device is touched."""

from __future__ import annotations

import contextlib
import time
import warnings


def quiet(*_) -> None:
    """A hook that is told something and does nothing with it (the default of every hook)."""
    return None


@contextlib.contextmanager
def warnings_to(emit):
    """Each warning raised inside (a damaged checkpoint set aside) handed to ``emit(message)``
    when the block ends, instead of Python's default print."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        emit(str(w.message))


class Rate:
    """Matches per second and the ETA, timed from the first ``update`` (the end of the first
    device call, which includes a compile) so the compile does not distort them."""

    def __init__(self):
        self._first = None  # (time, matches done)

    def update(self, done: int, remaining: int):
        """(matches/s, ETA s), or None until there is a rate to tell."""
        now = time.perf_counter()
        if self._first is None:
            self._first = (now, done)
            return None
        if done <= self._first[1]:
            return None
        rate = (done - self._first[1]) / max(now - self._first[0], 1e-9)
        return rate, remaining / rate
