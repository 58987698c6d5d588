"""The studies' figures: the benchmark's bars (paper Tables 10-14), the generalisation
benchmark's styles, the search's map of the box, a sweep's axis and a fitness landscape (a
run's own figures are ``studies.plots``).

matplotlib is imported inside the functions with the non-interactive Agg backend
(``studies.figures``), so the package imports without a display.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.studies.figures import pyplot, save, unit_label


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
    ax.set_ylabel(unit_label(space))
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
