"""rcssserver3d (SimSpark) monitor logs: one message per line,
``(<game state>)(RSG|RDS 0 1)(<scene>)`` (docs/formats.md §1).

The reader keeps the game state (every predicate optional, the last value kept; the play mode
is an index into the log's own ``play_modes`` list) and, of the scene graph, only what it needs:
after each full scene (``RSG``) it finds the ball (the transform over ``models/soccerball.obj``)
and each agent (a top-level subtree with a ``models/naobody*.obj`` mesh whose materials name
``matLeft``/``matRight`` and ``matNum<N>``; the torso is the agent's first child transform),
and applies each delta (``RDS``) to those transforms by child position. One line is held in
memory at a time, so memory stays flat on long logs; ``.gz`` logs are read the same way.
"""

from __future__ import annotations

import re

import numpy as np

from feaso_jax.engine import playmodes as pm
from feaso_jax.logs.frames import LogFrame, LogInfo, lines, positions
from feaso_jax.logs.sexp import LogFormatError, integer, number, parse

STOPPED = {"BeforeKickOff", "GameOver", "Goal_Left", "Goal_Right"}
_NUM = re.compile(r"matNum(\d+)$")


def _children(node):
    return [x for x in node[1:] if isinstance(x, list) and x and x[0] == "nd"]


def _slt(node):
    return next((x for x in node[1:] if isinstance(x, list) and x and x[0] == "SLT"), None)


def _matrix(slt, path, line):
    if len(slt) != 17:
        raise LogFormatError(path, line, f"SLT needs 16 numbers, got {len(slt) - 1}")
    # column-major
    return np.array([number(v, path, line, "a matrix element") for v in slt[1:]]).reshape(4, 4).T


def _meshes(node):
    """Every StaticMesh in ``node``'s subtree as (mesh file, materials)."""
    if node and node[0] == "nd" and len(node) > 1 and node[1] == "StaticMesh":
        load = next((x for x in node[2:] if isinstance(x, list) and x and x[0] == "load"), None)
        mats = next(
            (x[1:] for x in node[2:] if isinstance(x, list) and x and x[0] == "resetMaterials"), []
        )
        yield (load[1] if load and len(load) > 1 else "", mats)
    for child in _children(node):
        yield from _meshes(child)


class _Scene:
    """The ball's and the agents' transforms of the current full scene."""

    def __init__(self, nodes, path, line):
        self.size = len(nodes)
        self.ball = None  # (top-level index, matrix)
        # top-level index -> [side, unum, torso child index, root matrix, torso matrix]
        self.agents = {}
        for i, node in enumerate(nodes):
            if not (isinstance(node, list) and node and node[0] == "nd"):
                raise LogFormatError(path, line, "scene node is not an (nd ...) expression")
            meshes = list(_meshes(node))
            if self.ball is None and any(m.endswith("soccerball.obj") for m, _ in meshes):
                slt = _slt(node)
                if slt is not None:
                    self.ball = [i, _matrix(slt, path, line)]
                continue
            body = next((mats for m, mats in meshes if re.search(r"naobody\d*\.obj$", m)), None)
            if body is None:
                continue
            side = "left" if "matLeft" in body else "right" if "matRight" in body else None
            unum = next((int(g.group(1)) for g in map(_NUM.match, body) if g), None)
            kids = _children(node)
            torso = next((k for k, c in enumerate(kids) if _slt(c) is not None), None)
            if side is None or unum is None or torso is None or _slt(node) is None:
                continue  # an agent before its init (materials "matNum matTeam")
            self.agents[i] = [
                side,
                unum,
                torso,
                _matrix(_slt(node), path, line),
                _matrix(_slt(kids[torso]), path, line),
            ]

    def update(self, nodes, path, line):
        if len(nodes) != self.size:
            raise LogFormatError(
                path, line, f"delta has {len(nodes)} scene nodes, the scene {self.size}"
            )
        if self.ball is not None:
            slt = _slt(nodes[self.ball[0]])
            if slt is not None:
                self.ball[1] = _matrix(slt, path, line)
        for i, agent in self.agents.items():
            slt = _slt(nodes[i])
            if slt is not None:
                agent[3] = _matrix(slt, path, line)
            kids = _children(nodes[i])
            if agent[2] < len(kids):
                slt = _slt(kids[agent[2]])
                if slt is not None:
                    agent[4] = _matrix(slt, path, line)

    def ball_xy(self):
        return (np.nan, np.nan) if self.ball is None else tuple(self.ball[1][:2, 3])

    def players(self, side):
        return {
            unum: tuple((root @ torso)[:2, 3])
            for s, unum, _, root, torso in self.agents.values()
            if s == side
        }


def read(path, info: LogInfo | None = None, rows=None):
    """Yield a ``LogFrame`` per message of the monitor log at ``path`` (or of its ``rows``, the
    (line number, text) lines that ``path`` names), filling ``info``."""
    info = info if info is not None else LogInfo("simspark")
    modes, mode, time, score = list(pm.PLAY_MODE_NAMES), 0, 0.0, [0, 0]
    scene = None
    for n, text in lines(path) if rows is None else rows:
        text = text.strip()
        if not text:
            continue
        # RoboViz draw-command blocks (one per draw packet) before the message
        while text.startswith("["):
            end = text.find("]")
            if end < 0:
                raise LogFormatError(path, n, "unterminated '[' draw-command block")
            text = text[end + 1 :].lstrip()
        exprs = parse(text, path, n)
        if (
            len(exprs) != 3
            or not isinstance(exprs[0], list)
            or not isinstance(exprs[1], list)
            or exprs[1][:1] not in (["RSG"], ["RDS"])
        ):
            raise LogFormatError(
                path,
                n,
                "expected (<game state>)(RSG|RDS 0 1)(<scene>): not a SimSpark monitor log line",
            )
        for pred in exprs[0]:
            if not isinstance(pred, list) or not pred:
                continue
            key, vals = pred[0], pred[1:]
            if key == "play_modes":
                modes = list(vals)
            elif key == "time" and vals:
                time = number(vals[0], path, n, "a time")
            elif key == "play_mode" and vals:
                mode = integer(vals[0], path, n, "a play mode index")
            elif key in ("score_left", "score_right") and vals:
                score[key == "score_right"] = integer(vals[0], path, n, "a score")
            elif key in ("team_left", "team_right") and vals:
                info.teams[key == "team_right"] = vals[0]
            elif key == "FieldLength" and vals:
                info.field_length = number(vals[0], path, n)
            elif key == "FieldWidth" and vals:
                info.field_width = number(vals[0], path, n)
        if exprs[1][0] == "RSG":
            scene = _Scene(exprs[2], path, n)
        elif scene is None:
            raise LogFormatError(path, n, "a delta (RDS) before any full scene (RSG)")
        else:
            scene.update(exprs[2], path, n)
        if not 0 <= mode < len(modes):
            raise LogFormatError(
                path, n, f"play mode {mode} is not in the log's {len(modes)} play modes"
            )
        left, right = scene.players("left"), scene.players("right")
        frame = LogFrame(
            n,
            time,
            modes[mode],
            modes[mode] in STOPPED,
            tuple(score),
            scene.ball_xy(),
            positions(left),
            positions(right),
        )
        info.saw(frame, left, right)
        yield frame
