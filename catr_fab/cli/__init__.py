"""The ``catr-fab`` command line (docs/model.md §8): argument parsing, exit codes, progress; nothing else.

``main(argv) -> int`` alone turns exceptions into exit codes: 0 ok; 2 bad input (design,
arguments, unreadable file) with one line on stderr naming the field, value and rule; 1 an
unexpected failure.  Heavy imports happen inside the subcommands so ``--help`` and
``--version`` stay instant.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback

from catr_fab.cli.common import version

__all__ = ["main"]


class _ArgumentError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so ``main`` owns the exit code and the message."""

    def error(self, message):  # noqa: D401 - argparse API
        raise _ArgumentError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    from catr_fab.cli import analyse, build, drawing, fabrication, job, kinematics, mesh, optimise, step, sweep
    from catr_fab.cli import calibrate, load as load_cmd, stiffness

    p = _Parser(prog="catr-fab", description=(
        "Turn a coaxial antagonistic tubular robot (CATR) design into laser-cut files, meshes and "
        "verified kinematics. Units: mm and rad. DESIGN defaults to the embedded paper design."))
    p.add_argument("--version", action="version", version=f"catr-fab {version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in (build, analyse, fabrication, drawing, mesh, kinematics, optimise, job, sweep, step, stiffness,
                   load_cmd, calibrate):
        module.register(sub)
    return p


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (a path or key may carry a newline)."""
    return " ".join(str(exc).split())


def _describe(exc: Exception) -> str:
    """What stderr says about ``exc``: the message of a deliberate error, else what failed."""
    from catr_fab.errors import CatrFabError

    if isinstance(exc, CatrFabError):
        return str(exc)
    if isinstance(exc, OSError) and exc.strerror:  # the file system refused (full, read-only): not a bug
        return f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    return f"unexpected failure: {type(exc).__name__}: {exc} (please report this with the design file)"


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``catr-fab``; returns the exit status.

    :class:`~catr_fab.errors.InputError` (bad design, argument or input file; its subclasses
    ``DesignError`` and ``PatternError`` included) is exit status 2, anything else 1, each with
    exactly one line on stderr and never a traceback (unless ``CATR_FAB_TRACEBACK`` is set, for
    an unexpected failure: docs/dependencies.md).
    """
    from catr_fab.errors import InputError

    try:
        args = _parser().parse_args(argv)
    except _ArgumentError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        _parser().print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("catr-fab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - the one place that turns exceptions into exit codes
        if os.environ.get("CATR_FAB_TRACEBACK") and not isinstance(exc, InputError):
            traceback.print_exc(file=sys.stderr)   # asked for (a bug report, scripts/check-latest)
        print(f"catr-fab {args.command}: {_one_line(_describe(exc))}", file=sys.stderr)
        return 2 if isinstance(exc, InputError) else 1

