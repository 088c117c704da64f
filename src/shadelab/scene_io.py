"""Reading scene text a user gives: scene files and ``--set`` values.

Whatever the bytes are, the result is the parsed tables or one SceneError that names
the file (or the key) and where the problem is: a FIFO, a device or a folder is refused
without being read (nothing blocks), files over MAX_SCENE_BYTES are refused, bytes that
are not UTF-8 are placed by line and column, and every parser failure (syntax, nesting
that exhausts the recursion limit, integers past Python's digit limit) is caught.
A UTF-8 byte-order mark, which some editors write, is accepted.
"""
from __future__ import annotations

import os
import re
import stat
import sys
import tomllib
from typing import Any

from .errors import SceneError, one_line, quote

__all__ = ["read_scene_file", "parse_assignment", "parse_toml", "MAX_SCENE_BYTES", "MAX_SET_CHARACTERS"]

MAX_SCENE_BYTES = 1 << 20  # a scene is a few hundred bytes; a megabyte is a mistake, not a scene
# The longest --set value: the longest single argument Linux passes to a program
# (MAX_ARG_STRLEN, 128 KiB), some twenty times the longest a key can take (64 planes of
# four 25-digit numbers). Longer text is refused before it is parsed: tomllib is pure
# Python, and a million-element list took over 3 CPU-s to parse only to be refused.
MAX_SET_CHARACTERS = 1 << 17

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def _where(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    return f"line {line}, column {index - (text.rfind(chr(10), 0, index) + 1) + 1}"


def _deepest(text: str) -> int:
    """Index where bracket nesting is deepest (strings are not skipped: this only places
    a nesting error, after the parser has found one)."""
    depth = best = where = 0
    for i, c in enumerate(text):
        if c in "[{":
            depth += 1
            if depth > best:
                best, where = depth, i
        elif c in "]}":
            depth -= 1
    return where


class _NotToml(SceneError):
    """A syntax error (a --set value that is not TOML is then taken as a bare word)."""


def parse_toml(text: str, placed: bool = True) -> dict[str, Any]:
    """tomllib.loads, with every failure as SceneError(where and why), without the file name."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _NotToml(f"not valid TOML ({one_line(str(e))})") from None
    except RecursionError:
        at = f" (at {_where(text, _deepest(text))})" if placed else ""
        raise SceneError(f"arrays or tables nested too deeply{at}") from None
    except ValueError:  # int() refuses more than sys.get_int_max_str_digits() digits
        limit = sys.get_int_max_str_digits()
        m = re.search(r"[0-9_]{%d,}" % (limit + 1), text)
        at = f" (at {_where(text, m.start())})" if m and placed else ""
        raise SceneError(f"an integer of more than {limit} digits{at}") from None
    except MemoryError:
        raise SceneError("too large to parse") from None


def read_scene_file(path: str | os.PathLike) -> dict[str, Any]:
    """The tables of the TOML scene file at ``path``, or SceneError naming it."""
    shown = quote(os.fsdecode(path))
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat below refuses it.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SceneError(f"scene file {shown}: no such file") from None
    except OSError as e:
        raise SceneError(f"scene file {shown}: cannot be opened ({e.strerror or e.__class__.__name__})") from None
    except ValueError:  # a NUL byte in the name
        raise SceneError(f"scene file {shown}: not a valid file name") from None
    try:
        mode = os.fstat(fd).st_mode
        for test, kind in _KINDS:
            if test(mode):
                raise SceneError(f"scene file {shown}: is {kind}; a scene must be a regular file")
        chunks, size = [], 0
        while size <= MAX_SCENE_BYTES:
            chunk = os.read(fd, MAX_SCENE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as e:
        raise SceneError(f"scene file {shown}: cannot be read ({e.strerror or e.__class__.__name__})") from None
    finally:
        os.close(fd)
    if size > MAX_SCENE_BYTES:
        raise SceneError(f"scene file {shown}: is larger than {MAX_SCENE_BYTES:,} bytes (1 MiB), "
                         "the most a scene file may be")
    data = b"".join(chunks)
    try:
        text = data.decode("utf-8-sig")  # a leading byte-order mark is dropped
    except UnicodeDecodeError as e:
        prefix = data[:e.start].decode("utf-8-sig", errors="replace")
        raise SceneError(f"scene file {shown}: not UTF-8 text (byte 0x{data[e.start]:02x} at "
                         f"{_where(prefix, len(prefix))})") from None
    try:
        return parse_toml(text)
    except SceneError as e:
        raise SceneError(f"scene file {shown}: {e}") from None


def _flat_list_length(raw: str) -> str:
    """"a list of N elements, " when ``raw`` is one flat array (no string, table, comment or
    inner array that could hold a comma), counted by its commas without parsing it; else "".
    """
    inner = raw[1:-1]
    if not (raw.startswith("[") and raw.endswith("]")) or any(c in inner for c in "[]{}\"'#\n\r"):
        return ""
    body = inner.strip()
    count = body.count(",") + 1 - body.endswith(",") if body else 0
    return f"a list of {count:,} elements, "


def parse_assignment(text: str) -> tuple[str, Any]:
    """``section.key=value`` with one TOML value; a bare word is taken as a string."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or "." not in name:
        raise SceneError(f"--set {quote(text)}: expected section.key=value")
    raw = raw.strip()
    shown = f"--set {quote(name, marks='')}={quote(raw)}"
    if len(raw) > MAX_SET_CHARACTERS:
        raise SceneError(f"{shown}: {_flat_list_length(raw)}longer than the {MAX_SET_CHARACTERS:,} characters "
                         "a --set value may have")
    try:
        parsed = parse_toml(f"v = {raw}", placed=False)  # a place in "v = ..." would mislead
    except _NotToml:
        if "\n" in raw or "\r" in raw:
            raise SceneError(f"{shown}: not one TOML value") from None
        return name, raw
    except SceneError as e:
        raise SceneError(f"{shown}: {e}") from None
    if list(parsed) != ["v"]:  # "1\n[body]\na = 3" would smuggle in more than one value
        raise SceneError(f"{shown}: not one TOML value")
    return name, parsed["v"]
