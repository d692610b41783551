"""Fit a compaction law to a run's history (``out/history.csv``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from mpfem.fits.laws import fit_law
from mpfem.fits.result import FitError, FitResult, Law
from mpfem.results.files import HISTORY, read_history

_NUMBERS = (int, float, np.integer, np.floating)
DENSITY_COLUMN = "relative_density"
PRESSURE_COLUMN = "punch_pressure_MPa"


def history_path(path: str | os.PathLike) -> Path:
    """``path`` itself if it is a file, ``path/history.csv`` if it is a run's output folder."""
    path = Path(path)
    if path.is_dir():
        path = path / HISTORY
    if not path.is_file():
        raise FitError(f"{path}: no such history file")
    return path


def history_points(rows: list[dict], stage: str | None = "load") -> tuple[np.ndarray, np.ndarray]:
    """Relative density (-) and punch pressure (MPa) of the history rows of one stage.

    Parameters
    ----------
    rows : list of dict
        History rows (as from :func:`mpfem.results.files.read_history`).
    stage : str or None
        Keep rows whose ``stage`` is this (``"load"``, ``"hold"``, ``"release"``); None keeps all.

    Returns
    -------
    relative_density, pressure : ndarray, shape (n,)
        In row order.

    Raises
    ------
    FitError
        Rows that are not dicts, no rows (of the stage), a missing column, or a cell that is
        missing, empty, None or not a number (the row and column named).
    """
    if not isinstance(rows, list) or not all(isinstance(row, dict) for row in rows):
        raise FitError("the history must be a list of rows (dicts of column: value)")
    if stage is not None:
        stages = sorted({str(row.get("stage", "")) for row in rows})
        rows = [row for row in rows if row.get("stage") == stage]
        if not rows:
            raise FitError(f"the history has no {stage!r} rows (stages found: {stages})")
    if not rows:
        raise FitError("the history has no rows")
    columns = (DENSITY_COLUMN, PRESSURE_COLUMN)
    values = np.empty((len(rows), 2))
    for i, row in enumerate(rows):
        for j, column in enumerate(columns):
            if column not in row:
                raise FitError(f"the history has no column {column!r}")
            cell = row[column]
            if isinstance(cell, bool) or not isinstance(
                cell, (int, float, np.integer, np.floating)
            ):
                raise FitError(
                    f"history row {i} ({stage or 'any'} stage): {column} = {cell!r} is not a "
                    "number (a damaged or cut history.csv: run the case again)"
                )
            values[i, j] = cell
    return values[:, 0], values[:, 1]


def fit_history(
    history: str | os.PathLike | list[dict],
    law: Law,
    *,
    stage: str | None = "load",
    **options,
) -> FitResult:
    """Fit ``law`` to the relative density and punch pressure of a run's history.

    Parameters
    ----------
    history : path-like or list of dict
        ``history.csv``, the output folder holding it, or rows already read.
    law : Law
        :data:`~mpfem.fits.HECKEL`, :data:`~mpfem.fits.DOUBLE_LOG` or
        :data:`~mpfem.fits.PANELLI`.
    stage : str or None
        Rows of this stage only (default ``"load"``); None fits all rows.
    **options
        ``initial_density`` (default: the first selected row's relative density), ``rho_min``,
        ``rho_max``, ``p_min``, ``p_max`` (MPa), ``confidence``, as in
        :func:`mpfem.fits.fit_law`.

    Returns
    -------
    FitResult
    """
    rows = history if isinstance(history, list) else read_history(history_path(history))
    relative_density, pressure = history_points(rows, stage)
    return fit_law(law, relative_density, pressure, **options)
