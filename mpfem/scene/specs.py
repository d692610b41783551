"""The parsed scene: SceneError, the material laws a scene may name, one frozen dataclass per
table (units as in the scene file: mm, MPa, s, g/cm^3)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mpfem.material import JohnsonCook, LinearHardening, PerfectlyPlastic, PowerLaw
from mpfem.mesh.accuracy import DEFAULT_FINENESS, DEFAULT_ROTATION


class SceneError(ValueError):
    """A scene file that cannot be run: unknown keys, missing keys, bad values."""


# law name -> (class, scene key -> constructor argument)
LAWS: dict[str, tuple[type, dict[str, str]]] = {
    "power": (
        PowerLaw,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "C": "strength_coefficient",
            "n": "hardening_exponent",
            "D": "rate_coefficient",
            "k": "rate_exponent",
        },
    ),
    "johnson_cook": (
        JohnsonCook,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "A": "yield_stress",
            "B": "hardening_coefficient",
            "n": "hardening_exponent",
            "C": "rate_sensitivity",
            "epdot0": "reference_strain_rate",
        },
    ),
    "perfect": (
        PerfectlyPlastic,
        {"E": "youngs_modulus", "nu": "poisson_ratio", "sigma_y": "yield_stress"},
    ),
    "linear": (
        LinearHardening,
        {
            "E": "youngs_modulus",
            "nu": "poisson_ratio",
            "sigma_y": "yield_stress",
            "H": "hardening_modulus",
        },
    ),
}


@dataclass(frozen=True)
class MaterialSpec:
    """A material of the scene: its flow-stress law and mass density (g/cm^3, or None)."""

    label: str
    law: Any
    density: float | None = None


@dataclass(frozen=True)
class ContactSpec:
    """Contact settings (coefficients dimensionless, slip velocity mm/s).

    Friction per surface pair: ``friction`` between particles, ``punch_friction`` between
    particles and the punch faces (None: the particle friction, as cu-packings-2d prescribes),
    ``wall_friction`` between particles and the die walls.
    """

    friction: float = 0.2
    wall_friction: float = 0.0
    punch_friction: float | None = None
    friction_law: str = "arctan"
    slip_velocity: float = 0.0
    penalty_factor: float = 10.0
    augmented_lagrangian: bool = False


@dataclass(frozen=True)
class MeshSpec:
    """Meshing settings: fineness = diameter / element size; rotation: the turn of every
    particle mesh counter-clockwise, as a fraction of its boundary node spacing, in [0, 1).

    Rotation 0 puts a node of every structured disc mesh at 0, 90, 180 and 270 degrees: in a
    tetragonal lattice the contacts then start vertex against vertex, and node-to-segment
    contact engages there in jumps that the rho-P curve shows as steps of up to 50% at the
    same densities on every mesh (benchmarks/bench_speed_accuracy.py). A turn of a quarter
    spacing moves the contacts between nodes.

    ``accuracy`` (relative, instead of ``fineness``): the fineness is the cheapest one charted
    within it at this rotation, or at any charted rotation when none is given
    (:mod:`mpfem.mesh.accuracy`); None when the fineness was given.

    Defaults, from the charts of :mod:`mpfem.mesh.accuracy`: fineness 20 and rotation 0.25, the
    cheapest charted setting within 2%; a scene that names a fineness below 12 and no rotation
    gets rotation 0, because the implicit solver stalls on turned meshes that coarse.
    """

    fineness: float = DEFAULT_FINENESS
    kind: str = "structured"
    rotation: float = DEFAULT_ROTATION
    accuracy: float | None = None


@dataclass(frozen=True)
class LoadingSpec:
    """The loading program: stop criterion (one of three), punch motion, hold, release.

    ``punch_speed`` (mm/s) is None where the scene gives none: the run then takes the default
    of its solver (:func:`mpfem.compaction.model.nominal_speed`: 10 mm/s implicit, where the
    speed sets only the arctan slip velocity and rate effects; a quasi-static speed of the
    charts explicit, where it sets the number of steps).
    """

    target_density: float | None = None
    target_pressure: float | None = None
    punch_displacement: float | None = None
    punch_speed: float | None = None
    displacement_curve: tuple[tuple[float, float], ...] = ()
    hold_time: float = 0.0
    unload: bool = True


@dataclass(frozen=True)
class SolverSpec:
    """Solver choice and its controls (see the solver modules for each key's meaning)."""

    kind: str = "implicit"
    options: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class OutputSpec:
    """Recording and checkpoint intervals."""

    record_every: int = 1
    fields_every: int = 10
    checkpoint_every: float = 60.0


@dataclass(frozen=True)
class Scene:
    """A parsed, validated scene. ``source`` is the TOML text as read (echoed in summaries)."""

    packing_file: Path
    materials: dict[str, MaterialSpec]
    contact: ContactSpec
    mesh: MeshSpec
    loading: LoadingSpec
    solver: SolverSpec
    output: OutputSpec
    source: str = ""
