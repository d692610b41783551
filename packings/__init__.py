"""Packing generators for MPFEM: ordered lattices, gravity deposition, vibration, mixtures.

:mod:`packings.recipes` holds the recipes of ``mpfem pack KIND`` (checked options, one entry
point :func:`make_packing`), which the command line and the sweeps both call."""

from packings.deposit import SettlingError, default_width
from packings.io import load, save
from packings.lattice import hcp, hcp_mirror, honeycomb, tetragonal
from packings.mix import MaterialAssignment, assign_by_mass
from packings.model import Die, Packing, PackingError
from packings.recipes import RecipeError, make_packing, recipe, summary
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
    "RecipeError",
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
    "make_packing",
    "monodisperse",
    "recipe",
    "save",
    "summary",
    "tetragonal",
    "unit_cell",
]
