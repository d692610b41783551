"""``mpfem sweep``: run a parametric sweep of a scene (local processes or a Dask cluster)."""

from __future__ import annotations

import argparse
import dataclasses


def _workers(text: str) -> int:
    """argparse type: an integer >= 0 (0: one worker per CPU core)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {value}")
    return value


def add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem sweep``."""
    p = sub.add_parser(
        "sweep",
        help="run a scene many times with varied values (parametric sweep, Dask)",
        description="Run the runs a sweep file (TOML, documented in mpfem/sweep/__init__.py) "
        "describes: a base scene with varied values (grid or zip), optionally generated "
        "packings. Each run goes to OUTPUT/runs/<id>/ (id: hash of its scene and packing); "
        "rerunning skips finished runs and resumes interrupted ones. Writes OUTPUT/summary.csv "
        "(densities, pressures in MPa, fit R^2, wall time s) and figures, and prints the table.",
    )
    p.add_argument("sweep", help="sweep file (TOML)")
    p.add_argument("-o", "--output", required=True, help="sweep output folder (created or reused)")
    p.add_argument("--workers", type=_workers, help="local worker processes (0: one per core)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="dask.distributed scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--retry-failed", action="store_true", help="rerun runs recorded as failed")
    p.add_argument("--quiet", action="store_true", help="no progress lines, only the table")
    p.add_argument(
        "--log",
        metavar="FILE",
        help="append the runs' timestamped status lines (every 10 s per run) to FILE, also "
        "with --quiet",
    )


def sweep_command(args: argparse.Namespace) -> None:
    """Load the sweep, apply the command's options, run it and report the failures."""
    from mpfem.sweep import load_sweep, run_sweep, sweep_table

    spec = load_sweep(args.sweep)
    changes: dict = {}
    if args.workers is not None:
        changes["workers"] = args.workers
    if args.scheduler is not None:
        changes["scheduler"] = args.scheduler
    if args.retry_failed:
        changes["retry_failed"] = True
    if changes:
        spec = dataclasses.replace(spec, **changes)
    if args.log:
        from mpfem.progress import LogLines

        progress = LogLines(args.log, echo=not args.quiet)
    else:
        progress = None if args.quiet else print
    results = run_sweep(spec, args.output, progress=progress)
    if args.quiet:
        print(sweep_table(results, list(spec.vary)))
    failed = sum(result.status == "failed" for result in results)
    print(f"{len(results)} runs, {failed} failed; summary in {args.output}/summary.csv")
