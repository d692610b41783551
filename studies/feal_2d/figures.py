"""Figures of the 2D soft/hard mixture study, read from what ``compute.py`` wrote.

    python -m studies.feal_2d.figures runs/feal_2d_quick

Writes into ``OUT/figures/``: ``density_pressure.png`` (the paper's Fig. 2: natural and vibrated
packings, loading solid, hold and release dashed), ``von_mises_<packing>_<P>.png`` (Fig. 3: von
Mises stress at 7, 50, 100, 200 MPa, after the hold and after release), ``soft_hard_<field>.png``
(mean von Mises stress and plastic strain of soft and hard particles at 200 MPa and after
release) and ``layers.png`` (relative density of the bottom, middle and top thirds at
200 MPa, the paper's Fig. 4).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mpfem import plots
from studies import common
from studies.feal_2d.compute import PACKINGS, PRESSURES


def main(argv: list[str] | None = None) -> list[Path]:
    """Draw every figure; returns the files written."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="the folder compute.py wrote")
    args = parser.parse_args(argv)
    out = Path(args.output)
    results = json.loads((out / "results.json").read_text())
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    written = [figures / "density_pressure.png"]
    plots.plot_density_pressure(
        [common.read_rows(out / name) for name in PACKINGS], written[-1], list(PACKINGS)
    )
    for name in PACKINGS:
        run = common.open_run(out / name)
        picks = [(f"{p:.0f}MPa", run.snapshot_near_pressure(p, "load")) for p in PRESSURES]
        hold = [k for k, (t, _) in enumerate(run.snapshot_files) if _stage(run, t) == "hold"]
        if hold:
            picks.append(("hold", hold[-1]))
        picks.append(("released", len(run.snapshot_files) - 1))
        for label, index in picks:
            snapshot = run.snapshot(index)
            written.append(figures / f"von_mises_{name}_{label}.png")
            plots.plot_field_snapshot(
                snapshot,
                written[-1],
                title=f"{name}, {label}: P = {snapshot.punch_pressure:.0f} MPa",
            )
    for field, unit in (("von_mises", "MPa"), ("equivalent_plastic_strain", "-")):
        series = []
        for material in ("soft", "hard"):
            values = [
                results[name][when]["materials"][material][field]["mean"]
                for name in PACKINGS
                for when in ("peak", "released")
            ]
            series.append((np.arange(4), np.array(values), material))
        written.append(figures / f"soft_hard_{field}.png")
        plots.plot_points(
            series,
            written[-1],
            "0 natural at 200 MPa, 1 natural released, 2 vibrated at 200 MPa, 3 vibrated released",
            f"material mean {field.replace('_', ' ')} ({unit})",
        )
    layers = [
        (np.arange(3), np.array(list(results[name]["layers_at_peak"].values())), name)
        for name in PACKINGS
    ]
    written.append(figures / "layers.png")
    plots.plot_points(
        layers, written[-1], "layer (0 bottom, 1 middle, 2 top)", "relative density", lines=True
    )
    for path in written:
        print(path)
    return written


def _stage(run, time_s: float) -> str | None:
    row = run.history_row_at(time_s)
    return None if row is None else row.get("stage")


if __name__ == "__main__":
    main()
