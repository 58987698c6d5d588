"""Figures a person would rather look at than read: the formation (paper Fig. 3).

matplotlib is imported inside the functions with the non-interactive Agg backend, so the
package imports without a display and a headless run can write PNG files.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.field import FIELD


def _pitch(ax):
    """Draw the 30 x 20 m pitch (design.md §2): lines, penalty areas, goals."""
    from matplotlib.patches import Circle

    hl, hw = FIELD.half_length, FIELD.half_width
    ax.set_facecolor("#3d8b3d")
    line = dict(color="white", lw=1.2)
    ax.plot([-hl, hl, hl, -hl, -hl], [-hw, -hw, hw, hw, -hw], **line)
    ax.plot([0, 0], [-hw, hw], **line)
    ax.add_patch(Circle((0, 0), 2.0, fill=False, **line))
    for side in (-1, 1):
        x0 = side * hl
        x1 = side * (hl - FIELD.penalty_depth)
        y = FIELD.penalty_width / 2
        ax.plot([x0, x1, x1, x0], [-y, -y, y, y], **line)
        g = FIELD.goal_width / 2
        ax.plot([x0, x0 + side * FIELD.goal_depth], [g, g], color="white", lw=2)
        ax.plot([x0, x0 + side * FIELD.goal_depth], [-g, -g], color="white", lw=2)
    ax.set_xlim(-hl - 1, hl + 1)
    ax.set_ylim(-hw - 1, hw + 1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def formation_figure(strategy, balls, path, title="KKBase"):
    """Save a figure of the home team's role targets (design.md §4) for each ball position.

    ``strategy``: (9,) strategy vector; ``balls``: list of (x, y) ball positions, one panel each;
    ``path``: the PNG to write. Returns the path.
    """
    import jax.numpy as jnp
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from feaso_jax.teams.base import ROLE_NAMES
    from feaso_jax.teams.home import role_targets

    fig, axes = plt.subplots(1, len(balls), figsize=(5.2 * len(balls), 3.9), squeeze=False)
    for ax, ball in zip(axes[0], balls):
        _pitch(ax)
        targets = np.asarray(role_targets(jnp.asarray(strategy, jnp.float32), jnp.asarray(ball, jnp.float32)))
        ax.scatter(targets[:, 0], targets[:, 1], s=90, c="#1f4fd1", edgecolors="white", zorder=3)
        for name, (x, y) in zip(ROLE_NAMES, targets):
            ax.annotate(name, (x, y), xytext=(4, 4), textcoords="offset points", color="white", fontsize=8, zorder=4)
        cd = targets[ROLE_NAMES.index("CD")]
        ax.plot([ball[0], -FIELD.half_length], [ball[1], 0.0], color="yellow", lw=0.8, ls="--", zorder=2)
        ax.plot([ball[0], cd[0]], [ball[1], cd[1]], color="yellow", lw=1.5, zorder=2)
        ax.scatter([ball[0]], [ball[1]], s=60, c="white", edgecolors="black", zorder=5)
        ax.set_title(f"ball at ({ball[0]:g}, {ball[1]:g}) m", fontsize=10)
    fig.suptitle(f"{title}: role targets (home attacks to the right; dashed: ball to own goal)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
