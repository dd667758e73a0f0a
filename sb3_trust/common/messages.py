"""Wording shared by the one-line errors of the library and its command line."""

from __future__ import annotations

# longest message taken over from another library's exception into a one-line error
MAX_LINE = 200


def first_line(error: BaseException, limit: int = MAX_LINE) -> str:
    """An exception's message, cut to its first line and to ``limit`` characters (the type's name when it has
    no message)."""
    lines = str(error).strip().splitlines()
    line = lines[0] if lines else type(error).__name__
    return line if len(line) <= limit else line[: limit - 3] + "..."


__all__ = ["MAX_LINE", "first_line"]
