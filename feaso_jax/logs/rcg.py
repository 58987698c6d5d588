"""rcssserver 2D game logs (``.rcg``, text, version 5 and later; docs/formats.md §5).

Line by line: ``ULG<v>``, then ``(server_param ...)``, ``(player_param ...)``, ``(player_type
...)``, and during the game ``(playmode <cycle> <name>)``, ``(team <cycle> <l> <r> <sl> <sr>
...)``, ``(show <cycle> ((b) x y vx vy) ((<side> <unum>) <type> <state> x y ...) ...)`` and
``(msg ...)``. A player with state 0 is not connected and is left out. Several ``show`` lines
may share a cycle (the clock stops in a goal pause). Memory stays flat: one line at a time.
"""

from __future__ import annotations

from feaso_jax.logs.frames import LogFrame, LogInfo, lines, positions
from feaso_jax.logs.sexp import LogFormatError, integer, number, parse

STOPPED = {
    "",
    "before_kick_off",
    "time_over",
    "goal_l",
    "goal_r",
    "first_half_over",
    "pause",
    "human_judge",
}
"""2D play modes in which the ball is dead (statistics are not counted)."""

FIELD_LENGTH, FIELD_WIDTH = 105.0, 68.0  # the 2D pitch (goal lines at x = +-52.5)


def read(path, info: LogInfo | None = None, rows=None):
    """Yield a ``LogFrame`` per ``show`` line of the game log at ``path`` (or of its ``rows``, the
    (line number, text) lines that ``path`` names), filling ``info``."""
    info = info if info is not None else LogInfo("rcg")
    info.field_length, info.field_width = FIELD_LENGTH, FIELD_WIDTH
    step_s, mode, score = 0.1, "", (0, 0)
    stream = lines(path) if rows is None else iter(rows)
    first = next(stream, (1, ""))[1].strip()
    if not first.startswith("ULG"):
        raise LogFormatError(path, 1, f"expected an rcg header ULG<version>, got {first[:40]!r}")
    try:
        version = int(first[3:])
    except ValueError:
        raise LogFormatError(path, 1, f"bad rcg header {first[:40]!r}") from None
    if version < 5:
        raise LogFormatError(path, 1, f"rcg version {version} is not supported (5 or later)")
    for n, text in stream:
        text = text.strip()
        if not text:
            continue
        exprs = parse(text, path, n)
        if (
            len(exprs) != 1
            or not isinstance(exprs[0], list)
            or not exprs[0]
            or not isinstance(exprs[0][0], str)
        ):
            raise LogFormatError(path, n, "expected one (<keyword> ...) expression")
        head, *rest = exprs[0]
        if head == "server_param":
            for p in rest:
                if isinstance(p, list) and len(p) == 2 and p[0] == "simulator_step":
                    step_s = number(p[1], path, n, "simulator_step") / 1000.0
        elif head == "playmode":
            if len(rest) != 2:
                raise LogFormatError(path, n, "expected (playmode <cycle> <name>)")
            mode = rest[1]
        elif head == "team":
            if len(rest) < 5:
                raise LogFormatError(
                    path, n, "expected (team <cycle> <left> <right> <score> <score>)"
                )
            info.teams = [None if t == "null" else t for t in rest[1:3]]
            score = (integer(rest[3], path, n, "a score"), integer(rest[4], path, n, "a score"))
        elif head == "show":
            yield _show(rest, path, n, step_s, mode, score, info)


def _show(rest, path, n, step_s, mode, score, info) -> LogFrame:
    if len(rest) < 2 or not isinstance(rest[1], list) or rest[1][:1] != [["b"]] or len(rest[1]) < 3:
        raise LogFormatError(path, n, "expected (show <cycle> ((b) x y vx vy) ...)")
    cycle = number(rest[0], path, n, "a cycle")
    ball = (
        number(rest[1][1], path, n, "the ball's x"),
        number(rest[1][2], path, n, "the ball's y"),
    )
    teams = {"l": {}, "r": {}}
    for p in rest[2:]:
        if not (
            isinstance(p, list)
            and len(p) >= 5
            and isinstance(p[0], list)
            and len(p[0]) == 2
            and p[0][0] in teams
        ):
            raise LogFormatError(
                path, n, "expected ((<l|r> <unum>) <type> <state> <x> <y> ...) for a player"
            )
        try:
            state = int(p[2], 16) if p[2].lower().startswith("0x") else int(p[2])
        except (ValueError, AttributeError):
            raise LogFormatError(path, n, f"bad player state {p[2]!r}") from None
        if state:
            unum = integer(p[0][1], path, n, "a uniform number")
            teams[p[0][0]][unum] = (
                number(p[3], path, n, "a player's x"),
                number(p[4], path, n, "a player's y"),
            )
    frame = LogFrame(
        n,
        cycle * step_s,
        mode,
        mode in STOPPED,
        score,
        ball,
        positions(teams["l"]),
        positions(teams["r"]),
    )
    info.saw(frame, teams["l"], teams["r"])
    return frame
