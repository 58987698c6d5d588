"""An evolved strategy in forms a RoboCup agent can load (`feaso export`).

A strategy vector means something only through its team's policy (for the FEASO team,
``teams.home.role_targets``, docs/design.md §4). These pure functions turn a ``Strategy`` into
text for an agent outside feaso_jax:

- ``paramfile``: the parameters by name, a UT Austin Villa style parameter file (any team with
  a strategy space); the agent needs its own copy of the geometry that uses them;
- ``formation_csv``: the eleven role targets on a grid of ball positions, a formation table in
  the spirit of HELIOS' formation files (any team with a strategy space); the agent needs no
  geometry, only a lookup or an interpolation between grid points;
- ``librcsc``: a formation file HELIOS' agents load (``studies.export_librcsc``; any team);
- ``python_module``: a NumPy-only module with the FEASO team's vectorised ``role_targets`` and
  the nine distances (the ``koalas`` team only);
- ``c``: the same policy as a C header for C and C++ agents (``studies.export_c``; ``koalas``).

Every number is written as the shortest decimal that reads back as the very float32 the JAX
policy plays (``_number``): for a strategy file that is the file's own number.
"""

from __future__ import annotations

import math
import string

import numpy as np

from feaso_jax.engine.field import FIELD, clip_to_field
from feaso_jax.engine.policy import ROLE_NAMES
from feaso_jax.errors import UserError
from feaso_jax.studies import export_c, export_librcsc
from feaso_jax.studies.provenance import version
from feaso_jax.teams.home import HOME, STRATEGY_NAMES, SUPPORT
from feaso_jax.teams.strategy import Strategy

FORMATS = ("paramfile", "formation", "librcsc", "python", "c")
"""The formats of ``feaso export --format``."""
MIN_STEP, MAX_STEP = 0.05, 2 * FIELD.half_length
"""The finest and the coarsest grid of ``formation_csv``, m (0.05 m: 601 x 401 rows)."""

FRAME = (
    f"metres in the team's own frame: own goal at x = -{FIELD.half_length:g} (its centre "
    f"(-{FIELD.half_length:g}, 0)), attacking toward +x, +y to the team's left; field x in "
    f"[-{FIELD.half_length:g}, {FIELD.half_length:g}], y in [-{FIELD.half_width:g}, "
    f"{FIELD.half_width:g}]"
)
"""The coordinate convention every export states (docs/teams.md, its own frame)."""
TARGET_MARGIN = 0.5
"""The engine clips every target to the field grown by this much, m (``engine.rollout``'s
``clip_to_field(..., margin=0.5)``): the formation table holds the targets the players walk to."""


def _number(v) -> str:
    """``v`` as the shortest decimal that reads back (as float32) to the float32 the policy plays,
    in positional notation (no exponent, which every parameter-file reader parses)."""
    return np.format_float_positional(np.float32(v), unique=True, trim="0")


def _version() -> str:
    return version() or "unknown"


def _source(strategy: Strategy, source: str | None) -> str:
    text = source or f"{strategy.team.name} (no file)"
    return text.replace("\r", " ").replace("\n", " ")  # a header is one line


def paramfile(strategy: Strategy, source: str | None = None) -> str:
    """The strategy as a RoboCup 3D agent's parameter file, the kind UT Austin Villa's agents load
    with ``--paramsfile`` (their ``paramfiles/*.txt``: one ``key<TAB>value`` line per parameter,
    ``#`` comments), so an agent's positioning code reads the evolved values by name
    (``namedParams["lm_x"]``) instead of hard-coding them.

    A header of ``#`` lines names the team, the ``source`` file, the feaso_jax version, the
    frame and each parameter's unit and bounds; then one line per parameter of the team's
    strategy space, in its order. Works for any team with a strategy space."""
    space = strategy.team.space
    lines = [
        f"# feaso_jax {_version()}: strategy parameters of team {strategy.team.name}",
        f"# source: {_source(strategy, source)}",
        f"# {FRAME}",
        "# parameter: unit, bounds [lower, upper]",
    ]
    lines += [
        f"#   {n}: {u}, [{lo:g}, {hi:g}]"
        for n, u, lo, hi in zip(space.names, space.units, space.lower, space.upper)
    ]
    lines += [f"{n}\t{_number(v)}" for n, v in zip(space.names, np.asarray(strategy.x).tolist())]
    return "\n".join(lines) + "\n"


def _grid(half: float, step: float) -> list[float]:
    """-half, -half + step, ..., and +half itself (the field's edge is always a row)."""
    n = int(math.floor(2 * half / step + 1e-9))
    points = [round(-half + i * step, 9) for i in range(n + 1)]
    if points[-1] < half - 1e-9:
        points.append(half)
    return points


