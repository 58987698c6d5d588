"""S-expressions of SimSpark monitor logs and rcssserver ``.rcg`` lines: one line -> nested lists.

Atoms stay strings; a double-quoted atom (an rcg ``msg`` text) keeps its quotes and may hold
parentheses. A malformed line is a ``LogFormatError`` naming the file and the line.
"""

from __future__ import annotations

import math
import re

from feaso_jax.errors import UserError

_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|\(|\)|[^\s()"]+|"')


class LogFormatError(UserError):
    """A file that is not a readable match log; the message is one line: file, line, what."""

    def __init__(self, path, line: int | None, what: str):
        self.path, self.line = str(path), line
        super().__init__(f"{path}: line {line}: {what}" if line is not None else f"{path}: {what}")


def parse(text: str, path="<log>", line: int | None = None) -> list:
    """The top-level expressions of ``text`` as nested lists of string atoms."""
    stack: list[list] = [[]]
    for tok in _TOKEN.findall(text):
        if tok == "(":
            stack.append([])
        elif tok == ")":
            if len(stack) == 1:
                raise LogFormatError(path, line, "unbalanced ')'")
            done = stack.pop()
            stack[-1].append(done)
        elif tok == '"':
            raise LogFormatError(path, line, "unterminated string")
        else:
            stack[-1].append(tok)
    if len(stack) != 1:
        raise LogFormatError(path, line, f"{len(stack) - 1} unclosed '(' (truncated line?)")
    return stack[0]


def integer(atom, path="<log>", line: int | None = None, what="an integer") -> int:
    """``atom`` as an int (a score, a play mode, a uniform number): nan, inf or a fraction is a
    ``LogFormatError``."""
    v = number(atom, path, line, what)
    if not math.isfinite(v) or v != int(v) or abs(v) > 2**31:
        raise LogFormatError(path, line, f"expected {what}, got {atom!r}")
    return int(v)


def number(atom, path="<log>", line: int | None = None, what="a number") -> float:
    """``atom`` as a float; SimSpark's ``-nan``/``nan`` (a known server bug) become nan."""
    try:
        return float(atom)
    except (TypeError, ValueError):
        raise LogFormatError(path, line, f"expected {what}, got {atom!r}") from None
