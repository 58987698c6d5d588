"""Figures a person would rather look at than read: the formation (paper Fig. 3), a run's
curves (Figs. 9, 10, 13), the benchmark's bars (Tables 10-14) and the search's map of the box.

matplotlib is imported inside the functions with the non-interactive Agg backend, so the
package imports without a display and a headless run can write PNG files.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.engine.field import FIELD
from feaso_jax.files import atomic_output
from feaso_jax.studies.figures import pyplot, save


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
    ax.set_ylabel(_unit_label(space))
    ax.legend()
    fig.tight_layout()
    save(fig, path)
    return path


def _unit_label(space) -> str:
    return (
        "metres"
        if set(space.units) == {"m"}
        else ", ".join(f"{n} ({u})" for n, u in zip(space.names, space.units))
    )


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
    axes[0][0].set_ylabel(_unit_label(space))
    fig.colorbar(
        plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=axes[0].tolist(), label="fitness"
    )
    save(fig, path)
    return path


def benchmark_figure(tables, path):
    """The benchmark (paper Tables 10-14) as bars: goals against, possession against and
    fitness per opponent, one bar per home team, the confidence intervals as error bars, and
    Welch's p of KKEvolved vs KKBase above the goals against."""
    import math

    from feaso_jax.studies.benchmark import HOME_TEAMS

    plt = pyplot()
    opponents = [t["opponent"] for t in tables]
    x = np.arange(len(opponents))
    width = 0.8 / len(HOME_TEAMS)
    colours = {"KKRandom": "#999999", "KKBase": "#d1701f", "KKEvolved": "#1f4fd1"}
    panels = (
        ("goals_against", "goals against per match", 1.0),
        ("goals_for", "goals for per match", 1.0),
        ("possession_against", "% possession against", 100.0),
        ("fitness", "fitness f(x) per match", 1.0),
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8))
    for ax, (m, label, scale) in zip(axes, panels):
        for j, h in enumerate(HOME_TEAMS):
            s = [t["teams"][h][m] for t in tables]
            mean = np.array([scale * v["mean"] for v in s])
            err = np.array(
                [[scale * (v["mean"] - v["low"]), scale * (v["high"] - v["mean"])] for v in s]
            ).T
            ax.bar(
                x + (j - 1) * width,
                mean,
                width,
                yerr=np.nan_to_num(err),
                capsize=3,
                label=h,
                color=colours[h],
            )
        ax.set_xticks(x, opponents, rotation=20)
        ax.set_title(label, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        if m == "goals_against":
            for i, t in enumerate(tables):
                c = next(
                    c
                    for c in t["comparisons"]
                    if (c["a"], c["b"], c["measure"]) == ("KKEvolved", "KKBase", m)
                )
                top = max(
                    scale * t["teams"][h][m]["high"]
                    for h in HOME_TEAMS
                    if math.isfinite(t["teams"][h][m]["high"])
                )
                ax.annotate(
                    f"p={c['welch']['p']:.2g}", (i, top), ha="center", va="bottom", fontsize=7
                )
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return path


def generalisation_figure(summary: dict, path):
    """The generalisation benchmark's styles (``studies.generalisation``) on the two style
    dimensions the difference follows most, coloured by the difference in goals against
    (KKEvolved - KKBase), ringed where it is significant after Holm."""
    from feaso_jax.studies.generalisation import axes_that_matter
    from feaso_jax.teams.styles import STYLES

    plt = pyplot()
    a, b = axes_that_matter(summary)
    rows = summary["per_style"]
    x = np.array([r["style"][a] for r in rows])
    y = np.array([r["style"][b] for r in rows])
    d = np.array([r["goals_against"]["mean_difference"] for r in rows])
    sig = np.array([r["verdict"] != "no difference" for r in rows])
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    lim = max(float(np.max(np.abs(d))), 1e-3)
    sc = ax.scatter(x, y, c=d, cmap="RdBu_r", vmin=-lim, vmax=lim, s=60, edgecolors="none")
    if sig.any():
        ax.scatter(
            x[sig],
            y[sig],
            s=140,
            facecolors="none",
            edgecolors="black",
            linewidths=1.2,
            label="significant (Holm)",
        )
        ax.legend(loc="best", fontsize=8)
    fig.colorbar(sc, ax=ax, label="goals against per match, evolved - KKBase")
    units = dict(zip(STYLES.space.names, STYLES.space.units))
    ax.set_xlabel(f"{a} ({units[a]})")
    ax.set_ylabel(f"{b} ({units[b]})")
    ax.set_title(
        f"{summary['styles']} fresh styles, {summary['matches_per_style']} matches each per team",
        fontsize=10,
    )
    fig.tight_layout()
    save(fig, path)
    return path


def search_figure(races: dict, space, path):
    """The map of the box (``studies.search``): for each opponent's race, the winner's paired
    difference to KKBase on its fresh confirmation matches, goals against (left) and fitness
    (middle), with 95 % CIs and the paired p (blue: better than KKBase, red: worse, grey: not
    resolved); and each winner's strategy next to KKBase's, gene by
    gene, inside the box's bounds (right), so a person sees where the better defences lie."""
    plt = pyplot()
    opponents = list(races)
    y = np.arange(len(opponents))[::-1]
    fig, axes = plt.subplots(
        1, 3, figsize=(14.0, 0.6 * len(opponents) + 2.6), gridspec_kw={"width_ratios": (1, 1, 1.6)}
    )
    for ax, (m, label) in zip(
        axes,
        (
            ("goals_against", "goals against per match, winner − KKBase"),
            ("fitness", "fitness per match, winner − KKBase"),
        ),
    ):
        for yi, opp in zip(y, opponents):
            c = races[opp]["confirmation"][m]
            d, lo, hi = c["mean_difference"], c["difference_low"], c["difference_high"]
            better, worse = ((hi < 0), (lo > 0)) if m == "goals_against" else ((lo > 0), (hi < 0))
            # CI clear of 0 either way, or not
            colour = "#1f4fd1" if better else "#c0392b" if worse else "#999999"
            ax.errorbar([d], [yi], xerr=[[d - lo], [hi - d]], fmt="o", capsize=4, color=colour)
            ax.annotate(
                f"p={c['paired']['p']:.2g}, n={c['winner']['n']}",
                (hi, yi),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=7,
            )
        ax.axvline(0, color="black", lw=0.8)
        ax.set_yticks(y, opponents)
        ax.set_title(label, fontsize=10)
        ax.grid(axis="x", alpha=0.3)
    ax = axes[2]
    genes = np.arange(space.dim)
    ax.fill_between(genes, space.lower, space.upper, color="#eeeeee", label="the box")
    ax.plot(genes, space.seed, "k--o", label="KKBase")
    for opp in opponents:
        w = races[opp]["winner"]
        ax.plot(genes, w["strategy"], "o-", alpha=0.8, label=f"{opp}: {w['name']}")
    ax.set_xticks(genes, space.names, rotation=30)
    ax.set_ylabel(_unit_label(space))
    ax.set_title("each race's winner", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save(fig, path)
    return path


def sweep_axis_figure(axis: str, lines: list[dict], path):
    """One swept axis (``sweep_report.axis_lines``): the EA's final BSF against KKBase's score
    in the same evaluation (left), and the gain of the run's best over KKBase on fresh matches
    (right), each as mean ± sd over the seeds, with every seed's value as a dot."""
    plt = pyplot()
    xs = [p["x"] for line in lines for p in line["points"]]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    ticks = list(dict.fromkeys(xs)) if not numeric else None
    pos = (lambda x: x) if numeric else (lambda x: ticks.index(x))
    fresh = all(p["gain"] is not None for line in lines for p in line["points"])
    panels = [("bsf", "final BSF (the EA's own estimate)")] + (
        [("gain", "gain over KKBase on fresh matches")] if fresh else []
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 3.8), squeeze=False)
    for ax, (m, title) in zip(axes[0], panels):
        for line in lines:
            pts = sorted(line["points"], key=lambda p: pos(p["x"]))
            x = np.array([pos(p["x"]) for p in pts], float)
            v = [np.asarray(p[m], float) for p in pts]
            mean = np.array([a.mean() for a in v])
            sd = np.array([a.std(ddof=1) if a.size > 1 else 0.0 for a in v])
            drawn = ax.errorbar(x, mean, yerr=sd, fmt="o-", capsize=3, label=line["label"] or None)
            for xi, a in zip(x, v):
                ax.plot(np.full(a.size, xi), a, ".", color=drawn[0].get_color(), alpha=0.35)
        if m == "bsf":
            kk = np.concatenate(
                [np.asarray(p["kkbase"], float) for line in lines for p in line["points"]]
            )
            ax.axhline(kk.mean(), color="grey", ls="--", label="KKBase (EA's evaluation)")
        else:
            ax.axhline(0.0, color="grey", ls="--", label="no gain")
        ax.set_xlabel(axis)
        ax.set_title(title, fontsize=10)
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), [str(t) for t in ticks])
        elif all(isinstance(x, int) for x in xs):
            ax.set_xticks(sorted(set(xs)))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
    return path


def landscape_figure(panels: dict, xs, ys, x_name: str, y_name: str, marks: dict, path):
    """Heatmaps of a 2-D strategy slice (``feaso_jax.studies.landscape``): one panel per
    {title: (len(ys), len(xs)) array}, with ``marks`` {label: (x, y)} (KKBase, an evolved
    strategy) drawn on every panel."""
    plt = pyplot()
    cols = min(len(panels), 2)
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(5.0 * cols, 4.0 * rows), squeeze=False, layout="constrained"
    )
    dx, dy = (
        (xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.5,
        (ys[1] - ys[0]) / 2 if len(ys) > 1 else 0.5,
    )
    extent = (xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy)
    for ax, (title, z) in zip(axes.flat, panels.items()):
        im = ax.imshow(np.asarray(z), origin="lower", extent=extent, aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax)
        for (label, (x, y)), style in zip(marks.items(), ("w*", "r^", "cs")):
            ax.plot([x], [y], style, ms=11, mec="k", label=label)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(f"{x_name} (m)")
        ax.set_ylabel(f"{y_name} (m)")
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    axes[0][0].legend(fontsize=8, loc="upper right")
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
