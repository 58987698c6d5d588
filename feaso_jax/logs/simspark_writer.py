"""A built-in match written as a SimSpark monitor log (docs/formats.md §1), which
``feaso score`` reads back and RoboViz can replay.

Line 1 is a full state: the environment (pitch, rules, the ``play_modes`` list, teams, time,
score, play mode), ``(RSG 0 1)`` and the scene: a light, the field mesh, the ball (a transform
over ``models/soccerball.obj``) and 22 agents (a root transform whose first child, the torso,
holds a ``models/naobody0.obj`` mesh with materials ``matNum<N>`` and ``matLeft``/``matRight``).
Each following line is a delta ``(RDS 0 1)`` of the same shape that moves the ball and every
torso, with the time, play mode and score; one line per recorded decision step.
"""

from __future__ import annotations

import gzip
import math
import re
from pathlib import Path

import numpy as np

from feaso_jax.engine import playmodes as pm
from feaso_jax.engine.field import FIELD
from feaso_jax.engine.model import N_PER_TEAM
from feaso_jax.files import atomic_output

TORSO_Z = 0.35  # m, a standing NAO's torso
FALLEN_Z = 0.1


def _num(v: float) -> str:
    return f"{v:.6g}"


def _slt(x, y, z, yaw=0.0) -> str:
    """SLT: a column-major 4x4 transform, yaw about z then the translation."""
    c, s = math.cos(yaw), math.sin(yaw)
    return (
        "(SLT " + " ".join(_num(v) for v in (c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, x, y, z, 1)) + ")"
    )


def _environment(frame, teams, full: bool) -> str:
    mode, goals = int(frame["mode"]), frame["goals"]
    state = (
        f"(time {_num(float(frame['time']))})(play_mode {mode})(score_left {int(goals[0])})"
        f"(score_right {int(goals[1])})"
    )
    if not full:
        return "(" + state + ")"
    env = (
        f"(FieldLength {FIELD.length:g})(FieldWidth {FIELD.width:g})(FieldHeight 40)"
        f"(GoalWidth {FIELD.goal_width:g})(GoalDepth {FIELD.goal_depth:g})(GoalHeight 0.8)"
        "(BorderSize 0)(FreeKickDistance 2)(WaitBeforeKickOff 30)"
        "(AgentRadius 0.4)(BallRadius 0.042)(BallMass 0.026)"
        "(RuleGoalPauseTime 3)(RuleKickInPauseTime 1)(RuleHalfTime 300)"
        f"(play_modes {' '.join(pm.PLAY_MODE_NAMES)})"
        f"(team_left {team_atom(teams[0])})(team_right {team_atom(teams[1])})(half 1)"
    )
    return "(" + env + state + ")"


def team_atom(name: str) -> str:
    """``name`` as one s-expression atom: every character but letters, digits and ``_.:/+-``
    becomes ``_`` (a space, a parenthesis or a quote would break the log's syntax), at most 64."""
    return re.sub(r"[^A-Za-z0-9_.:/+-]", "_", str(name))[:64] or "_"


def _agent_pose(frame, i):
    x, y = frame["pos"][i]
    z = FALLEN_Z if frame["fallen"][i] else TORSO_Z
    # the body's +y looks ahead
    return _slt(float(x), float(y), z, float(frame["heading"][i]) - math.pi / 2)


def _full_scene(frame) -> str:
    nodes = [
        "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 -10 10 10 1)(nd Light (setDiffuse 1 1 1 1) "
        "(setAmbient 0.8 0.8 0.8 1) (setSpecular 0.1 0.1 0.1 1)))",
        "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)(nd StaticMesh (setVisible 1) "
        "(load models/naosoccerfield.obj) (sSc 2.5 1 2.5)(resetMaterials None_rcs-naofield.png)))",
        "(nd TRF "
        + _slt(*map(float, frame["ball"]))
        + "(nd StaticMesh (setVisible 1) (load models/soccerball.obj) (sSc 0.042 0.042 0.042)"
        "(resetMaterials soccerball_rcs-soccerball.png)))",
    ]
    for i in range(len(frame["pos"])):
        side, num = ("matLeft", i + 1) if i < N_PER_TEAM else ("matRight", i - N_PER_TEAM + 1)
        nodes.append(
            "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)(nd TRF "
            + _agent_pose(frame, i)
            + "(nd StaticMesh (setVisible 1) (load models/naobody0.obj) (sSc 0.1 0.1 0.1)"
            f"(resetMaterials matNum{num} {side} matType0 naowhite))))"
        )
    return "(" + "".join(nodes) + ")"


def _delta_scene(frame) -> str:
    nodes = ["(nd)", "(nd)", "(nd " + _slt(*map(float, frame["ball"])) + "(nd StaticMesh))"]
    nodes += [
        "(nd (nd " + _agent_pose(frame, i) + "(nd StaticMesh)))" for i in range(len(frame["pos"]))
    ]
    return "(" + "".join(nodes) + ")"


def write(path, frames, teams=("feaso_home", "opponent")) -> Path:
    """Write one match's recorded ``frames`` (a ``rollout.Frame`` with a leading time axis, on
    the host) as a monitor log, whole or not at all (``files.atomic_output``); ``.gz`` paths are
    gzip-compressed. Returns the path."""
    path = Path(path)
    fields = {
        k: np.asarray(getattr(frames, k))
        for k in ("time", "ball", "pos", "heading", "fallen", "mode", "goals")
    }
    n = len(fields["time"])
    opener = gzip.open if path.suffix == ".gz" else open
    with atomic_output(path) as tmp, opener(tmp, "wt", encoding="utf-8") as f:
        for t in range(n):
            frame = {k: v[t] for k, v in fields.items()}
            if t == 0:
                f.write(_environment(frame, teams, True) + "(RSG 0 1)" + _full_scene(frame) + "\n")
            else:
                f.write(
                    _environment(frame, teams, False) + "(RDS 0 1)" + _delta_scene(frame) + "\n"
                )
    return path
