"""Where every figure is drawn and written: matplotlib with the non-interactive Agg backend
(imported on first use, so the package imports without a display and a headless run writes PNG
files), and a figure saved whole or not at all."""

from __future__ import annotations

from feaso_jax.files import atomic_output


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend."""
    import matplotlib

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
