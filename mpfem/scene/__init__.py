"""The scene: packing, materials, contact, mesh, loading, solver, output, as typed objects.

One frozen dataclass per table (:mod:`mpfem.scene.specs`; the solver options in
:mod:`mpfem.scene.solver`), each applying its own defaults and checks on construction. A scene
is built in Python with :func:`build_scene` (each table as its spec or as the dict of its keys)
or read from a scene file (TOML) by :func:`parse_scene` / :func:`load_scene`, which call the
same builder; :meth:`Scene.to_toml` writes the text that reads back to an equal scene. Unknown
tables or keys and bad values raise :class:`SceneError` naming them. The papers' material
constants: :func:`paper_material` (``mpfem/data/materials.toml``). Units as everywhere at the
boundary: mm, MPa, s, g/cm^3. For example::

    scene = build_scene(
        "t.json",
        {"Cu": paper_material("cu-packings-2d", "Cu")},
        contact=ContactSpec(friction=0.2),
        mesh=MeshSpec(fineness=20),
        loading=LoadingSpec(target_density=0.95),
        solver=SolverSpec(options=ExplicitOptions(element="fbar")),
    )

The scene file::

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
    friction_law = "auto"           # arctan (implicit) / stick_slip (explicit), or either
    slip_velocity = 0.0             # v_c of the arctan law, mm/s (0: 1% of the punch speed)
    penalty_factor = 10.0           # normal penalty = factor x E*/h
    augmented_lagrangian = false    # Uzawa iterations to bound penetration
    surface = "smooth"              # particle contact: C1 curves (Quad9: the elements' edges),
                                    # or "faceted" (the boundary polygon)

    [mesh]
    fineness = 20                   # diameter / element size (per particle)
    kind = "structured"             # or "gmsh"
    rotation = 0.25                 # turn of each particle mesh, fraction of its node spacing
                                    # (default 0.25 from fineness 12 on, 0 below)
    order = 1                       # element order: 1 Quad4, 2 Quad9 (structured, implicit)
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
    kind = "implicit"               # or "explicit"; the solver's options besides it
                                    # (mpfem.scene.solver), checked when the scene is read

    [output]
    record_every = 1                # history row every n steps (implicit) / n x 100 (explicit)
    fields_every = 10               # VTU snapshot every n recorded rows
    checkpoint_every = 60.0         # wall-clock seconds between checkpoints
"""

from mpfem.scene.errors import SceneError
from mpfem.scene.papers import paper_material, paper_material_table, paper_materials
from mpfem.scene.parse import build_scene, load_scene, parse_scene
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions, parse_options
from mpfem.scene.specs import (
    MATERIAL_LAWS,
    ContactSpec,
    LoadingSpec,
    MaterialSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    SolverSpec,
)

__all__ = [
    "MATERIAL_LAWS",
    "ContactSpec",
    "ExplicitOptions",
    "ImplicitOptions",
    "LoadingSpec",
    "MaterialSpec",
    "MeshSpec",
    "OutputSpec",
    "Scene",
    "SceneError",
    "SolverSpec",
    "build_scene",
    "load_scene",
    "paper_material",
    "paper_material_table",
    "paper_materials",
    "parse_options",
    "parse_scene",
]