def ball_grid(step: float = 1.0) -> np.ndarray:
    """The ball positions of ``formation_csv`` (rows, 2): x slowest, from (-15, -10) to (15, 10)
    in steps of ``step`` m, the field's edges and corners included."""
    if not (math.isfinite(step) and MIN_STEP <= step <= MAX_STEP):
        raise UserError(
            f"the grid step must be a number of metres in [{MIN_STEP:g}, {MAX_STEP:g}], got {step}"
        )
    xs, ys = _grid(FIELD.half_length, step), _grid(FIELD.half_width, step)
    return np.array([(x, y) for x in xs for y in ys], np.float64)


def formation_targets_on(strategy: Strategy, balls) -> np.ndarray:
    """Where the team playing ``strategy`` stands (n, 11, 2) for each ball of ``balls`` (n, 2),
    m in its frame: ``engine.policy.formation_targets`` (its targets while the other side
    restarts, so nobody goes for the ball) clipped as the engine clips them, in one vmapped call."""
    import jax
    import jax.numpy as jnp

    from feaso_jax.engine.policy import formation_targets

    team, x = strategy.team, jnp.asarray(strategy.x, jnp.float32)
    play = jax.jit(
        jax.vmap(lambda b: clip_to_field(formation_targets(team, x, b), margin=TARGET_MARGIN))
    )
    return np.asarray(play(jnp.asarray(balls, jnp.float32)))


def formation_csv(strategy: Strategy, step: float = 1.0, source: str | None = None) -> str:
    """The team's formation as a table: where each of the eleven roles stands for each ball
    position of a grid over the field, like the ball-and-players samples of HELIOS' formation
    files (agent2d), from which an agent looks up or interpolates its role's target for the
    ball it sees. The positions are ``engine.policy.formation_targets`` (the team's targets while
    the other side restarts, so nobody goes for the ball; for the FEASO team the role targets of
    paper Fig. 3) clipped as the engine clips them (``TARGET_MARGIN``; the FEASO team's are on
    the field already), computed in one vmapped call.

    CSV: a leading ``#`` line stating the team, the source, the version and the frame (metres,
    the team's own frame, own goal at x = -15), the header ``ball_x,ball_y,G_x,G_y,...,CD_x,CD_y``
    (roles in ``ROLE_NAMES`` order), then one row per ball position (``ball_grid(step)``). Works
    for any team with a strategy space."""
    balls = ball_grid(step)
    team, targets = strategy.team, formation_targets_on(strategy, balls)
    lines = [
        f"# feaso_jax {_version()}: formation of team {team.name} (strategy: "
        f"{_source(strategy, source)}), one row per ball position on a grid of step {step:g} m and "
        f"the field's edges; {FRAME}",
        ",".join(["ball_x", "ball_y"] + [f"{r}_{c}" for r in ROLE_NAMES for c in "xy"]),
    ]
    for ball, t in zip(balls.tolist(), targets):
        lines.append(",".join([repr(ball[0]), repr(ball[1])] + [_number(v) for v in t.reshape(-1)]))
    return "\n".join(lines) + "\n"


