"""Packing generators for MPFEM: ordered lattices, gravity deposition, vibration, mixtures."""

from packings.deposit import SettlingError, default_width
from packings.io import load, save
from packings.lattice import hcp, hcp_mirror, honeycomb, tetragonal
from packings.mix import MaterialAssignment, assign_by_mass
from packings.model import Die, Packing, PackingError
from packings.sizes import GaussianSizes, bimodal, explicit, gaussian, monodisperse
from packings.symmetry import LatticeInfo, SymmetryError, column_cell, detect_lattice, unit_cell
from packings.vibrate import Vibration

__all__ = [
    "Die",
    "GaussianSizes",
    "LatticeInfo",
    "MaterialAssignment",
    "Packing",
    "PackingError",
    "SettlingError",
    "SymmetryError",
    "Vibration",
    "assign_by_mass",
    "bimodal",
    "column_cell",
    "default_width",
    "detect_lattice",
    "explicit",
    "gaussian",
    "hcp",
    "hcp_mirror",
    "honeycomb",
    "load",
    "monodisperse",
    "save",
    "tetragonal",
    "unit_cell",
]
