"""A strategy as a librcsc formation file (``feaso export --format librcsc``): the
``DelaunayTriangulation`` CSV format that HELIOS' agents (helios-base, agent2d) load with
``rcsc::Formation::create`` and the formation editor fedit2 opens.

The file holds samples: a ball position and where each of the eleven players stands for it. At
run time the agent finds the Delaunay triangle of samples around the ball and interpolates the
players' positions linearly inside it. librcsc reads at most 128 samples, at least 0.5 apart,
rounded to 0.01 (``rcsc::FormationData``); this export writes a grid of 11 x 9 ball positions
over the whole field, corners included, so every ball lies inside the triangulation. Between
the samples the interpolation is not the policy itself: docs/export.md gives its error.

``field="3d"`` writes metres in the team's own frame (the SimSpark pitch, 30 x 20 m, +y the
team's left); ``field="2d"`` scales to rcssserver's 105 x 68 m pitch, whose y axis points the
other way (a team attacking +x has its left at -y), as a 2D agent reads it.
"""

from __future__ import annotations

import numpy as np

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.policy import ROLE_NAMES
from feaso_jax.teams.strategy import Strategy

ROLES = {
    "G": ("Goalie", "G"),
    "MA": ("CenterForward", "FW"),
    "LF": ("SideForward", "FW"),
    "RF": ("SideForward", "FW"),
    "LS": ("OffensiveHalf", "MF"),
    "RS": ("OffensiveHalf", "MF"),
    "LM": ("DefensiveHalf", "MF"),
    "RM": ("DefensiveHalf", "MF"),
    "LD": ("SideBack", "DF"),
    "RD": ("SideBack", "DF"),
    "CD": ("CenterBack", "DF"),
}
"""Each engine role (``ROLE_NAMES``, uniform numbers 1-11 in that order) as a HELIOS role name
(helios-base's role factory knows these) and a librcsc role type."""
GRID = (11, 9)
"""Ball positions along x and y: 99 samples, within librcsc's 128."""
FIELDS = {"3d": (1.0, 1.0), "2d": (52.5 / FIELD.half_length, -34.0 / FIELD.half_width)}
"""The scale of x and y of each target field: the team's own frame (SimSpark) or rcssserver's."""
MAX_SAMPLES, MIN_APART, PRECISION = 128, 0.5, 0.01
"""What librcsc accepts (``rcsc::FormationData``): samples, their least distance, the rounding."""


def ball_samples() -> np.ndarray:
    """The ball positions of the samples (99, 2), m in the team's frame: x slowest."""
    xs = np.linspace(-FIELD.half_length, FIELD.half_length, GRID[0])
    ys = np.linspace(-FIELD.half_width, FIELD.half_width, GRID[1])
    return np.array([(x, y) for x in xs for y in ys])


def symmetry_numbers() -> list[int]:
    """librcsc's SymmetryNumber per role: -1 for a left role, the left role's number for its
    right partner (LF/RF, ...), 0 for a centre role; it sets each role's side."""
    numbers = []
    for name in ROLE_NAMES:
        if name[0] == "R" and "L" + name[1:] in ROLE_NAMES:
            numbers.append(ROLE_NAMES.index("L" + name[1:]) + 1)
        else:
            numbers.append(-1 if name[0] == "L" and "R" + name[1:] in ROLE_NAMES else 0)
    return numbers


def _value(v: float) -> str:
    text = f"{round(float(v) / PRECISION) * PRECISION:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def formation(strategy: Strategy, targets_of, field: str = "3d", source: str = "") -> str:
    """The formation file of ``strategy``: ``targets_of(balls (n, 2))`` gives the team's targets
    (n, 11, 2) in its frame (``export.formation_targets_on``), sampled on ``ball_samples()`` and
    scaled to ``field``."""
    sx, sy = FIELDS[field]
    balls = ball_samples()
    targets = np.asarray(targets_of(balls), np.float64)
    scale = np.array([sx, sy])
    lines = [
        f"# feaso_jax formation of team {strategy.team.name} (strategy: {source or 'unnamed'}), "
        f"{len(balls)} samples, {field.upper()} field, "
        f"{'rcssserver' if field == '2d' else 'the team'}'s frame",
        "Method,DelaunayTriangulation",
        "RoleNumber," + ",".join(str(i) for i in range(1, 12)),
        "RoleName," + ",".join(ROLES[r][0] for r in ROLE_NAMES),
        "RoleType," + ",".join(ROLES[r][1] for r in ROLE_NAMES),
        "SymmetryNumber," + ",".join(map(str, symmetry_numbers())),
        "Marker," + ",".join("0" * 11),
        "SetplayMarker," + ",".join("0" * 11),
        "SampleData",
        f"Size,{len(balls)}",
        "idx,ballX,ballY," + ",".join(f"{i}X,{i}Y" for i in range(1, 12)),
    ]
    for i, (ball, players) in enumerate(zip(balls * scale, targets * scale)):
        lines.append(",".join([str(i), *map(_value, ball), *map(_value, players.reshape(-1))]))
    return "\n".join(lines) + "\n"