_PYTHON = string.Template('''\
r"""FEASO defensive positioning of the Karachi Koalas team (koalas), exported by feaso_jax $version.

Strategy: $source.

``role_targets(balls)`` gives the eleven role targets, in the order of ``ROLE_NAMES``, for
balls at ``balls`` (..., 2) (x, y): an array (..., 11, 2), one ball or many at once;
``role_targets(balls, x)`` with nine distances ``x`` (in ``STRATEGY``'s order) instead of this
strategy's. Coordinates: $frame.

A vectorised copy of feaso_jax.teams.home.role_targets (docs/design.md, section 4) with this
strategy's nine distances; it needs only NumPy. An agent playing on the right mirrors: ball
(x, y) -> (-x, -y), targets back the same way.
"""

import numpy as np

HALF_LENGTH = $half_length
HALF_WIDTH = $half_width
OWN_GOAL = np.array([-HALF_LENGTH, 0.0])
ROLE_NAMES = $role_names

# KKBase's attacking support, m: the main attacker ahead of the ball, the forwards ahead and wide
MA_AHEAD, FORWARD_AHEAD, FORWARD_WIDE = $support

# the strategy: Table 1's nine distances, m
$constants
STRATEGY = {$strategy}


def _rotate(v, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def role_targets(balls, x=None):
    """Where each of the eleven roles stands for balls at ``balls`` (..., 2), m: (..., 11, 2)."""
    lm_x, rm_x, ld_x, rd_x, ld_dy, rd_dy, cd_ball, ls_ball, rs_ball = (
        list(STRATEGY.values()) if x is None else [float(v) for v in np.asarray(x).reshape(9)])
    ball = np.asarray(balls, dtype=np.float64)
    hl, hw = HALF_LENGTH, HALF_WIDTH
    bx, by = ball[..., 0], ball[..., 1]
    to_goal = OWN_GOAL - ball
    dist_goal = np.hypot(to_goal[..., 0], to_goal[..., 1])[..., None]
    u = to_goal / np.maximum(dist_goal, 1e-6)
    cd = ball + np.minimum(cd_ball, dist_goal) * u
    # facing from the ball toward the own goal (toward -x), the team's left (+y) is a clockwise turn
    ls = ball + ls_ball * _rotate(u, -np.pi / 4)
    rs = ball + rs_ball * _rotate(u, np.pi / 4)
    forward_x = np.clip(bx + FORWARD_AHEAD, -2.0, hl - 3.0)
    full = np.ones_like(bx)

    def at(px, py):
        return np.stack([px * full, py * full], axis=-1)

    targets = np.stack(
        [
            at(-hl + 0.5, np.clip(0.3 * by, -0.9, 0.9)),  # G
            at(np.clip(bx + MA_AHEAD, -3.0, hl - 2.0), np.clip(by, -6.0, 6.0)),  # MA
            at(forward_x, np.clip(FORWARD_WIDE + 0.3 * by, -hw, hw)),  # LF
            at(forward_x, np.clip(-FORWARD_WIDE + 0.3 * by, -hw, hw)),  # RF
            ls,  # LS
            rs,  # RS
            at(-hl + lm_x, np.clip(0.5 * by + 5.0, -hw, hw)),  # LM
            at(-hl + rm_x, np.clip(0.5 * by - 5.0, -hw, hw)),  # RM
            at(-hl + ld_x, cd[..., 1] + ld_dy),  # LD
            at(-hl + rd_x, cd[..., 1] - rd_dy),  # RD
            cd,  # CD
        ],
        axis=-2,
    )
    return np.clip(targets, [-hl, -hw], [hl, hw])
''')


def _koalas_values(strategy: Strategy, fmt: str) -> dict[str, str]:
    """The nine distances as written, for the formats that copy the FEASO team's geometry (a
    ``UserError`` for another team)."""
    if strategy.team is not HOME or tuple(strategy.team.space.names) != STRATEGY_NAMES:
        raise UserError(
            f"the {fmt} format needs the built-in home team (koalas), whose role_targets it "
            f"copies; this strategy is of team {strategy.team.name} (use --format paramfile, "
            "formation or librcsc)"
        )
    return dict(zip(STRATEGY_NAMES, (_number(v) for v in np.asarray(strategy.x).tolist())))


def python_module(strategy: Strategy, source: str | None = None) -> str:
    """The FEASO team's positioning as a self-contained Python module for an agent written in
    Python: the nine distances as constants and ``role_targets(balls, x=None) -> np.ndarray
    (..., 11, 2)``, a vectorised NumPy-only copy of ``teams.home.role_targets`` with the field's
    numbers written in (``x``, nine distances, replaces the exported ones), so it imports
    neither jax nor feaso_jax. Only for the ``koalas`` team, whose geometry it copies."""
    values = _koalas_values(strategy, "python")
    return _PYTHON.substitute(
        version=_version(),
        source=_source(strategy, source),
        frame=FRAME,
        half_length=repr(float(FIELD.half_length)),
        half_width=repr(float(FIELD.half_width)),
        role_names=repr(tuple(ROLE_NAMES)),
        support=repr(tuple(float(v) for v in SUPPORT)),
        constants="\n".join(f"{n.upper()} = {v}" for n, v in values.items()),
        strategy=", ".join(f"{n!r}: {n.upper()}" for n in values),
    )


def export(
    strategy: Strategy, fmt: str, step: float = 1.0, source: str | None = None, field: str = "3d"
) -> str:
    """The text of ``strategy`` in format ``fmt`` (one of ``FORMATS``); ``field`` ("3d" or "2d")
    for librcsc."""
    if fmt == "paramfile":
        return paramfile(strategy, source)
    if fmt == "formation":
        return formation_csv(strategy, step, source)
    if fmt == "librcsc":
        return export_librcsc.formation(
            strategy,
            lambda balls: formation_targets_on(strategy, balls),
            field,
            _source(strategy, source),
        )
    if fmt == "python":
        return python_module(strategy, source)
    if fmt == "c":
        return export_c.header(
            _koalas_values(strategy, "c"), _version(), _source(strategy, source), FRAME
        )
    raise UserError(f"unknown export format {fmt!r} (choose from {', '.join(FORMATS)})")
