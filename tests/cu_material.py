"""The Cu of cu-packings-2d as a scene's [materials.Cu] table (TOML), shared by test scenes.

E = 120 GPa, nu = 0.3, power-law hardening C = 448 MPa, n = 0.126, density 8.96 g/cm^3.
"""

CU_MATERIAL = """[materials.Cu]
law = "power"
E = 120000.0
nu = 0.3
C = 448.0
n = 0.126
density = 8.96
"""
