"""The scene file (TOML): packing, materials, contact, mesh, loading, solver, output.

Parsed once into frozen dataclasses; unknown tables or keys and bad values raise
:class:`SceneError` naming them. Units as everywhere at the boundary: mm, MPa, s, g/cm^3.

    [packing]
    file = "t.json"                 # packing file, relative to the scene file (mm)

    [materials.Cu]                  # one table per material label of the packing
    law = "power"                   # "power": E, nu, C, n (optional D, k)
    E = 120000.0                    # "johnson_cook": E, nu, A, B, C, n, epdot0
    nu = 0.3                        # "perfect": E, nu, sigma_y
    C = 448.0                       # "linear": E, nu, sigma_y, H
    n = 0.126                       # MPa for E, C, A, B, sigma_y, H, D; epdot0 in 1/s
    density = 8.96                  # g/cm^3 (needed by the explicit solver and E_m)

    [contact]
    friction = 0.2                  # particle-particle Coulomb coefficient
    punch_friction = 0.2            # particle-punch coefficient (default: friction)
    wall_friction = 0.0             # particle-die wall coefficient
    friction_law = "arctan"         # or "stick_slip"
    slip_velocity = 0.0             # v_c of the arctan law, mm/s (0: 1% of the punch speed)
    penalty_factor = 10.0           # normal penalty = factor x E*/h
    augmented_lagrangian = false    # Uzawa iterations to bound penetration

    [mesh]
    fineness = 20                   # diameter / element size (per particle)
    kind = "structured"             # or "gmsh"
    rotation = 0.25                 # turn of each particle mesh, fraction of its node spacing
                                    # (default 0.25 from fineness 12 on, 0 below)
    # accuracy = 0.02               # instead of fineness: the cheapest charted fineness within
                                    # this relative pressure error (mpfem.mesh.accuracy)

    [loading]
    target_density = 0.95           # stop when reached; or target_pressure (MPa),
                                    # punch_displacement (mm)
    punch_speed = 10.0              # mm/s, top punch moving down (default: 10 implicit,
                                    # 2000 explicit, a quasi-static speed of the charts)
    displacement_curve = []         # optional [[t_s, d_mm], ...] instead of a constant speed
    hold_time = 0.0                 # s at the final punch position
    unload = true                   # retract until the punch force vanishes

    [solver]
    kind = "implicit"               # or "explicit"

    [output]
    record_every = 1                # history row every n steps (implicit) / n x 100 (explicit)
    fields_every = 10               # VTU snapshot every n recorded rows
    checkpoint_every = 60.0         # wall-clock seconds between checkpoints
"""

from mpfem.scene.parse import load_scene, parse_scene
from mpfem.scene.specs import (
    LAWS,
    ContactSpec,
    LoadingSpec,
    MaterialSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    SceneError,
    SolverSpec,
)

__all__ = [
    "LAWS",
    "ContactSpec",
    "LoadingSpec",
    "MaterialSpec",
    "MeshSpec",
    "OutputSpec",
    "Scene",
    "SceneError",
    "SolverSpec",
    "load_scene",
    "parse_scene",
]
