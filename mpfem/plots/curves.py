"""Curves: density against pressure and strain, fits, sweeps, speed against accuracy."""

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


def plot_knob_panels(
    panels: list[tuple[str, str, np.ndarray, np.ndarray, list[str]]],
    path: str | os.PathLike,
    target: float = 0.02,
) -> None:
    """One speed-against-accuracy panel per knob: error against wall time, log axes.

    Parameters
    ----------
    panels : list of (title, y label, wall times (s), errors, point labels)
        One panel each; errors dimensionless (relative, or a density difference). A point with
        error 0 (the reference run) is marked by a vertical dotted line at its wall time.
    path : path-like
        Output image.
    target : float
        A dashed horizontal line at this error in every panel (0 for none).
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5.0 * columns, 3.6 * rows), squeeze=False)
    for ax, (title, ylabel, walls, errors, labels) in zip(axes.flat, panels, strict=False):
        errors = np.asarray(errors, dtype=float)
        shown = errors > 0.0
        ax.loglog(np.asarray(walls)[shown], errors[shown], "o", color=_COLOURS[0], markersize=4)
        for x, y, label, show in zip(walls, errors, labels, shown, strict=True):
            if show:
                ax.annotate(label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
            else:
                ax.axvline(x, color=_COLOURS[1], linestyle=":", linewidth=1.0)
                ax.annotate(
                    f"reference {label}", (x, 0.5), xycoords=("data", "axes fraction"),
                    rotation=90, fontsize=7, color=_COLOURS[1], ha="right", va="center",
                )  # fmt: skip
        if target > 0.0:
            ax.axhline(target, color="0.5", linestyle="--", linewidth=1.0)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(FormatStrFormatter("%g"))
            axis.set_minor_formatter(NullFormatter())
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3, which="both")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    _save(fig, path)


def plot_speed_accuracy(
    wall_times: np.ndarray,
    errors: np.ndarray,
    labels: list[str],
    path: str | os.PathLike,
    target: float = 0.02,
) -> None:
    """Largest relative error against wall time, log axes, one labelled point per run.

    Parameters
    ----------
    wall_times : ndarray, shape (k,)
        Wall time of each run, s.
    errors : ndarray, shape (k,)
        Largest relative error of each run (dimensionless, 0.02 = 2%); must be > 0.
    labels : list of str
        One label per point (the mesh fineness, say).
    path : path-like
        Output image.
    target : float
        A relative error drawn as a dashed horizontal line (0 for none).
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    ax.loglog(wall_times, errors, "-o", color=_COLOURS[0], markersize=4)
    for x, y, label in zip(wall_times, errors, labels, strict=True):
        ax.annotate(label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if target > 0.0:
        ax.axhline(target, color="0.5", linestyle="--", linewidth=1.0, label=f"target {target:g}")
        ax.legend(fontsize=8)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("largest relative error of the punch pressure")
    ax.grid(alpha=0.3, which="both")
    _save(fig, path)


def plot_dem_against_mpfem(
    mpfem_curves: dict[str, tuple[np.ndarray, np.ndarray]],
    dem_curves: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray, str]]],
    path: str | os.PathLike,
    overlap_limit: float = 0.05,
) -> None:
    """Punch pressure against density by MPFEM and by rigid-disc DEM, and the DEM's overlap.

    Parameters
    ----------
    mpfem_curves : dict packing label -> (rho, P)
        MPFEM loading curves: relative density (dimensionless) and punch pressure (MPa).
    dem_curves : dict packing label -> list of (rho, P, overlap, variant)
        DEM curves of each packing (one colour per packing, one line style per variant):
        relative density, punch pressure (MPa), overlap area over disc area (dimensionless),
        arrays of equal length, and the variant's name for the legend.
    path : path-like
        Output image.
    overlap_limit : float
        Overlap fraction drawn as a dotted line on the right panel (0 for none).
    """
    styles = ["--", "-.", ":"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.5))
    for k, label in enumerate(dem_curves):
        colour = _COLOURS[k % len(_COLOURS)]
        if label in mpfem_curves:
            rho_fem, p_fem = mpfem_curves[label]
            left.plot(rho_fem, p_fem, "-", color=colour, label=f"{label}: MPFEM")
        for m, (rho, pressure, overlap, variant) in enumerate(dem_curves[label]):
            style = styles[m % len(styles)]
            left.plot(rho, pressure, style, color=colour, label=f"{label}: DEM, {variant}")
            right.plot(rho, overlap, style, color=colour, label=f"{label}: DEM, {variant}")
    if overlap_limit > 0.0:
        right.axhline(overlap_limit, color="0.5", linewidth=1.0, linestyle=":")
    for ax in (left, right):
        ax.set_xlabel("relative density (disc area / die area)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    left.set_ylabel("punch pressure (MPa)")
    right.set_ylabel("DEM overlap area / disc area")
    _save(fig, path)
