"""Figures of the cu-release-2d study, read from what ``compute.py`` wrote.

    python -m studies.cu_release_2d.figures runs/cu_release_2d_quick

Writes into ``OUT/figures/``: ``density_pressure.png`` (the paper's Fig. 2: loading, then
release dashed), ``doublelog.png`` (the double-log fit of the quasi-static loading),
``von_mises_load_<P>.png`` and ``von_mises_release_<P>.png`` (Figs. 4 and 5: von Mises stress at
10, 200, 400, 600, 800 MPa and through release at 500, 300, 100, 0 MPa) and
``particle_stress_height.png`` (Fig. 11: each particle's mean von Mises stress against its
height, at peak load and after release).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mpfem import plots
from mpfem.fits import fit_double_log
from studies import common
from studies.cu_release_2d.compute import LOAD_PRESSURES, RELEASE_PRESSURES


def main(argv: list[str] | None = None) -> list[Path]:
    """Draw every figure; returns the files written."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="the folder compute.py wrote")
    args = parser.parse_args(argv)
    out = Path(args.output)
    results = json.loads((out / "results.json").read_text())
    folder = out / "compact"
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    written = [figures / "density_pressure.png"]
    plots.plot_density_pressure([common.read_rows(folder)], written[-1], ["compact"])
    rho, pressure = common.loading_curve(folder)
    quasi = common.quasi_static_start(folder)
    fit = fit_double_log(rho[quasi:], pressure[quasi:], initial_density=float(rho[0]))
    written.append(figures / "doublelog.png")
    plots.plot_fit(fit, written[-1], label="quasi-static loading")
    run = common.open_run(folder)
    snapshots = [("load", p) for p in LOAD_PRESSURES] + [("release", p) for p in RELEASE_PRESSURES]
    limits = (0.0, float(max(s.cell_field("von_mises").max() for s in _peak_and_end(run))))
    for stage, target in snapshots:
        snapshot = run.snapshot(run.snapshot_near_pressure(target, stage))
        written.append(figures / f"von_mises_{stage}_{target:.0f}.png")
        plots.plot_field_snapshot(
            snapshot,
            written[-1],
            limits=limits,
            title=f"{stage}: P = {snapshot.punch_pressure:.0f} MPa (paper {target:.0f} MPa)",
        )
    series = []
    for name in ("peak", "released"):
        stress = results["particle_stress"][name]
        series.append((np.array(stress["height_mm"]), np.array(stress["mean_von_mises_MPa"]), name))
    written.append(figures / "particle_stress_height.png")
    plots.plot_points(
        series, written[-1], "particle centroid height (mm)", "particle mean von Mises (MPa)"
    )
    for path in written:
        print(path)
    return written


def _peak_and_end(run):
    return run.snapshot(run.snapshot_near_pressure(800.0, "load")), run.snapshot(-1)


if __name__ == "__main__":
    main()
