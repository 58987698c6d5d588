"""The FEASO team's positioning as a C header (``feaso export --format c``), for the C and C++
agents most RoboCup 3D teams run: ``feaso_role_targets(ball_x, ball_y, targets)`` fills the
eleven role targets, a line-by-line port of ``teams.home.role_targets`` (paper Fig. 3,
docs/design.md §4) with the strategy's nine distances as constants. Header-only, C99 and C++, no
dependency but ``<math.h>``; ``tests/test_export.py`` compiles it and checks it against the JAX
policy. Only for the ``koalas`` team, whose geometry it copies.
"""

from __future__ import annotations

import string

from feaso_jax.engine.field import FIELD
from feaso_jax.engine.policy import ROLE_NAMES
from feaso_jax.teams.home import SUPPORT

_HEADER = string.Template("""\
/* FEASO defensive positioning of the Karachi Koalas team (koalas), exported by feaso_jax $version.
 * Strategy: $source.
 *
 * feaso_role_targets(ball_x, ball_y, targets) writes where each of the eleven roles stands for a
 * ball at (ball_x, ball_y): targets[i][0], targets[i][1] for role i of FEASO_ROLE_NAMES.
 * Coordinates: $frame.
 * An agent playing on the right mirrors: ball (x, y) -> (-x, -y), targets back the same way.
 */
#ifndef FEASO_KOALAS_H
#define FEASO_KOALAS_H

#include <math.h>

#define FEASO_HALF_LENGTH $half_length
#define FEASO_HALF_WIDTH $half_width
#define FEASO_ROLES 11

static const char *const FEASO_ROLE_NAMES[FEASO_ROLES] = {$role_names};

/* the strategy: Table 1's nine distances, m */
$constants

static inline double feaso_clip(double v, double lo, double hi) { \
return v < lo ? lo : (v > hi ? hi : v); }

static inline void feaso_role_targets(double ball_x, double ball_y, double targets[FEASO_ROLES][2])
{
    const double hl = FEASO_HALF_LENGTH, hw = FEASO_HALF_WIDTH;
    const double gx = -hl - ball_x, gy = -ball_y;               /* from the ball to the own goal */
    const double dist_goal = sqrt(gx * gx + gy * gy);
    const double ux = gx / (dist_goal > 1e-6 ? dist_goal : 1e-6), \
uy = gy / (dist_goal > 1e-6 ? dist_goal : 1e-6);
    const double cd_dist = FEASO_CD_BALL < dist_goal ? FEASO_CD_BALL : dist_goal;
    const double cdx = ball_x + cd_dist * ux, cdy = ball_y + cd_dist * uy;
    const double c = 0.70710678118654752440, s = 0.70710678118654752440; \
/* cos, sin of 45 degrees */
    /* facing from the ball toward the own goal, the team's left is a clockwise turn of u */
    const double lsx = ball_x + FEASO_LS_BALL * (c * ux + s * uy), \
lsy = ball_y + FEASO_LS_BALL * (-s * ux + c * uy);
    const double rsx = ball_x + FEASO_RS_BALL * (c * ux - s * uy), \
rsy = ball_y + FEASO_RS_BALL * (s * ux + c * uy);
    const double forward_x = feaso_clip(ball_x + $forward_ahead, -2.0, hl - 3.0);
    const double raw[FEASO_ROLES][2] = {
        {-hl + 0.5, feaso_clip(0.3 * ball_y, -0.9, 0.9)},                            /* G */
        {feaso_clip(ball_x + $ma_ahead, -3.0, hl - 2.0), feaso_clip(ball_y, -6.0, 6.0)}, /* MA */
        {forward_x, feaso_clip($forward_wide + 0.3 * ball_y, -hw, hw)},                 /* LF */
        {forward_x, feaso_clip(-$forward_wide + 0.3 * ball_y, -hw, hw)},                /* RF */
        {lsx, lsy},                                                                    /* LS */
        {rsx, rsy},                                                                    /* RS */
        {-hl + FEASO_LM_X, feaso_clip(0.5 * ball_y + 5.0, -hw, hw)},                   /* LM */
        {-hl + FEASO_RM_X, feaso_clip(0.5 * ball_y - 5.0, -hw, hw)},                   /* RM */
        {-hl + FEASO_LD_X, cdy + FEASO_LD_DY},                                         /* LD */
        {-hl + FEASO_RD_X, cdy - FEASO_RD_DY},                                         /* RD */
        {cdx, cdy},                                                                    /* CD */
    };
    for (int i = 0; i < FEASO_ROLES; ++i) {
        targets[i][0] = feaso_clip(raw[i][0], -hl, hl);
        targets[i][1] = feaso_clip(raw[i][1], -hw, hw);
    }
}

#endif /* FEASO_KOALAS_H */
""")


def header(values: dict[str, str], version: str, source: str, frame: str) -> str:
    """The header text for the nine distances ``values`` (name -> the number as written)."""
    ma_ahead, forward_ahead, forward_wide = (repr(float(v)) for v in SUPPORT)
    return _HEADER.substitute(
        version=version,
        source=source.replace("*/", "* /"),
        frame=frame,
        half_length=repr(float(FIELD.half_length)),
        half_width=repr(float(FIELD.half_width)),
        role_names=", ".join(f'"{r}"' for r in ROLE_NAMES),
        constants="\n".join(
            f"static const double FEASO_{n.upper()} = {v};" for n, v in values.items()
        ),
        ma_ahead=ma_ahead,
        forward_ahead=forward_ahead,
        forward_wide=forward_wide,
    )
