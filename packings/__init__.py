"""Packing generators for MPFEM: ordered lattices, gravity deposition, vibration, mixtures."""

from packings.io import load, save
from packings.model import Die, Packing, PackingError

__all__ = ["Die", "Packing", "PackingError", "load", "save"]
