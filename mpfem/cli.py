"""The ``mpfem`` console command: subcommands ``pack``, ``show``, ``run``, ``plan``, ``sweep``,
``fit``, ``plot``.

Errors in the arguments or the inputs end the command with one line ``mpfem: error: ...`` on
standard error and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import packings
from mpfem import __version__
from mpfem.cli_fit import add_fit_parser, run_fit
from mpfem.cli_pack import add_pack_parser, run_pack, summary
from mpfem.cli_plan import add_plan_parser, run_plan
from mpfem.cli_plot import add_plot_parser, run_plot
from mpfem.cli_run import add_run_parser, run_command
from mpfem.cli_sweep import add_sweep_parser, sweep_command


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
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    add_pack_parser(sub)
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
    """Entry point of the console command; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        if args.command == "pack":
            run_pack(args)
        elif args.command == "show":
            run_show(args)
        elif args.command == "run":
            run_command(args)
        elif args.command == "plan":
            run_plan(args)
        elif args.command == "sweep":
            sweep_command(args)
        elif args.command == "fit":
            run_fit(args)
        elif args.command == "plot":
            run_plot(args)
    except (CommandError, ValueError, OSError) as e:
        print(f"mpfem: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # a numerical failure, reported with its step and cause
        print(f"mpfem: run failed: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("mpfem: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
