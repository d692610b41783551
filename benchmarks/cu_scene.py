"""The benchmarks' scene: Cu discs of cu-packings-2d in a smooth die (shared by the scripts).

E = 120 GPa, nu = 0.3, C = 448 MPa, n = 0.126, 8.96 g/cm^3; mu = 0.2 between particles and
against the punches, smooth die wall. The scripts give the mesh fineness and the bodies of the
[loading], [solver] and [output] tables (TOML lines); the packing is passed to the solver
directly, so the [packing] file is never read.
"""

from __future__ import annotations

from mpfem.scene import Scene, parse_scene

TEMPLATE = """
[packing]
file = "unused.json"
[materials.Cu]
law = "power"
E = 120000.0
nu = 0.3
C = 448.0
n = 0.126
density = 8.96
[contact]
friction = {friction}
wall_friction = 0.0
{contact}
[mesh]
fineness = {fineness}
rotation = {rotation}
[loading]
{loading}
[solver]
{solver}
[output]
{output}
"""


def cu_scene(
    fineness: float,
    loading: str,
    solver: str,
    output: str = "record_every = 1\nfields_every = 100000",
    rotation: float = 0.0,
    contact: str = "",
    friction: float = 0.2,
) -> Scene:
    """The parsed scene at mesh ``fineness`` (diameter / element size) and mesh ``rotation``
    (fraction of the boundary node spacing) with these table bodies; ``contact``: more lines
    of the [contact] table (penalty_factor, slip_velocity, ...); ``friction``: the Coulomb
    coefficient between particles and on the punches."""
    text = TEMPLATE.format(
        fineness=fineness,
        rotation=rotation,
        contact=contact,
        friction=friction,
        loading=loading,
        solver=solver,
        output=output,
    )
    return parse_scene(text)
