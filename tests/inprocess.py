"""Running ``shadelab.cli.main`` in this process, as a user's command would run: stdout and
stderr captured, SystemExit caught, numpy and Python warnings turned into failures (a
warning line is a broken promise too). Much faster than a subprocess per case."""
from __future__ import annotations

import contextlib
import io
import warnings
from dataclasses import dataclass

from shadelab.cli import main


@dataclass
class Result:
    status: int
    out: str
    err: str

    @property
    def lines(self) -> list[str]:
        return self.err.splitlines()


def run_main(*args: str) -> Result:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning raises, and main reports it as a bug
        for hidden in (DeprecationWarning, PendingDeprecationWarning):  # a user never sees these
            warnings.simplefilter("ignore", hidden)
        try:
            status = main(list(args))
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else 1
    return Result(status, out.getvalue(), err.getvalue())


# The one documented line that is not an error: said when the first frame of a process is
# slow (numba compiling, or loading its cache on a busy machine).
COMPILE_NOTICE = "shadelab: compiling the rendering kernels (first run only; cached on disk afterwards)...\n"


def assert_clean(result: Result) -> None:
    """Status 0 and nothing on stderr, or status 2 and exactly one line `shadelab: error: ...`."""
    err = result.err.replace(COMPILE_NOTICE, "", 1)
    assert "Traceback" not in err, err
    if result.status == 0:
        assert err == "", err
    else:
        assert result.status == 2, (result.status, err)
        assert len(err.splitlines()) == 1 and err.endswith("\n"), err
        assert err.startswith("shadelab: error: "), err
        assert len(err) < 400, err  # a value is quoted short, never echoed whole
