"""Figures of the cu-packings-2d study, read from what ``compute.py`` wrote.

    python -m studies.cu_packings_2d.figures runs/cu_packings_2d_quick

Writes into ``OUT/figures/``: ``density_pressure.png`` (the paper's Fig. 2: the four packings'
rho-P curves on one plot), ``doublelog_<packing>.png`` (Fig. 3: the double-log fit of each),
``von_mises_<packing>_<rho>.png`` (Fig. 4: deformed shapes and von Mises stress at the paper's
stage densities) and ``coordination_<packing>.png`` (Fig. 6: coordination-number distributions at
those densities).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mpfem import plots
from mpfem.analysis import contact_network
from mpfem.fits import fit_double_log
from mpfem.results.files import read_history
from studies import common
from studies.cu_packings_2d.compute import STAGES


def main(argv: list[str] | None = None) -> list[Path]:
    """Draw every figure; returns the files written."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="the folder compute.py wrote")
    args = parser.parse_args(argv)
    out = Path(args.output)
    results = json.loads((out / "results.json").read_text())
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    written = []
    kinds = list(results["cases"])
    histories = [read_history(out / kind / "history.csv") for kind in kinds]
    labels = [f"{kind} (N = {results['cases'][kind]['particles']})" for kind in kinds]
    written.append(figures / "density_pressure.png")
    plots.plot_density_pressure(histories, written[-1], labels)
    for kind in kinds:
        rho, pressure = common.loading_curve(out / kind)
        quasi = common.quasi_static_start(out / kind)  # the fit range of results.json
        fit = fit_double_log(rho[quasi:], pressure[quasi:], initial_density=float(rho[0]))
        written.append(figures / f"doublelog_{kind}.png")
        plots.plot_fit(fit, written[-1], label=kind)
        run = common.open_run(out / kind)
        cn_sets, cn_labels = [], []
        for density in STAGES[kind][1:]:
            if density > rho.max() + 0.005:
                continue
            k = common.snapshot_index_at_density(run, density)
            snapshot = run.snapshot(k)
            reached = common.snapshot_density(run, k)
            written.append(figures / f"von_mises_{kind}_{density:.3f}.png")
            plots.plot_field_snapshot(
                snapshot,
                written[-1],
                title=f"{kind}: ρ = {reached:.3f} (paper {density:.3f}), "
                f"P = {snapshot.punch_pressure:.0f} MPa",
            )
            cn_sets.append(contact_network(snapshot).coordination_numbers(walls=True))
            cn_labels.append(f"ρ = {reached:.3f}")
        if cn_sets:
            written.append(figures / f"coordination_{kind}.png")
            plots.plot_coordination_histograms(
                [np.asarray(c) for c in cn_sets], written[-1], cn_labels
            )
    for path in written:
        print(path)
    return written


if __name__ == "__main__":
    main()
