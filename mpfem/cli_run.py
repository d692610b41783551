"""``mpfem run``: run a scene into an output folder, or resume one."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

import packings
import packings.io
from mpfem.preflight import preflight
from mpfem.progress import RunProgress
from mpfem.results.files import FileRecorder
from mpfem.results.run_folder import open_run_folder
from mpfem.scene import Scene, SceneError, load_scene

DENSITY_LEVELS = (0.80, 0.85, 0.90, 0.95, 0.97, 0.99)


def add_run_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem run``."""
    p = sub.add_parser(
        "run",
        help="compact a packing as a scene file describes",
        description="Run a compaction scene (TOML; lengths mm, stresses MPa, time s, densities "
        "g/cm^3) and write history.csv, summary.json, fields/*.vtu (+ series.pvd) and "
        "checkpoints into the output folder. Prints a relative density - pressure table and "
        "saves its plot (density_pressure.png).",
    )
    p.add_argument("scene", nargs="?", help="scene file (TOML)")
    p.add_argument("-o", "--output", help="output folder (created; must be empty or absent)")
    p.add_argument(
        "--resume", metavar="FOLDER", help="continue the run in FOLDER from its last checkpoint"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier run in the output folder (only a folder mpfem run made, "
        "holding only its files; the earlier run stays until the new one's first checkpoint)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="run even where the estimate of memory or wall time says it will not fit",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no plan and no progress (the table still prints)"
    )
    p.add_argument(
        "--progress",
        choices=("auto", "bar", "lines"),
        default="auto",
        help="progress display: a bar refreshed in place (on a terminal, the default there) or a "
        "status line every 10 s (the default elsewhere: pipes, batch jobs)",
    )
    p.add_argument(
        "--log",
        metavar="FILE",
        help="append the plan, timestamped status lines (every 10 s) and warnings to FILE, "
        "also with --quiet",
    )


def run_command(args: argparse.Namespace) -> None:
    """Run or resume, then print the rho-P table and save the plot.

    Nothing is written before the scene, its packing and the preflight checks pass; the output
    folder is opened by :func:`mpfem.results.run_folder.open_run_folder` (marker, lock, atomic
    replacement, checked resume: the rules of :mod:`mpfem.results.folder`).
    """
    if args.resume:
        if args.scene or args.output:
            raise SceneError("--resume FOLDER takes no scene file or -o")
        _resume(Path(args.resume), args)
        return
    if not args.scene or not args.output:
        raise SceneError("give a scene file and -o OUTPUT_FOLDER (or --resume FOLDER)")
    scene = load_scene(args.scene)
    packing = packings.load(scene.packing_file)
    plan = preflight(scene, packing, force=args.force)
    protected = {"the scene file": Path(args.scene), "the packing file": scene.packing_file}
    with open_run_folder(args.output, overwrite=args.overwrite, protected=protected) as run:
        run.write_inputs(scene.source, packings.io.dumps(packing).encode())
        _say(plan, args)
        if run.replaces and not args.quiet:
            print(f"writing beside {run.target} until the first checkpoint ({run.folder.name})")
        try:
            _run(scene, packing, run.recorder, None, args)
        except KeyboardInterrupt:
            print(run.interrupted(), file=sys.stderr)
            raise


def _resume(folder: Path, args: argparse.Namespace) -> None:
    with open_run_folder(folder, resume=True) as run:
        scene = load_scene(folder / "scene.toml")
        scene = dataclasses.replace(scene, packing_file=folder / "packing.json")
        packing = packings.load(scene.packing_file)
        plan = preflight(scene, packing, force=args.force)
        _say(plan, args)
        print(f"resuming {folder} from step {int(run.state.get('step', -1))}")
        try:
            _run(scene, packing, run.recorder, run.state, args)
        except KeyboardInterrupt:
            print(run.interrupted(), file=sys.stderr)
            raise


def _progress(args: argparse.Namespace) -> RunProgress:
    """The progress display and log file the command line asks for."""
    return RunProgress("quiet" if args.quiet else args.progress, log_file=args.log)


def _say(lines: list[str], args: argparse.Namespace) -> None:
    if args.quiet and not args.log:
        return
    progress = RunProgress("quiet" if args.quiet else "lines", log_file=args.log)
    try:
        for line in lines:
            progress.message(line)
    finally:
        progress.close()


def _run(
    scene: Scene,
    packing: packings.Packing,
    recorder: FileRecorder,
    state: dict | None,
    args: argparse.Namespace,
) -> None:
    """The compaction, then its table, plot and warnings (written into recorder.folder)."""
    from mpfem.compaction import run_compaction

    progress = _progress(args)
    try:
        summary = run_compaction(scene, packing, recorder, resume=state, progress=progress)
    finally:
        progress.close()
    folder = recorder.folder
    print(density_pressure_table(recorder.rows))
    from mpfem import plots

    plots.plot_density_pressure([recorder.rows], folder / "density_pressure.png")
    for warning in summary.get("warnings", []):
        print(f"warning: {warning}")
    print(f"outputs in {folder}/ (density_pressure.png, history.csv, summary.json, fields/)")


def density_pressure_table(rows: list[dict]) -> str:
    """Punch pressure (MPa) and true strain at round relative densities during loading, as text.

    The start and the end of loading are printed as recorded; between them, each level of
    :data:`DENSITY_LEVELS` that the loading passes (above the first row, more than 1e-6 below
    the last) at the first crossing, linear between rows
    (:func:`mpfem.analysis.density.pressure_at_density`).
    """
    from mpfem.analysis.density import pressure_at_density

    loading = [r for r in rows if r.get("stage", "load") == "load"]
    if not loading:
        return "no loading rows recorded"
    rho = np.array([r["relative_density"] for r in loading], dtype=float)
    pressure = np.array([r["punch_pressure_MPa"] for r in loading], dtype=float)
    strain = np.array([r["true_strain"] for r in loading], dtype=float)
    # the start and the last row are printed as such, not as levels
    levels = [level for level in DENSITY_LEVELS if rho[0] < level <= rho[-1] - 1e-6]
    lines = ["relative density   punch pressure (MPa)   true strain", "-" * 54]
    lines.append(f"{rho[0]:16.4f}   {pressure[0]:20.2f}   {strain[0]:11.4f}   (start)")
    at_levels = zip(
        levels,
        pressure_at_density(rho, pressure, levels),
        pressure_at_density(rho, strain, levels),
        strict=True,
    )
    for level, p, e in at_levels:
        lines.append(f"{level:16.4f}   {p:20.2f}   {e:11.4f}")
    lines.append(f"{rho[-1]:16.4f}   {pressure[-1]:20.2f}   {strain[-1]:11.4f}   (end of loading)")
    return "\n".join(lines)
