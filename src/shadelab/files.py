"""Writing files so that nothing is lost: temporary names beside the targets, then renames.

``write_files`` writes several files all or nothing: every file is written in full to a
temporary name first, and only then are the targets replaced, with SIGTERM, SIGHUP and
SIGINT held back from the first rename to the last, so that a signal never lands between
them: both files new or both old. Should a rename fail, the ones
already made are undone from hard-linked copies of the old files. A signal while the
temporary files are written removes them first (a second signal waits until that is
done), then takes its usual course (the process ends with the signal, as it would have).
"""
from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path

from .errors import SceneError, quote

__all__ = ["write_atomic", "write_files", "same_file", "check_targets"]

_NAME_ROOM = 200  # bytes of the target's name kept in a temporary name: ".{name}.XXXXXXXX.tmp" fits 255
_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP", "SIGINT") if hasattr(signal, n))


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_DEFAULT_MODE = 0o666 & ~_umask()  # what open() would have given a new file


class _Signalled(BaseException):
    """SIGTERM / SIGHUP arrived while files were being written."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _Guard:
    """The handler of SIGTERM, SIGHUP and SIGINT while files are written (main thread).

    Normally the first signal raises _Signalled, so that the cleanup runs; a second one
    while it runs is ignored (a doubled SIGTERM or Ctrl-C does not cut the cleanup short).
    Inside ``held()`` a signal is only noted, and raised once the block is done: the renames
    of a commit are never separated. (A flag, not a signal mask: pthread_sigmask is the
    calling thread's, and another thread of the process, numba's or OpenMP's, would take
    the signal; Python runs its handler in the main thread all the same.)"""

    def __init__(self):
        self.signum: int | None = None  # the signal being handled
        self.holding = False
        self.pending: int | None = None  # arrived inside held()

    def handler(self, signum, _frame):
        if self.holding:
            if self.pending is None:
                self.pending = signum
            return
        if self.signum is not None:
            return
        self.signum = signum
        raise _Signalled(signum)

    @contextlib.contextmanager
    def held(self):
        self.holding = True
        try:
            yield
        finally:
            self.holding = False
            if self.pending is not None:
                self.signum, self.pending = self.pending, None
                raise _Signalled(self.signum)


_UNGUARDED = _Guard()  # outside the main thread: nothing can be held (no handler is ours)


@contextlib.contextmanager
def _signals_clean_up():
    """While the block runs, SIGTERM, SIGHUP and SIGINT go to a _Guard (yielded): the first
    raises _Signalled, so that the cleanup in the block runs, and is then delivered again to
    the handler that was there before. Only the main thread can set handlers; elsewhere the
    block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield _UNGUARDED
        return
    guard = _Guard()
    previous = {}
    for s in _SIGNALS:
        old = signal.getsignal(s)
        if old is not signal.SIG_IGN and old is not None:  # an ignored signal stays ignored
            previous[s] = signal.signal(s, guard.handler)
    signalled = None
    try:
        yield guard
    except _Signalled as e:
        signalled = e.signum
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
    if signalled is not None:
        old = previous.get(signalled)
        if callable(old):  # a Python handler (SIGINT's raises KeyboardInterrupt): called as it would have been
            try:
                old(signalled, None)
            except BaseException as e:
                raise e from None  # not "during handling of" our own _Signalled
        else:
            signal.raise_signal(signalled)  # the default handler ends the process here
        raise SystemExit(128 + signalled)  # a handler returned: still stop


_KINDS = ((stat.S_ISDIR, "is a folder"), (stat.S_ISFIFO, "is a FIFO (named pipe)"),
          (stat.S_ISCHR, "is a character device"), (stat.S_ISBLK, "is a block device"),
          (stat.S_ISSOCK, "is a socket"))


