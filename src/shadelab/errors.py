"""The one error type for bad user input, shared by the scene and the geometry, and how
a user's value is shown in its message: on one line, and short."""
from __future__ import annotations

import re

__all__ = ["SceneError", "quote", "one_line", "shorten", "error_line", "QUOTE_LIMIT", "LINE_LIMIT"]

QUOTE_LIMIT = 80  # characters of a value an error line shows; a 1M-element list is not echoed whole
LINE_LIMIT = 200  # characters of a whole error line, whatever it quotes (several values, a long path)
CHOICES_LINE_LIMIT = 320  # a line ending in the list of a key's choices: the list is what is allowed
COMMAND_LINE_LIMIT = 480  # a line ending in the apt-get command that installs what is missing


class SceneError(ValueError):
    """An invalid value. The message names the key, the value and what is allowed."""


def one_line(text: str) -> str:
    """``text`` with every character that could break the line (newlines, other control
    characters, Unicode line and paragraph separators) written as an escape."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def shorten(shown: str, limit: int, length: int | None = None) -> str:
    """``shown`` cut in the middle to about ``limit`` characters, saying how long it was
    (``length``: the original's length, where ``shown`` is its escaped form): both ends of
    a value tell more than its start alone (a path's file name, a list's last element)."""
    if len(shown) <= limit:
        return shown
    said = f"…({length if length is not None else len(shown):,} characters)…"
    keep = max(2, limit - len(said))
    head = (keep + 1) // 2
    return shown[:head] + said + shown[len(shown) - (keep - head):]


def quote(text: str, limit: int = QUOTE_LIMIT, marks: str = '"') -> str:
    """``text`` in quotes, escaped to one line, cut in the middle to about ``limit``
    characters with the length said where it was cut."""
    text = str(text)
    return f"{marks}{shorten(one_line(text), limit, len(text))}{marks}"


def error_line(prefix: str, message: str) -> str:
    """``prefix`` + the message on one line and under about LINE_LIMIT characters: the
    last guard, for a message that quotes several long values or a long path. The quoted
    values are cut further first (the longest first), so that the words around them, which
    say what is wrong, stay whole; only then is the line itself cut in the middle."""
    line = prefix + one_line(message)
    quoted = sorted(re.finditer(r'"[^"]{40,}"', line), key=lambda m: -len(m.group(0)))
    for m in quoted:
        excess = len(line) - LINE_LIMIT
        if excess <= 0:
            break
        inner = m.group(0)[1:-1]
        said = re.search(r"…\(([\d,]+) characters\)…", inner)  # cut once already: keep its length
        length = int(said.group(1).replace(",", "")) if said else None
        cut = shorten(inner, max(30, len(inner) - excess - 2), length)
        line = line.replace(m.group(0), f'"{cut}"', 1)
    # What is allowed is never cut: a list of choices at the end (fifteen body kinds) may
    # take the line to CHOICES_LINE_LIMIT.
    if len(line) <= CHOICES_LINE_LIMIT and re.search(r'one of (?:"[^"\n]*"(?:, )?)+$', line):
        return line
    # Nor the command that fixes it: a closing apt-get line (the viewer's missing Qt
    # libraries, up to seven packages) is the point of the line.
    if len(line) <= COMMAND_LINE_LIMIT and re.search(r"apt-get install [\w.+-]+(?: [\w.+-]+)*$", line):
        return line
    return shorten(line, LINE_LIMIT)
