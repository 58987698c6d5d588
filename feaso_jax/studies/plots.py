"""A run's and a match's figures: the formation (paper Fig. 3), a run's curves (Figs. 9, 10,
13), its adversary, its raced front and a replay as a GIF (the studies' figures are
``studies.report_plots``).

matplotlib is imported inside the functions with the non-interactive Agg backend, so the
package imports without a display and a headless run can write PNG files.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.measures import describe
from feaso_jax.files import atomic_output
from feaso_jax.studies.figures import pyplot, save, unit_label


def _pitch(ax):
    """Draw the 30 x 20 m pitch (docs/design.md §2): lines, penalty areas, goals."""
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


def formation_figure(team, strategy, balls, path, title="KKBase"):
    """Save a figure of the home team's role targets (docs/design.md §4) for each ball position.

    ``team``: the home team; ``strategy``: (d,) a vector of its strategy space; ``balls``: list
    of (x, y) ball positions, one panel each; ``path``: the PNG to write. Returns the path.
    """
    import jax
    import jax.numpy as jnp

    from feaso_jax.engine.policy import ROLE_NAMES, formation_targets

    # one jitted call for every panel: op by op it took seconds
    vector = jnp.asarray(strategy, jnp.float32)
    every = np.asarray(
        jax.jit(jax.vmap(lambda b: formation_targets(team, vector, b)))(
            jnp.asarray(balls, jnp.float32)
        )
    )
    plt = pyplot()
    fig, axes = plt.subplots(1, len(balls), figsize=(5.2 * len(balls), 3.9), squeeze=False)
    for ax, ball, targets in zip(axes[0], balls, every):
        _pitch(ax)
        ax.scatter(targets[:, 0], targets[:, 1], s=90, c="#1f4fd1", edgecolors="white", zorder=3)
        for name, (x, y) in zip(ROLE_NAMES, targets):
            ax.annotate(
                name,
                (x, y),
                xytext=(4, 4),
                textcoords="offset points",
                color="white",
                fontsize=8,
                zorder=4,
            )
        cd = targets[ROLE_NAMES.index("CD")]
        ax.plot(
            [ball[0], -FIELD.half_length], [ball[1], 0.0], color="yellow", lw=0.8, ls="--", zorder=2
        )
        ax.plot([ball[0], cd[0]], [ball[1], cd[1]], color="yellow", lw=1.5, zorder=2)
        ax.scatter([ball[0]], [ball[1]], s=60, c="white", edgecolors="black", zorder=5)
        ax.set_title(f"ball at ({ball[0]:g}, {ball[1]:g}) m", fontsize=10)
    fig.suptitle(
        f"{title}: role targets (home attacks to the right; dashed: ball to own goal)", fontsize=11
    )
    fig.tight_layout()
    save(fig, path)
    return path


def bsf_asf_figure(rows, path, race=None):
    """Paper Fig. 9: best-so-far and average-so-far fitness per generation, with KKBase's; after
    a race (``studies.race``), the winner's and KKBase's mean fitness on the fresh confirmation
    matches, with the winner's confidence interval, at the right end."""
    plt = pyplot()
    g = [r["generation"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(g, [r["bsf"] for r in rows], "o-", label="best so far (BSF)")
    ax.plot(g, [r["asf"] for r in rows], "s-", label="population average (ASF)")
    ax.axhline(rows[0]["kkbase"], color="grey", ls="--", label="KKBase (seed)")
    if race is not None:
        f = race["confirmation"]["fitness"]
        w, kk, x = f["winner"], f["kkbase"], g[-1] + 0.6
        ax.errorbar(
            [x],
            [w["mean"]],
            yerr=[[w["mean"] - w["low"]], [w["high"] - w["mean"]]],
            fmt="D",
            color="C3",
            capsize=4,
            label=f"race winner, {w['n']} fresh matches (mean, 95 % CI)",
        )
        ax.plot(
            [x], [kk["mean"]], "x", color="black", ms=8, label="KKBase on the same fresh matches"
        )
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness f(x) (PFEM aggregate)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, path)
    return path


def strategy_bars_figure(best, space, path):
    """Paper Fig. 13: the evolved strategy next to the seed of its ``space``, gene by gene, with
    the difference."""
    plt = pyplot()
    best, seed = np.asarray(best), np.asarray(space.x_seed)
    x = np.arange(space.dim)
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    ax.bar(x - 0.27, seed, 0.27, label="KKBase (seed)", color="#999999")
    ax.bar(x, best, 0.27, label="evolved (best)", color="#1f4fd1")
    ax.bar(x + 0.27, best - seed, 0.27, label="difference", color="#d1701f")
    ax.axhline(0, color="black", lw=0.8)
    ax.set_xticks(x, space.names, rotation=30)
    ax.set_ylabel(unit_label(space))
    ax.legend()
    fig.tight_layout()
    save(fig, path)
    return path


def population_figure(population, fitness, generations, path, space):
    """Paper Fig. 10: the population of two generations, each individual a line across the
    genes of ``space``, coloured by its fitness."""
    plt = pyplot()
    fig, axes = plt.subplots(
        1,
        len(generations),
        figsize=(5.5 * len(generations), 3.8),
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    f_all = np.concatenate([np.asarray(fitness[g]) for g in generations])
    norm = plt.Normalize(np.nanmin(f_all), np.nanmax(f_all))
    for ax, g in zip(axes[0], generations):
        for x, f in zip(np.asarray(population[g]), np.asarray(fitness[g])):
            ax.plot(space.names, x, "o-", color=plt.cm.viridis(norm(f)), alpha=0.8)
        ax.set_title(f"generation {g}")
        ax.tick_params(axis="x", rotation=30)
    axes[0][0].set_ylabel(unit_label(space))
    fig.colorbar(
        plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=axes[0].tolist(), label="fitness"
    )
    save(fig, path)
    return path


def replay_gif(frames, path, title="", seconds_per_image=0.5, fps=10):
    """A match (a ``rollout.Frame`` history on the host) as an animated GIF drawn in 2-D: the
    home team in blue, the opponent in red (fallen players hollow), the ball in white, with the
    clock, score and play mode. One image per ``seconds_per_image`` of game time."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from feaso_jax.engine import playmodes as pm
    from feaso_jax.engine.model import N_PER_TEAM

    plt = pyplot()
    t = np.asarray(frames.time)
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    idx = np.arange(0, len(t), max(1, round(seconds_per_image / dt)))
    pos, ball, fallen = np.asarray(frames.pos), np.asarray(frames.ball), np.asarray(frames.fallen)
    mode, goals = np.asarray(frames.mode), np.asarray(frames.goals)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    _pitch(ax)
    colours = np.array(["#1f4fd1"] * N_PER_TEAM + ["#d12f1f"] * (pos.shape[1] - N_PER_TEAM))
    players = ax.scatter(pos[0, :, 0], pos[0, :, 1], s=60, c=colours, edgecolors="white", zorder=3)
    ball_dot = ax.scatter([ball[0, 0]], [ball[0, 1]], s=30, c="white", edgecolors="black", zorder=4)
    label = ax.set_title("")

    def draw(k):
        i = idx[k]
        players.set_offsets(pos[i])
        players.set_facecolors([("none" if f else c) for c, f in zip(colours, fallen[i])])
        ball_dot.set_offsets(ball[i, :2][None])
        label.set_text(
            f"{title}  {t[i]:5.1f} s  {goals[i, 0]}:{goals[i, 1]}  "
            f"{pm.PLAY_MODE_NAMES[int(mode[i])]}"
        )
        return players, ball_dot, label

    try:
        with atomic_output(path) as tmp:
            FuncAnimation(fig, draw, frames=len(idx), blit=False).save(
                tmp, writer=PillowWriter(fps=fps), dpi=70
            )
    finally:
        plt.close(fig)
    return path


def adversary_figure(record: dict, path):
    """The adversary's check (``studies.adversary_report``): KKBase's goals against per match
    against the archive and fresh styles with their CIs, and each generation's best attack's
    goals per match against the defences it played."""
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.6, 3.8))
    rows = [
        ("archive", record["kkbase_vs_archive"], "#c0392b"),
        ("fresh styles", record["kkbase_vs_fresh"], "#7f8c8d"),
    ]
    for i, (_, s, colour) in enumerate(rows):
        err = [[max(s["mean"] - s["low"], 0.0)], [max(s["high"] - s["mean"], 0.0)]]
        left.bar(i, s["mean"], 0.6, yerr=np.nan_to_num(err), capsize=4, color=colour)
    left.set_xticks(range(len(rows)), [r[0] for r in rows])
    left.set_ylabel("KKBase's goals against per match")
    left.set_title(
        f"difference {record['difference']['mean']:+.2f} [{record['difference']['low']:+.2f}, "
        f"{record['difference']['high']:+.2f}]",
        fontsize=10,
    )
    left.grid(axis="y", alpha=0.3)
    goals = np.asarray(record["best_attack_goals"], float)
    right.plot(np.arange(len(goals)), goals, "o-", color="#c0392b")
    right.set_xlabel("generation")
    right.set_ylabel("goals per match of the best attack")
    right.set_title("the adversary against the current defences", fontsize=10)
    right.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, path)
    return path


def front_figure(record: dict, path):
    """The raced contestants in the plane of the run's first two objectives' measures, with their
    confidence intervals: the raced front joined, KKBase's point marked, the pick circled."""
    plt = pyplot()
    mx, my = record["objectives"][:2]
    rows = record["contestants"]
    get = lambda m: np.array(
        [
            [r["measures"][m]["mean"], r["measures"][m]["low"], r["measures"][m]["high"]]
            for r in rows
        ]
    )
    x, y = get(mx), get(my)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    on = np.array([r["on_front"] for r in rows])
    ax.errorbar(
        x[1:, 0],
        y[1:, 0],
        xerr=np.abs(x[1:, 1:].T - x[1:, 0]),
        yerr=np.abs(y[1:, 1:].T - y[1:, 0]),
        fmt="o",
        color="tab:blue",
        alpha=0.7,
        label="front members of the run, raced",
    )
    order = np.argsort(x[on, 0])
    ax.plot(x[on, 0][order], y[on, 0][order], "-", color="tab:blue", alpha=0.5, label="raced front")
    ax.errorbar(
        x[:1, 0],
        y[:1, 0],
        xerr=np.abs(x[:1, 1:].T - x[:1, 0]),
        yerr=np.abs(y[:1, 1:].T - y[:1, 0]),
        fmt="*",
        markersize=14,
        color="tab:red",
        label="KKBase",
    )
    p = record["pick"]["index"]
    ax.plot(
        x[p, 0],
        y[p, 0],
        "o",
        markersize=16,
        markerfacecolor="none",
        markeredgecolor="black",
        label="picked",
    )
    ax.set_xlabel(describe(mx))
    ax.set_ylabel(describe(my))
    ax.set_title(
        f"The raced front: {rows[0]['measures'][mx]['n']} fresh matches each\nagainst "
        f"{', '.join(record['opponents'])}",
        fontsize=10,
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return path


def run_figures(state, plot_dir, race, home, adversary=None, best=None):
    """All of a run's figures (called when `feaso evolve` ends) for its ``home`` team, the
    answer being ``best`` when given (a multi-objective run's pick), else the race's winner when
    there was a race, else the best-so-far, and the adversary's check when the run had one.
    Returns the files written."""
    import jax

    from feaso_jax.studies.run_dir import history_rows

    plot_dir.mkdir(parents=True, exist_ok=True)
    h = jax.device_get(state.history)
    g = int(state.generation)
    if best is None:
        best = h.best if race is None else race["winner"]["strategy"]
    return [
        bsf_asf_figure(history_rows(state), plot_dir / "bsf_asf.png", race),
        strategy_bars_figure(best, home.space, plot_dir / "best_vs_seed.png"),
        population_figure(
            h.population, h.fitness, sorted({0, g}), plot_dir / "population.png", home.space
        ),
        formation_figure(
            home,
            best,
            [(-10.0, 5.0), (-3.0, -4.0), (6.0, 0.0)],
            plot_dir / "formation.png",
            title="evolved",
        ),
        *(
            [adversary_figure(adversary, plot_dir / "adversary.png")]
            if adversary is not None
            else []
        ),
    ]
