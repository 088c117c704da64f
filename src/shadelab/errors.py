"""The one error type for bad user input, shared by the scene and the geometry, and how
a user's value is shown in its message: on one line, and short."""
from __future__ import annotations

__all__ = ["SceneError", "quote", "one_line", "QUOTE_LIMIT"]

QUOTE_LIMIT = 80  # characters of a value an error line shows; a 1M-element list is not echoed whole


class SceneError(ValueError):
    """An invalid value. The message names the key, the value and what is allowed."""


def one_line(text: str) -> str:
    """``text`` with every character that could break the line (newlines, other control
    characters, Unicode line and paragraph separators) written as an escape."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def quote(text: str, limit: int = QUOTE_LIMIT, marks: str = '"') -> str:
    """``text`` in quotes, escaped to one line, cut to about ``limit`` characters with the
    length said where it was cut."""
    shown = one_line(str(text))
    if len(shown) > limit:
        shown = f"{shown[:limit - 1]}…({len(text):,} characters)"
    return f"{marks}{shown}{marks}"
