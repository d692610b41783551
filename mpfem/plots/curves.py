"""Curves: density against pressure and strain, fits, sweeps, scatter points."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from mpfem.plots.base import _COLOURS, _save, plt

if TYPE_CHECKING:
    from mpfem.analysis import EnergyBudget
    from mpfem.fits import FitResult


def size_histogram(diameters: np.ndarray, path: str | os.PathLike) -> None:
    """Histogram of particle diameters (mm) with D10, D50, D90 marked."""
    fig, ax = plt.subplots(figsize=(5.0, 3.5))
    ax.hist(diameters, bins=min(40, max(5, len(diameters) // 5)), color=_COLOURS[0])
    for q in np.percentile(diameters, [10, 50, 90]):
        ax.axvline(q, color="black", linestyle=":")
    ax.set_xlabel("diameter (mm)")
    ax.set_ylabel("particles")
    _save(fig, path)


def plot_density_pressure(
    histories: list[list[dict]],
    path: str | os.PathLike,
    labels: list[str] | None = None,
) -> None:
    """Relative density against punch pressure (MPa) for one or more runs' history rows."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, rows in enumerate(histories):
        stages = np.array([r.get("stage", "load") for r in rows])
        rho = np.array([r["relative_density"] for r in rows], dtype=float)
        pressure = np.array([r["punch_pressure_MPa"] for r in rows], dtype=float)
        label = labels[k] if labels else None
        colour = _COLOURS[k % len(_COLOURS)]
        load = stages == "load"
        ax.plot(pressure[load], rho[load], color=colour, label=label, marker=".", markersize=3)
        if (~load).any():
            ax.plot(pressure[~load], rho[~load], color=colour, linestyle="--", linewidth=1.0)
    ax.set_xlabel("punch pressure P (MPa)")
    ax.set_ylabel("relative density ρ")
    ax.grid(alpha=0.3)
    if labels:
        ax.legend()
    _save(fig, path)


def plot_density_strain(
    histories: list[list[dict]],
    path: str | os.PathLike,
    labels: list[str] | None = None,
) -> None:
    """Relative density against true strain ln(h0/h) for one or more runs' history rows."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, rows in enumerate(histories):
        strain = np.array([r["true_strain"] for r in rows], dtype=float)
        rho = np.array([r["relative_density"] for r in rows], dtype=float)
        ax.plot(strain, rho, color=_COLOURS[k % len(_COLOURS)], label=labels[k] if labels else None)
    ax.set_xlabel("true strain ln(h₀/h) (-)")
    ax.set_ylabel("relative density ρ")
    ax.grid(alpha=0.3)
    if labels:
        ax.legend()
    _save(fig, path)


def plot_fit(result: FitResult, path: str | os.PathLike, label: str | None = None) -> None:
    """A compaction-law fit: the linearised points with the line, and ρ(P) with the law.

    Parameters
    ----------
    result : mpfem.fits.FitResult
        The fit (points used, parameters, R^2).
    path : path-like
        Output image.
    label : str, optional
        Name of the run, in the title.
    """
    law = result.law
    pressure, rho = result.pressure, result.relative_density
    x = law.abscissa(pressure)
    y = law.ordinate(rho, result.initial_density)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 4.0))
    left.plot(x, y, "o", markersize=3, color=_COLOURS[0], label="simulation")
    xs = np.linspace(x.min(), x.max(), 100)
    left.plot(xs, result.line.slope * xs + result.line.intercept, color=_COLOURS[3], label="fit")
    left.set_xlabel(law.x_label)
    left.set_ylabel(law.y_label)
    text = "\n".join(
        [f"R² = {result.r_squared:.4f}"]
        + [f"{p.name} = {p.value:.4g} {p.unit if p.unit != '-' else ''}" for p in result.parameters]
    )
    left.text(0.04, 0.96, text, transform=left.transAxes, va="top", fontsize=8)
    left.legend(loc="lower right")
    right.plot(pressure, rho, "o", markersize=3, color=_COLOURS[0], label="simulation")
    ps = np.linspace(max(pressure.min(), 1e-9), pressure.max(), 200)
    right.plot(ps, result.predict(ps), color=_COLOURS[3], label=f"{law.name} law")
    right.set_xlabel("punch pressure P (MPa)")
    right.set_ylabel("relative density ρ")
    right.legend(loc="lower right")
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.suptitle(f"{label + ': ' if label else ''}{law.equation}", fontsize=9)
    _save(fig, path)


def plot_energy_budget(budget: EnergyBudget, path: str | os.PathLike) -> None:
    """External work, each energy term and the residual against time."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(budget.time_s, budget.external_work, color="black", linewidth=2, label="external work")
    for k, (name, values) in enumerate(budget.terms.items()):
        ax.plot(
            budget.time_s, values, color=_COLOURS[k % len(_COLOURS)], label=name.replace("_", " ")
        )
    ax.plot(budget.time_s, budget.residual, color="grey", linestyle=":", label="residual")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("energy (N mm/mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_sweep_pressure(
    series: dict[str, tuple[list[float], list[float]]],
    path: str | os.PathLike,
    parameter: str,
    density: float,
) -> None:
    """Punch pressure (MPa) at one relative density against a swept parameter.

    Parameters
    ----------
    series : dict of str to (values, pressures)
        One line per label: the parameter's values (its own unit) and the punch pressures at
        relative density ``density`` (MPa); drawn in increasing order of the values.
    path : path-like
        Output image.
    parameter : str
        The parameter's name (the sweep's vary key), the x axis label.
    density : float
        The relative density the pressures are taken at (-).
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, (label, (values, pressures)) in enumerate(series.items()):
        order = np.argsort(values)
        ax.plot(
            np.asarray(values, dtype=float)[order],
            np.asarray(pressures, dtype=float)[order],
            color=_COLOURS[k % len(_COLOURS)],
            marker="o",
            label=label,
        )
    ax.set_xlabel(parameter)
    ax.set_ylabel(f"punch pressure at ρ = {density:.2f} (MPa)")
    ax.grid(alpha=0.3)
    if len(series) > 1:
        ax.legend()
    _save(fig, path)


def plot_points(
    series: list[tuple[np.ndarray, np.ndarray, str]],
    path: str | os.PathLike,
    x_label: str,
    y_label: str,
    lines: bool = False,
) -> None:
    """Several labelled (x, y) data sets on one axes: markers, or lines with markers.

    Parameters
    ----------
    series : list of (x, y, label)
        Data sets, each two arrays of equal length, in the units the axis labels state.
    path : path-like
        Output image.
    x_label, y_label : str
        Axis labels (with units).
    lines : bool
        Join each set's points in order.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, (x, y, label) in enumerate(series):
        style = "-o" if lines else "o"
        ax.plot(x, y, style, color=_COLOURS[k % len(_COLOURS)], label=label, markersize=4)
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.grid(alpha=0.3)
    if any(label for _, _, label in series):
        ax.legend(fontsize=8)
    _save(fig, path)
