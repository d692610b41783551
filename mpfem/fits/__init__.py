"""Compaction-law fits: Heckel, double-log and Panelli–Ambrozio, with confidence intervals.

See :mod:`mpfem.fits.laws` for the equations, units and the points each law refuses.
"""

from mpfem.fits.history import fit_history, history_path, history_points
from mpfem.fits.laws import (
    COMPACTION_LAWS,
    DOUBLE_LOG,
    HECKEL,
    PANELLI,
    fit_double_log,
    fit_heckel,
    fit_law,
    fit_panelli,
)
from mpfem.fits.regression import LineFit, fit_line
from mpfem.fits.result import FitError, FitResult, Law, Parameter

__all__ = [
    "COMPACTION_LAWS",
    "DOUBLE_LOG",
    "HECKEL",
    "PANELLI",
    "FitError",
    "FitResult",
    "Law",
    "LineFit",
    "Parameter",
    "fit_double_log",
    "fit_heckel",
    "fit_history",
    "fit_law",
    "fit_line",
    "fit_panelli",
    "history_path",
    "history_points",
]
