"""Figures (matplotlib, headless). This package is the only place that imports matplotlib.

``curves``: density-pressure and density-strain curves, law fits, sweep charts (the charts only
benchmarks draw live in benchmarks/charts.py);
``fields``: packings, stress fields, coordination numbers, force chains, per-particle values.
"""

from mpfem.plots.curves import (
    plot_density_pressure,
    plot_density_strain,
    plot_energy_budget,
    plot_fit,
    plot_points,
    plot_sweep_pressure,
    size_histogram,
)
from mpfem.plots.fields import (
    plot_coordination_histograms,
    plot_field_snapshot,
    plot_force_chains,
    plot_line_profiles,
    plot_packing,
    plot_particle_statistics,
)

__all__ = [
    "plot_coordination_histograms",
    "plot_density_pressure",
    "plot_density_strain",
    "plot_energy_budget",
    "plot_field_snapshot",
    "plot_fit",
    "plot_force_chains",
    "plot_line_profiles",
    "plot_packing",
    "plot_particle_statistics",
    "plot_points",
    "plot_sweep_pressure",
    "size_histogram",
]
