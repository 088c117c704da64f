"""Writing a command's result to standard output so that failing to is found at once.

A full disk, a closed stdout or a reader that has gone (``| head``) raises StdoutFailed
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
        sys.stdout.write(text)
        sys.stdout.flush()
    except OSError as e:
        raise StdoutFailed(e.errno or errno.EIO) from None
    except ValueError:  # a closed file object
        raise StdoutFailed(errno.EBADF) from None
