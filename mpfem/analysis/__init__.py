"""Particle-scale analysis of compaction runs: contacts, per-particle stress, density, voids.

Works on :class:`~mpfem.analysis.snapshots.Snapshot` objects read from a run's output folder
(:func:`read_run`) or built from a solver's in-memory field snapshot
(:func:`snapshot_from_fields`). 2D (quad meshes of discs) only so far.
"""

from mpfem.analysis.contacts import Contacts, default_gap_tolerance, find_contacts, nodal_pressure
from mpfem.analysis.density import (
    LayerDensities,
    WallZoneDensities,
    clipped_quad_areas,
    layer_densities,
    pressure_at_density,
    solid_area_in_box,
    wall_zone_densities,
)
from mpfem.analysis.energy import EnergyBudget, energy_budget, energy_per_mass
from mpfem.analysis.particles import (
    LineProfile,
    MaterialStatistics,
    ParticleStatistics,
    line_profile,
    locate_points,
    material_statistics,
    particle_statistics,
    sample_field,
)
from mpfem.analysis.snapshots import (
    AnalysisError,
    Boundary,
    RunOutput,
    Snapshot,
    boundary_of_quads,
    read_run,
    read_series,
    read_snapshot,
    snapshot_from_fields,
)
from mpfem.analysis.voids import Voids, default_pixel_size, find_voids, solid_mask

__all__ = [
    "AnalysisError",
    "Boundary",
    "Contacts",
    "EnergyBudget",
    "LayerDensities",
    "LineProfile",
    "MaterialStatistics",
    "ParticleStatistics",
    "RunOutput",
    "Snapshot",
    "Voids",
    "WallZoneDensities",
    "boundary_of_quads",
    "clipped_quad_areas",
    "default_gap_tolerance",
    "default_pixel_size",
    "energy_budget",
    "energy_per_mass",
    "find_contacts",
    "find_voids",
    "layer_densities",
    "line_profile",
    "locate_points",
    "material_statistics",
    "nodal_pressure",
    "particle_statistics",
    "pressure_at_density",
    "read_run",
    "read_series",
    "read_snapshot",
    "sample_field",
    "snapshot_from_fields",
    "solid_area_in_box",
    "solid_mask",
    "wall_zone_densities",
]
