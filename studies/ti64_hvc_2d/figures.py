"""Figures of the ti64-hvc-2d3d (2D) study, read from what ``compute.py`` wrote.

    python -m studies.ti64_hvc_2d.figures runs/ti64_hvc_2d_quick

Writes into ``OUT/figures/``: ``density_strain.png`` (the paper's Fig. 7(a): rho against true
strain for every friction, with the experiment's compacts at -ln(h/h0)), ``density_pressure.png``
(Fig. 5(b): rho against the bottom pressure), ``heckel_slope_friction.png`` (Fig. 6(b): the
Heckel slope K against the interparticle friction, fitted on the common quasi-static density
range), ``heckel_<mu>.png`` (Fig. 6(a): each friction's Heckel fit) and ``density_energy.png``
(Fig. 7(b): rho against the impact energy per unit mass E_m, with the experiment's compacts).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mpfem import plots
from studies.ti64_hvc_2d.compute import heckel_fit, loading_rows

MARKED_POINTS = 30  # markers per simulated curve (the curves hold up to 200 points)


def _thinned(x: list[float], y: list[float]) -> tuple[np.ndarray, np.ndarray]:
    step = max(1, len(x) // MARKED_POINTS)
    return np.asarray(x[::step] + x[-1:]), np.asarray(y[::step] + y[-1:])


def main(argv: list[str] | None = None) -> list[Path]:
    """Draw every figure; returns the files written."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="the folder compute.py wrote")
    args = parser.parse_args(argv)
    out = Path(args.output)
    results = json.loads((out / "results.json").read_text())
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    cases = results["cases"]
    experiment = results["experiment"]
    labels = {name: f"2D, μ = {case['friction']:.2f}" for name, case in cases.items()}
    exp_rho = np.array([row["relative_density"] for row in experiment])
    written = []

    def curves(x_key: str, y_key: str) -> list[tuple[np.ndarray, np.ndarray, str]]:
        return [
            (*_thinned(case["curve"][x_key], case["curve"][y_key]), labels[name])
            for name, case in cases.items()
        ]

    experiment_strain = np.array([row["true_strain"] for row in experiment])
    written.append(figures / "density_strain.png")
    plots.plot_points(
        [*curves("true_strain", "relative_density"), (experiment_strain, exp_rho, "experiment")],
        written[-1],
        "true strain -ln(h/h₀) (-)",
        "relative density ρ",
        lines=True,
    )
    written.append(figures / "density_pressure.png")
    plots.plot_points(
        curves("pressure_MPa", "relative_density"),
        written[-1],
        "bottom pressure P (MPa)",
        "relative density ρ",
        lines=True,
    )
    friction = np.array([case["friction"] for case in cases.values()])
    slope = np.array([case["heckel"]["K_per_MPa"] for case in cases.values()])
    written.append(figures / "heckel_slope_friction.png")
    plots.plot_points(
        [(friction, slope * 1e3, f"2D, {results['size']} size")],
        written[-1],
        "interparticle friction μ (-)",
        "Heckel slope K (1/GPa)",
        lines=True,
    )
    low = results["heckel_density_range"][0]
    for name in cases:
        written.append(figures / f"heckel_{name}.png")
        plots.plot_fit(heckel_fit(loading_rows(out / name), low), written[-1], labels[name])
    experiment_energy = np.array([row["E_m_J_per_g"] for row in experiment])
    written.append(figures / "density_energy.png")
    plots.plot_points(
        [*curves("energy_J_per_g", "relative_density"), (experiment_energy, exp_rho, "experiment")],
        written[-1],
        "impact energy per unit mass E_m (J/g)",
        "relative density ρ",
        lines=True,
    )
    for path in written:
        print(path)
    return written


if __name__ == "__main__":
    main()
