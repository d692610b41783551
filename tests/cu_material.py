"""The Cu of cu-packings-2d for test scenes: as a MaterialSpec, a [materials.Cu] table (TOML)
and a scene builder.

Written from ``paper_material("cu-packings-2d", "Cu")`` (mpfem/data/materials.toml: E = 120
GPa, nu = 0.3, power-law hardening C = 448 MPa, n = 0.126, density 8.96 g/cm^3), so the test
scenes use the one copy of the constants; ``CU`` is the material as a MaterialSpec,
``CU_MATERIAL`` its scene-file table for the tests whose subject is the scene file, and
:func:`cu_scene` a scene of Cu particles built in Python.
"""

import os

import tomli_w

from mpfem.scene import Scene, build_scene, paper_material

CU = paper_material("cu-packings-2d", "Cu")
CU_MATERIAL = tomli_w.dumps({"materials": {"Cu": CU.table()}})


def cu_scene(packing_file: str | os.PathLike = "p.json", **tables) -> Scene:
    """A scene of Cu particles (material label "Cu"): ``build_scene(packing_file, {"Cu": CU},
    **tables)``, each table (contact, mesh, loading, solver, output) as its spec or the dict
    of its scene-file keys; a solver dict without ``kind`` is implicit."""
    return build_scene(packing_file, {"Cu": CU}, **tables)
