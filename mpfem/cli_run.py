"""``mpfem run``: run a scene into an output folder, or resume one."""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import sys
from pathlib import Path

import numpy as np

import packings
from mpfem.results.files import FileRecorder, open_for_resume
from mpfem.scene import SceneError, load_scene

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
        help="replace the output folder if it holds an earlier run (its scene.toml)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def run_command(args: argparse.Namespace) -> None:
    """Run or resume, then print the rho-P table and save the plot."""
    from mpfem.compaction import run_scene

    if args.resume:
        if args.scene or args.output:
            raise SceneError("--resume FOLDER takes no scene file or -o")
        folder = Path(args.resume)
        scene = load_scene(folder / "scene.toml")
        scene = dataclasses.replace(scene, packing_file=folder / "packing.json")
        recorder, state = open_for_resume(folder)
        print(f"resuming {folder} from step {int(state.get('step', -1))}")
    else:
        if not args.scene or not args.output:
            raise SceneError("give a scene file and -o OUTPUT_FOLDER (or --resume FOLDER)")
        folder = Path(args.output)
        if folder.exists() and any(folder.iterdir()):
            if not (args.overwrite and (folder / "scene.toml").exists()):
                raise SceneError(
                    f"output folder {folder} is not empty (--resume continues a run, "
                    "--overwrite replaces an earlier run)"
                )
            shutil.rmtree(folder)
        scene = load_scene(args.scene)
        packings.load(scene.packing_file)  # refuse a missing or invalid packing before writing
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(args.scene, folder / "scene.toml")
        shutil.copyfile(scene.packing_file, folder / "packing.json")
        recorder, state = FileRecorder(folder), None
    progress = None if args.quiet else print
    try:
        summary = run_scene(scene, recorder, resume=state, progress=progress)
    except KeyboardInterrupt:
        recorder.flush()
        print(
            f"interrupted; continue with: mpfem run --resume {folder}",
            file=sys.stderr,
        )
        raise
    print(density_pressure_table(recorder.rows))
    from mpfem import plots

    plots.plot_density_pressure([recorder.rows], folder / "density_pressure.png")
    for warning in summary.get("warnings", []):
        print(f"warning: {warning}")
    print(f"outputs in {folder}/ (density_pressure.png, history.csv, summary.json, fields/)")


def density_pressure_table(rows: list[dict]) -> str:
    """Punch pressure (MPa) at round relative densities during loading, as text."""
    loading = [r for r in rows if r.get("stage", "load") == "load"]
    if not loading:
        return "no loading rows recorded"
    rho = np.array([r["relative_density"] for r in loading], dtype=float)
    pressure = np.array([r["punch_pressure_MPa"] for r in loading], dtype=float)
    strain = np.array([r["true_strain"] for r in loading], dtype=float)
    lines = ["relative density   punch pressure (MPa)   true strain", "-" * 54]
    lines.append(f"{rho[0]:16.4f}   {pressure[0]:20.2f}   {strain[0]:11.4f}   (start)")
    for level in DENSITY_LEVELS:
        k = np.flatnonzero(rho >= level)
        if k.size == 0 or k[0] == 0 or level > rho[-1] - 1e-6:  # the last row is printed below
            continue
        i = k[0]
        w = (level - rho[i - 1]) / (rho[i] - rho[i - 1])
        p = pressure[i - 1] + w * (pressure[i] - pressure[i - 1])
        e = strain[i - 1] + w * (strain[i] - strain[i - 1])
        lines.append(f"{level:16.4f}   {p:20.2f}   {e:11.4f}")
    lines.append(f"{rho[-1]:16.4f}   {pressure[-1]:20.2f}   {strain[-1]:11.4f}   (end of loading)")
    return "\n".join(lines)