def _special(path) -> str | None:
    """What makes ``path`` no place for an output (a folder, a FIFO, a device, a socket:
    renaming over it would replace it, and writing into it is not saving a file; a name
    the system refuses), or None."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None  # not there (yet): a new file (a missing folder is said by the caller)
    except OSError as e:
        return f"cannot be written ({e.strerror or e.__class__.__name__})"
    except ValueError:
        return "holds a NUL character, which no file name can"
    return next((f"{why}; an output must be a regular file (or a new name)" for test, why in _KINDS if test(mode)),
                None)


def check_targets(outputs, inputs=()) -> None:
    """Refuse, before anything is drawn, outputs that cannot be saved as files: an empty
    path, a folder, FIFO, device or socket, a missing folder, a path given twice, or the
    path of an input (``shadelab render cone.png -o cone.png`` would overwrite the scene).
    ``outputs`` and ``inputs``: (what the user typed it as, path) pairs; None paths skipped."""
    outputs = [(flag, p) for flag, p in outputs if p is not None]
    for i, (flag, path) in enumerate(outputs):
        shown = f"{flag} {quote(os.fsdecode(path))}"
        if not os.fsdecode(path):
            raise SceneError(f"{flag} \"\": the path is empty; give a file name")
        why = _special(path)
        if why:
            raise SceneError(f"{shown}: {why}")
        folder = Path(path).parent
        if not os.path.isdir(folder):
            raise SceneError(f"{shown}: no such folder {quote(os.fsdecode(folder))}")
        for other_flag, other in list(inputs) + outputs[:i]:
            if other is not None and os.fsdecode(other) and same_file(path, other):
                raise SceneError(f"{shown}: is the same file as {other_flag}; each output needs a file of its "
                                 "own, and an input is never overwritten")


def _temp_prefix(p: Path) -> str:
    """'.' + the name cut to _NAME_ROOM bytes (at a character boundary) + '.'."""
    name = os.fsencode(p.name)[:_NAME_ROOM]
    return "." + os.fsdecode(name).encode("utf-8", "surrogateescape").decode("utf-8", "ignore") + "."


def _cannot(p: Path, e: OSError) -> SceneError:
    return SceneError(f"output {quote(os.fsdecode(p))}: cannot write there ({e.strerror or e})")


def _write_temp(p: Path, data: bytes, temps: list[str], guard: _Guard) -> None:
    """``data`` in full in a new temporary file beside ``p``, its name added to ``temps``
    (at once, signals held: a signal never finds a temporary file that cleanup does not know)."""
    directory = p.parent if str(p.parent) else Path(".")
    why = _special(p)  # checked again here: a writer that never called check_targets
    if why:
        raise SceneError(f"output {quote(os.fsdecode(p))}: {why}")
    try:
        with guard.held():
            fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(p), suffix=".tmp", dir=directory)
            temps.append(tmp)
    except OSError as e:
        raise _cannot(p, e) from None
    try:
        # mkstemp makes the file private (0600); give it the mode a plain write would have.
        os.fchmod(fd, stat.S_IMODE(os.stat(p).st_mode) if p.is_file() else _DEFAULT_MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except OSError as e:
        raise _cannot(p, e) from None


def _unlink(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def same_file(a, b) -> bool:
    """Whether two paths name the same file (existing or not)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _link_old(p: Path) -> str | None:
    """A hard link to the file now at ``p`` (to undo its replacement), or None."""
    if not p.is_file():
        return None
    for _ in range(8):
        backup = tempfile.mktemp(prefix=_temp_prefix(p), suffix=".old", dir=p.parent)
        try:
            os.link(p, backup)
            return backup
        except FileExistsError:
            continue
        except OSError:  # no hard links here: the replacement cannot be undone
            return None
    return None


def _commit(pairs: list[tuple[Path, str]], guard: _Guard) -> None:
    """Rename each (target, temporary) into place, signals held back throughout: the
    targets are all replaced, or (a rename failed) all as they were, and no temporary or
    backup file is left either way."""
    with guard.held():
        several = len(pairs) > 1
        # One file is replaced atomically by the rename alone; with several, keep the old
        # ones until all are in place, so that a failed rename can be undone.
        before = [(p.exists(), _link_old(p) if several else None) for p, _ in pairs]
        done = 0
        try:
            for target, tmp in pairs:
                os.replace(tmp, target)
                done += 1
        except OSError as e:
            for (target, _), (existed, backup) in reversed(list(zip(pairs[:done], before[:done]))):
                if not existed:
                    _unlink(os.fspath(target))
                elif backup is not None:
                    with contextlib.suppress(OSError):
                        os.replace(backup, target)
            for _, tmp in pairs[done:]:
                _unlink(tmp)
            raise _cannot(pairs[done][0], e) from None
        finally:
            for _, backup in before:
                if backup is not None:
                    _unlink(backup)


def write_files(items) -> None:
    """Write each (path, bytes) of ``items``: all targets replaced, or none."""
    items = [(Path(path), data) for path, data in items]
    for i, (p, _) in enumerate(items):
        if any(same_file(p, q) for q, _ in items[:i]):
            raise SceneError(f"output {quote(os.fsdecode(p))}: given twice; each output needs its own file")
    temps: list[str] = []
    with _signals_clean_up() as guard:
        try:
            for path, data in items:
                _write_temp(path, data, temps, guard)
        except BaseException:
            for tmp in temps:
                _unlink(tmp)
            raise
        _commit([(path, tmp) for (path, _), tmp in zip(items, temps)], guard)


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``; an existing file is replaced only once all is written."""
    write_files([(path, data)])
