"""Writing a command's result to standard output so that failing to is found at once.

Characters the output's encoding cannot hold (PYTHONIOENCODING=ascii) are written as
backslash escapes. A full disk, a closed stdout or a reader that has gone (``| head``) raises StdoutFailed
with the errno, which the command line turns into one error line (or, for a broken pipe,
a quiet exit) instead of a traceback."""
from __future__ import annotations

import errno
import sys

__all__ = ["StdoutFailed", "write_stdout"]


class StdoutFailed(Exception):
    """Standard output could not be written; ``args[0]`` is the errno."""


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it now."""
    if sys.stdout is None:  # started with stdout closed
        raise StdoutFailed(errno.EBADF)
    try:
        try:
            sys.stdout.write(text)
        except UnicodeEncodeError:  # PYTHONIOENCODING=ascii, a C locale: '·', 'ΔE', 'θ' as \xb7, \u0394
            encoding = getattr(sys.stdout, "encoding", None) or "ascii"
            sys.stdout.write(text.encode(encoding, "backslashreplace").decode(encoding, "replace"))
        sys.stdout.flush()
    except OSError as e:
        raise StdoutFailed(e.errno or errno.EIO) from None
    except ValueError:  # a closed file object
        raise StdoutFailed(errno.EBADF) from None
