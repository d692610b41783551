"""The ``mpfem`` console command: subcommands ``pack``, ``show``, ``run``, ``plan``, ``sweep``,
``fit``, ``plot``.

No command ends in a Python traceback: :func:`main` catches every exception and prints one line
on standard error naming the problem and what to change. Exit statuses:

- 0: done;
- 1: a run failed (``mpfem: run failed: ...``: a numerical failure with its step and cause, or
  ``mpfem: out of memory: ...``);
- 2: an error in the arguments or the inputs (``mpfem: error: ...``: a bad option, a missing or
  malformed file, a refused size);
- 3: an internal error (``mpfem: internal error: TYPE: MESSAGE``): an exception mpfem does not
  expect, that is a bug in mpfem or an input it does not yet check;
- 130: interrupted (Ctrl-C).

``mpfem --debug COMMAND ...`` or the environment variable ``MPFEM_DEBUG=1`` lets the exception
through instead, with its full traceback (for every status but 0).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

import packings
from mpfem import __version__
from mpfem.cli_fit import add_fit_parser, run_fit
from mpfem.cli_pack import add_pack_parser, run_pack
from mpfem.cli_plan import add_plan_parser, run_plan
from mpfem.cli_plot import add_plot_parser, run_plot
from mpfem.cli_random import add_random_parser
from mpfem.cli_run import add_run_parser, run_command
from mpfem.cli_sweep import add_sweep_parser, sweep_command
from packings.recipes import summary

DEBUG_VARIABLE = "MPFEM_DEBUG"
EXIT_RUN_FAILED = 1
EXIT_INPUT_ERROR = 2
EXIT_INTERNAL_ERROR = 3
EXIT_INTERRUPTED = 130


class CommandError(Exception):
    """A user error reported on one line."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, without the usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CommandError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    """The full ``mpfem`` argument parser."""
    parser = _Parser(
        prog="mpfem",
        description=(
            "Multi-particle finite element simulation of powder die compaction. "
            "Units: lengths mm, stresses MPa, time s, densities g/cm^3."
        ),
    )
    parser.add_argument("--version", action="version", version=f"mpfem {__version__}")
    parser.add_argument(
        "--debug",
        action="store_true",
        help="show the full Python traceback of an error instead of one line "
        f"(also: environment variable {DEBUG_VARIABLE}=1)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    add_random_parser(add_pack_parser(sub))
    add_run_parser(sub)
    add_plan_parser(sub)
    add_sweep_parser(sub)
    add_fit_parser(sub)
    add_plot_parser(sub)
    show = sub.add_parser(
        "show",
        help="summarise a packing file and draw it",
        description="Print a packing's summary (N, die, relative density, sizes, contacts) "
        "and optionally draw it.",
    )
    show.add_argument("packing", help="packing file (JSON, mpfem.packing/1)")
    show.add_argument("-o", "--output", help="picture to write (PNG), discs coloured by material")
    show.add_argument("--histogram", help="diameter histogram to write (PNG)")
    return parser


def run_show(args: argparse.Namespace) -> None:
    """Print the summary of a packing and draw it when asked."""
    packing = packings.load(args.packing)
    print(summary(packing))
    if args.output or args.histogram:
        from mpfem import plots

        if args.output:
            plots.plot_packing(packing, args.output)
            print(f"picture written to {args.output}")
        if args.histogram:
            plots.size_histogram(packing.diameters, args.histogram)
            print(f"histogram written to {args.histogram}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console command; returns the exit status (module docstring)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        _dispatch(args)
    except Exception as e:  # the boundary: every error ends in one line
        if debug_requested(argv):
            raise
        return report_error(e)
    except KeyboardInterrupt:
        if debug_requested(argv):
            raise
        print("mpfem: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _dispatch(args: argparse.Namespace) -> None:
    """Run the subcommand ``args.command``."""
    commands = {
        "pack": run_pack,
        "show": run_show,
        "run": run_command,
        "plan": run_plan,
        "sweep": sweep_command,
        "fit": run_fit,
        "plot": run_plot,
    }
    commands[args.command](args)


def debug_requested(argv: Sequence[str]) -> bool:
    """Whether ``--debug`` comes before the command name or ``MPFEM_DEBUG`` is set (1, true,
    yes, on)."""
    if os.environ.get(DEBUG_VARIABLE, "").strip().lower() in ("1", "true", "yes", "on"):
        return True
    for arg in argv:
        if arg == "--debug":
            return True
        if not arg.startswith("-"):  # the command name: later arguments are the command's
            return False
    return False


def report_error(error: Exception) -> int:
    """Print the one line that reports ``error`` on standard error; return the exit status."""
    message = _one_line(str(error))
    if isinstance(error, MemoryError):
        detail = f" ({message})" if message else ""
        print(
            f"mpfem: out of memory{detail}: make the packing, mesh or run smaller "
            f"(mpfem plan estimates a scene's memory), or use a machine with more memory",
            file=sys.stderr,
        )
        return EXIT_RUN_FAILED
    if isinstance(error, (CommandError, ValueError, OSError)):
        print(f"mpfem: error: {message}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    if isinstance(error, RuntimeError):  # a numerical failure, reported with its step and cause
        print(f"mpfem: run failed: {message}", file=sys.stderr)
        return EXIT_RUN_FAILED
    print(
        f"mpfem: internal error: {type(error).__name__}: {message or '(no message)'} - a bug in "
        "mpfem or an input it does not check yet; rerun with --debug (mpfem --debug COMMAND ...) "
        f"or {DEBUG_VARIABLE}=1 for the traceback, and report it",
        file=sys.stderr,
    )
    return EXIT_INTERNAL_ERROR


def _one_line(text: str) -> str:
    """``text`` with its line breaks (and the blanks around them) replaced by one space."""
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


if __name__ == "__main__":
    sys.exit(main())
