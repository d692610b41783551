"""``mpfem plot RUN [RUN ...]``: the papers' figures from one or more run output folders."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from mpfem.analysis import (
    AnalysisError,
    RunOutput,
    contact_network,
    energy_budget,
    particle_statistics,
    read_run,
)
from mpfem.fits import COMPACTION_LAWS, fit_history

FIGURES = ("rho-p", "rho-strain", "fit", "contours", "cn", "stress", "chains", "energy")


def figure_list(text: str) -> list[str]:
    """argparse type: ``rho-p,contours`` -> ["rho-p", "contours"], each one of FIGURES."""
    items = [item.strip() for item in text.split(",") if item.strip()]
    unknown = [item for item in items if item not in FIGURES]
    if unknown or not items:
        raise argparse.ArgumentTypeError(
            f"unknown figure {', '.join(unknown) or text!r}; choose from {', '.join(FIGURES)}"
        )
    return items


def pressure_list(text: str) -> list[float]:
    """argparse type: ``10,200,400`` -> [10.0, 200.0, 400.0] (MPa, >= 0)."""
    try:
        values = [float(item) for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected pressures P1,P2,... in MPa, got {text!r}"
        ) from None
    if not all(np.isfinite(v) and v >= 0.0 for v in values):
        raise argparse.ArgumentTypeError(f"pressures must be finite and >= 0 MPa, got {text!r}")
    return values


def add_plot_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem plot``."""
    plot = sub.add_parser(
        "plot",
        help="draw the papers' figures from run output folders",
        description="Draw figures from one or more run output folders (history.csv, "
        "fields/*.vtu, packing.json): rho-p and rho-strain put all runs on one axis; the others "
        "are drawn per run. Snapshots are chosen by punch pressure (--pressures, loading "
        "stage); by default the snapshot at the highest loading pressure and the last one.",
    )
    plot.add_argument("runs", nargs="+", help="run output folders")
    plot.add_argument("-o", "--output", default="figures", help="folder for the PNGs")
    plot.add_argument(
        "--what",
        type=figure_list,
        default=list(FIGURES),
        help=f"figures to draw, comma-separated (default all: {','.join(FIGURES)})",
    )
    plot.add_argument("--labels", help="run labels, comma-separated (default: folder names)")
    plot.add_argument(
        "--law", choices=sorted(COMPACTION_LAWS), default="doublelog", help="law of the fit figure"
    )
    plot.add_argument(
        "--pressures", type=pressure_list, help="snapshots nearest these punch pressures, MPa"
    )
    plot.add_argument(
        "--field",
        default="von_mises",
        help="element field of the contour and stress figures (default von_mises)",
    )


def run_plot(args: argparse.Namespace) -> None:
    """Draw the figures asked for; print each file written, and why any figure was skipped."""
    runs = [read_run(folder) for folder in args.runs]
    labels = args.labels.split(",") if args.labels else [Path(f).name for f in args.runs]
    if len(labels) != len(runs):
        raise ValueError(f"{len(labels)} labels given for {len(runs)} runs")
    out = Path(args.output)
    written: list[Path] = []
    for what in args.what:
        try:
            written += _draw(what, runs, labels, out, args)
        except (AnalysisError, ValueError, KeyError) as e:
            print(f"mpfem plot: skipped {what}: {e}", file=sys.stderr)
    for path in written:
        print(path)
    if not written:
        raise ValueError("no figure could be drawn from these runs")


def _draw(what: str, runs: list[RunOutput], labels: list[str], out: Path, args) -> list[Path]:
    from mpfem import plots

    with_history = [(run, label) for run, label in zip(runs, labels, strict=True) if run.rows]
    if what in ("rho-p", "rho-strain", "fit", "energy") and not with_history:
        raise AnalysisError("no run has a history.csv")
    if what == "rho-p":
        path = out / "rho-p.png"
        plots.plot_density_pressure([r.rows for r, _ in with_history], path, _names(with_history))
        return [path]
    if what == "rho-strain":
        path = out / "rho-strain.png"
        plots.plot_density_strain([r.rows for r, _ in with_history], path, _names(with_history))
        return [path]
    written = []
    for run, label in zip(runs, labels, strict=True):
        if what == "fit" and run.rows:
            path = out / f"fit-{args.law}-{label}.png"
            plots.plot_fit(fit_history(run.rows, COMPACTION_LAWS[args.law]), path, label)
        elif what == "energy" and run.rows:
            path = out / f"energy-{label}.png"
            plots.plot_energy_budget(energy_budget(run.rows), path)
        elif what in ("contours", "cn", "stress", "chains") and run.snapshot_files:
            written += _draw_snapshots(what, run, label, out, args, plots)
            continue
        else:
            print(f"mpfem plot: {label}: no data for {what}", file=sys.stderr)
            continue
        written.append(path)
    return written


def _draw_snapshots(what, run: RunOutput, label: str, out: Path, args, plots) -> list[Path]:
    indices = _chosen_snapshots(run, args.pressures)
    snapshots = [run.snapshot(k) for k in indices]
    if what == "contours":
        values = np.concatenate([s.cell_field(args.field) for s in snapshots])
        limits = (float(values.min()), float(values.max()))
        paths = [out / f"contours-{label}-{k:05d}.png" for k in indices]
        for snapshot, path in zip(snapshots, paths, strict=True):
            plots.plot_field_snapshot(snapshot, path, args.field, limits)
        return paths
    if what == "chains":
        paths = [out / f"chains-{label}-{k:05d}.png" for k in indices]
        for snapshot, path in zip(snapshots, paths, strict=True):
            plots.plot_force_chains(snapshot, contact_network(snapshot), path)
        return paths
    if what == "stress":
        paths = [out / f"stress-{label}-{k:05d}.png" for k in indices]
        for snapshot, path in zip(snapshots, paths, strict=True):
            plots.plot_particle_statistics(particle_statistics(snapshot, args.field), path)
        return paths
    # cn: the initial snapshot and the chosen ones, labelled by relative density
    chosen = sorted({0, *indices})
    numbers, names = [], []
    for k in chosen:
        snapshot = run.snapshot(k)
        numbers.append(contact_network(snapshot).coordination_numbers())
        row = run.history_row_at(snapshot.time_s)
        names.append(
            f"ρ = {row['relative_density']:.3f}" if row else f"t = {snapshot.time_s:.3g} s"
        )
    path = out / f"cn-{label}.png"
    plots.plot_coordination_histograms(numbers, path, names)
    return [path]


def _chosen_snapshots(run: RunOutput, pressures: list[float] | None) -> list[int]:
    """Snapshot indices: nearest each pressure (load stage), or the peak-pressure and the last."""
    last = len(run.snapshot_files) - 1
    if pressures:
        return sorted({run.snapshot_near_pressure(p) for p in pressures})
    known = run.snapshot_pressures()
    if not np.isfinite(known).any():
        return [last]
    return sorted({int(np.nanargmax(known)), last})


def _names(pairs) -> list[str]:
    return [label for _, label in pairs]
