"""The Cu of cu-packings-2d as a scene's [materials.Cu] table (TOML), shared by test scenes.

Written from ``paper_material("cu-packings-2d", "Cu")`` (mpfem/data/materials.toml: E = 120
GPa, nu = 0.3, power-law hardening C = 448 MPa, n = 0.126, density 8.96 g/cm^3), so the test
scenes use the one copy of the constants; ``CU`` is the same material as a MaterialSpec.
"""

import tomli_w

from mpfem.scene import paper_material

CU = paper_material("cu-packings-2d", "Cu")
CU_MATERIAL = tomli_w.dumps({"materials": {"Cu": CU.table()}})
