"""Command-line errors: a bad input gives one line on stderr and exit code 2, never a traceback.

Every command (``mdep ...``, ``python -m mdep_env.studies.*``, ``python -m agents.*``)
parses its arguments with :class:`ArgumentParser` and runs under :func:`run_command`.

Exit codes: 0 success, 1 a simulation that failed at run time (the solver gave up) or an
internal failure, 2 a bad input (arguments, scenario, YAML, a file that cannot be read or
written or is refused by :mod:`mdep_env.safe_io`), 130 interrupted. An internal failure (any
other exception) is one line naming the exception and a log file holding its traceback (in
``platformdirs.user_log_dir("mdep-env")``). ``MDEP_TRACEBACK=1`` re-raises instead, for debugging.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from mdep_env.core.errors import ScenarioError
from mdep_env.safe_io import UnsafeInputError, write_text_atomic
from mdep_env.yaml_input import YAMLInputError

__all__ = ["ArgumentParser", "UsageError", "bounded_float", "bounded_int", "log_internal_failure", "run_command"]

EXIT_USAGE = 2
EXIT_FAILED = 1
EXIT_INTERRUPTED = 130


class UsageError(ValueError):
    """A command-line input is invalid (the message names the argument and what is allowed)."""


class ArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line: ``prog: error: ... (see prog --help)``."""

    def error(self, message: str) -> None:  # type: ignore[override]
        text = " ".join(message.split())
        self.exit(EXIT_USAGE, f"{self.prog}: error: {text} (see {self.prog} --help)\n")


def _bounds(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    def fmt(x: float) -> str:
        return str(x) if isinstance(x, int) else f"{x:g}"

    lb = "(" if lo_open or lo is None else "["
    rb = ")" if hi_open or hi is None else "]"
    return f"{lb}{'-inf' if lo is None else fmt(lo)}, {'inf' if hi is None else fmt(hi)}{rb}"


def bounded_int(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` accepting an integer in ``[lo, hi]``."""

    def parse(text: str) -> int:
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text[:40]!r} is not an integer; allowed {_bounds(lo, hi, False, False)}"
            ) from None
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            raise argparse.ArgumentTypeError(f"{x} is out of range; allowed {_bounds(lo, hi, False, False)}")
        return x

    parse.__name__ = "integer"
    return parse


def bounded_float(
    lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False
) -> Callable[[str], float]:
    """An argparse ``type`` accepting a finite number in the interval (closed unless ``*_open``)."""

    allowed = _bounds(lo, hi, lo_open, hi_open)

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number; allowed {allowed}") from None
        bad = not math.isfinite(x)
        if lo is not None:
            bad |= x < lo or (lo_open and x == lo)
        if hi is not None:
            bad |= x > hi or (hi_open and x == hi)
        if bad:
            raise argparse.ArgumentTypeError(f"{text[:40]} is out of range; allowed {allowed}")
        return x

    parse.__name__ = "number"
    return parse


def log_internal_failure(prog: str, exc: BaseException) -> str:
    """Write ``exc``'s traceback to a log file; return the one line to print (naming the file)."""
    import platformdirs

    what = f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:500]
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    name = f"{prog.removeprefix('python -m ').replace(' ', '-')}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    try:
        folder = Path(platformdirs.user_log_dir("mdep-env"))
        folder.mkdir(parents=True, exist_ok=True)
        log = write_text_atomic(folder / name, f"{prog}\n{text}")
    except OSError as log_exc:  # a full disk: the traceback goes to stderr after all
        return f"{prog}: internal error: {what} (no log written: {log_exc.strerror}); traceback:\n{text}"
    return f"{prog}: internal error: {what} (traceback in {log})"


def run_command(main: Callable[[list[str] | None], int | None], prog: str, argv: Sequence[str] | None = None) -> int:
    """Run ``main(argv)`` and return its exit code; input errors become one line on stderr (see module doc).

    ``SystemExit`` (argparse's usage errors and ``--help``) is returned as its code, so
    callers in-process get an int and ``raise SystemExit(run_command(...))`` exits with it.
    """
    if os.environ.get("MDEP_TRACEBACK") == "1":
        return int(main(None if argv is None else list(argv)) or 0)
    try:
        return int(main(None if argv is None else list(argv)) or 0)
    except (ScenarioError, YAMLInputError, UsageError, UnsafeInputError) as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # a path that cannot be read or written
        text = f"{exc.filename}: {exc.strerror}" if exc.filename and exc.strerror else str(exc)
        if exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
            text += " (the disk is full or a file size limit is reached; what was saved before is intact)"
        print(f"{prog}: error: {' '.join(text.split())}", file=sys.stderr)
        return EXIT_USAGE
    except FloatingPointError as exc:  # the solver gave up on a valid scenario
        print(f"{prog}: simulation failed: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:  # argparse's exit (help, usage errors): its code, as a return value
        if exc.code is None or isinstance(exc.code, int):
            return int(exc.code or 0)
        print(exc.code, file=sys.stderr)
        return EXIT_FAILED
    except Exception as exc:  # noqa: BLE001 - an internal failure: one line, the traceback in a log
        print(log_internal_failure(prog, exc), file=sys.stderr)
        return EXIT_FAILED
