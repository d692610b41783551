"""Charts only the benchmarks draw: speed against accuracy (bench_knobs.py,
bench_speed_accuracy.py) and MPFEM against rigid-disc DEM (bench_dem_vs_mpfem.py).

They use the library's headless matplotlib set-up and atomic saving (mpfem.plots.base).
"""

from __future__ import annotations

import os

import numpy as np

from mpfem.plots.base import _COLOURS, _save, plt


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
