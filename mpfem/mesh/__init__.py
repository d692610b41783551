"""Meshes of the particles: one quad mesh per disc, joined into a multi-body mesh.

:func:`mpfem.mesh.brick.brick_mesh` is the structured Hex8 mesh of one brick (3D, one body).
gmsh meshes come from :func:`mpfem.mesh.gmsh_disc.gmsh_unit_disc` (imported on demand, so that
``import mpfem.mesh`` does not load gmsh).
"""

from mpfem.mesh.accuracy import DEFAULT_FINENESS
from mpfem.mesh.brick import brick_mesh
from mpfem.mesh.disc import (
    DiscMesh,
    MeshParameterError,
    divisions_for_element_count,
    divisions_for_fineness,
    element_count,
    node_count,
    structured_unit_disc,
)
from mpfem.mesh.multibody import (
    FINENESS_RANGE,
    MESH_KINDS,
    MultiBodyMesh,
    mesh_packing,
)
from mpfem.mesh.quality import (
    MeshQuality,
    corner_scaled_jacobians,
    edge_aspect_ratios,
    mesh_quality,
)
from mpfem.mesh.topology import (
    MeshTopologyError,
    boundary_loop,
    orient_counter_clockwise,
)

__all__ = [
    "DEFAULT_FINENESS",
    "FINENESS_RANGE",
    "MESH_KINDS",
    "DiscMesh",
    "MeshParameterError",
    "MeshQuality",
    "MeshTopologyError",
    "MultiBodyMesh",
    "boundary_loop",
    "brick_mesh",
    "corner_scaled_jacobians",
    "divisions_for_element_count",
    "divisions_for_fineness",
    "edge_aspect_ratios",
    "element_count",
    "mesh_packing",
    "mesh_quality",
    "node_count",
    "orient_counter_clockwise",
    "structured_unit_disc",
]
