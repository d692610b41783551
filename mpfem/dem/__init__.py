"""Rigid-disc DEM of die compaction (2D): elastic-perfectly-plastic contacts, quasi-static."""

from mpfem.dem.law import DemParameterError, PlasticDiscContact
from mpfem.dem.press import DemCompaction, lens_area, overlap_area, press, segment_area

__all__ = [
    "DemCompaction",
    "DemParameterError",
    "PlasticDiscContact",
    "lens_area",
    "overlap_area",
    "press",
    "segment_area",
]
