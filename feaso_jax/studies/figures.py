"""Where every figure is drawn and written: matplotlib with the non-interactive Agg backend
(imported on first use, so the package imports without a display and a headless run writes PNG
files), and a figure saved whole or not at all. matplotlib is the ``plots`` extra: without it a
figure that is the command's product (``feaso formation``, a GIF replay) is one line naming the
extra, and the figures beside a run's, a benchmark's or a search's results are skipped with one
warning (``optional``)."""

from __future__ import annotations

import warnings

from feaso_jax.errors import UserError
from feaso_jax.files import atomic_output


class PlotsMissing(UserError):
    """A figure was asked for and matplotlib is not installed."""


_warned = []


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (``PlotsMissing`` without matplotlib)."""
    try:
        import matplotlib
    except ImportError:
        raise PlotsMissing(
            "figures need matplotlib, which is not installed: pip install 'feaso_jax[plots]'"
        ) from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path, dpi: int = 90) -> None:
    """Write ``fig`` to ``path`` whole or not at all (a full disk leaves the old figure), then
    free it."""
    plt = pyplot()
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)


def optional(draw, *args, **kwargs):
    """``draw(*args, **kwargs)``, a figure beside the results; without matplotlib None, and one
    warning per process that the figures were skipped."""
    try:
        return draw(*args, **kwargs)
    except PlotsMissing as e:
        if not _warned:
            _warned.append(True)
            warnings.warn(f"no figures written: {e}", stacklevel=2)
        return None


def unit_label(space) -> str:
    """The axis label of a strategy space's values: "metres" when every value is a distance,
    else each name with its unit."""
    return (
        "metres"
        if set(space.units) == {"m"}
        else ", ".join(f"{n} ({u})" for n, u in zip(space.names, space.units))
    )
