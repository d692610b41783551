"""Typed solver options of a scene's [solver] table (keys besides ``kind``).

Checked when the scene is built or loaded (:class:`mpfem.scene.SolverSpec` holds them as
``scene.solver.options``); an unknown key or a bad value raises
:class:`mpfem.scene.SceneError` naming it. The dataclasses check their own values, so
``ImplicitOptions(growth=0.5)`` is refused as the scene file's ``growth = 0.5`` is. Lengths in
mm, times in s.

Implicit (``kind = "implicit"``)::

    initial_increment = 0.0      # punch displacement of the first increment, mm (0: h0 / 400)
    max_increment = 0.0          # largest increment, mm (0: h0 / 40)
    min_increment = 0.0          # give up below this increment, mm (0: h0 * 1e-6)
    growth = 1.5                 # increment factor after an easy increment
    cutback = 0.5                # increment factor after a failed one
    easy_iterations = 6          # an increment converged in <= this many iterations is easy
    max_cutbacks = 10            # consecutive cutbacks before the run stops with an error
    max_iterations = 20          # Newton iterations per attempt
    residual_tolerance = 1e-5    # |r| / max(|f_int|, |f_contact|)
    energy_tolerance = 1e-10     # |du . r| / |du_1 . r_0|
    step_limit = 0.0             # longest Newton step of one dof, per median element size
                                 # (or the increment's punch travel if longer); 0: none
    stabilisation = 1e-6         # pseudo-viscous stabilisation: stiffness per node / E
    dynamics = "backward_euler"  # the nodes' inertia M (v - v_n) / dt (implicit dynamics,
                                 # carries rearranging packings), or "none" (quasi-static)
    mass_scaling = 0.0           # density factor >= 1 of the inertia (backward_euler only);
                                 # 0: automatic (mpfem.compaction.implicit): the factor at
                                 # which the compact's mass at the punch speed carries
                                 # kinetic_estimate of the work of compaction
    kinetic_estimate = 0.0       # that fraction, in (0, 1] (0: 1e-3, the automatic one); a
                                 # lower one is a lighter, more quasi-static inertia at more
                                 # increments (bench_frictionless_lattice)
    linear_solver = "auto"       # "direct" (SuperLU), "krylov" (pyamg smoothed-aggregation
                                 # preconditioned GMRES) or "auto": direct unless one body
                                 # holds more than mpfem.compaction.increment.KRYLOV_BODY_DOFS
    krylov_tolerance = 1e-10
    hold_increments = 4          # increments over the hold time
    max_steps = 0                # stop (resumable) after this many increments (0: no limit)
    penetration_warning = 0.1    # warn above this penetration / element size
    fbar = true                  # F-bar (true) or plain Q4 (false)

Explicit (``kind = "explicit"``)::

    safety_factor = 0.8          # dt = safety x stable step
    time_step = 0.0              # fixed dt, s (0: automatic); above the stable step refused...
    force_time_step = false      # ...unless forced
    mass_scaling = 1.0           # uniform density factor >= 1
    target_time_step = 0.0       # or scale element masses so that each allows this dt, s
    bulk_viscosity_linear = 0.06        # b1 (Abaqus default)
    bulk_viscosity_quadratic = 1.2      # b2 (Abaqus default)
    element = "auto"             # "onepoint" (one-point Q4 with hourglass control) or "fbar"
                                 # (the implicit solver's F-bar, 2x2 Gauss; Q9 3x3); "auto":
                                 # onepoint on Quad4 meshes, fbar on Quad9 and Hex8
    hourglass_coefficient = 0.01 # Flanagan–Belytschko stiffness, "onepoint" only
    stable_step_every = 100      # steps between stable-step updates
    kinetic_ratio_limit = 0.05   # warn when kinetic / internal energy exceeds this
    kinetic_ratio_stop = 0.25    # quasi-static runs fail when kinetic / stored (internal +
                                 # penalty) energy exceeds this at the end of the loading
    quasi_static = true          # refuse (before the first step) and fail runs that are not
                                 # quasi-static; false: a dynamic run, only warned
    energy_balance_limit = 0.05  # stop when |balance error| / max energy exceeds this
    max_steps = 0
    penetration_warning = 0.1
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from numbers import Integral
from typing import Any

from mpfem.scene.errors import SceneError


@dataclass(frozen=True)
class ImplicitOptions:
    """Controls of the implicit quasi-static solver (see the module docstring)."""

    initial_increment: float = 0.0
    max_increment: float = 0.0
    min_increment: float = 0.0
    growth: float = 1.5
    cutback: float = 0.5
    easy_iterations: int = 6
    max_cutbacks: int = 10
    max_iterations: int = 20
    residual_tolerance: float = 1e-5
    energy_tolerance: float = 1e-10
    step_limit: float = 0.0
    stabilisation: float = 1e-6
    dynamics: str = "backward_euler"
    mass_scaling: float = 0.0
    kinetic_estimate: float = 0.0
    linear_solver: str = "auto"
    krylov_tolerance: float = 1e-10
    hold_increments: int = 4
    max_steps: int = 0
    penetration_warning: float = 0.1
    fbar: bool = True

    def __post_init__(self) -> None:
        _check_fields(self)
        if self.mass_scaling != 0.0 and self.mass_scaling < 1.0:
            raise SceneError(
                f"[solver] mass_scaling must be 0 (automatic) or >= 1, got {self.mass_scaling:g}"
            )
        if self.dynamics == "none" and self.mass_scaling != 0.0:
            raise SceneError(
                f"[solver] mass_scaling = {self.mass_scaling:g} scales the inertia of "
                "dynamics = 'backward_euler'; the quasi-static path (dynamics = 'none') has "
                "none to scale"
            )
        if self.kinetic_estimate != 0.0 and (self.mass_scaling != 0.0 or self.dynamics == "none"):
            raise SceneError(
                f"[solver] kinetic_estimate = {self.kinetic_estimate:g} sets the automatic mass "
                "scaling of dynamics = 'backward_euler'; it has no effect with "
                f"mass_scaling = {self.mass_scaling:g} and dynamics = {self.dynamics!r}: set "
                "one of mass_scaling and kinetic_estimate"
            )

    def increments(self, initial_height: float) -> tuple[float, float, float]:
        """(initial, largest, smallest) punch increments in mm for a cavity of height h0 mm."""
        initial = self.initial_increment or initial_height / 400.0
        largest = self.max_increment or initial_height / 40.0
        smallest = self.min_increment or initial_height * 1e-6
        if not smallest <= initial <= largest:
            raise SceneError(
                f"[solver] increments must satisfy min_increment {smallest:g} <= "
                f"initial_increment {initial:g} <= max_increment {largest:g} (mm)"
            )
        return initial, largest, smallest


@dataclass(frozen=True)
class ExplicitOptions:
    """Controls of the explicit dynamic solver (see the module docstring).

    The hourglass default 0.01 is lower than the element's suggested 0.05-0.1: in the stiffness
    form the hourglass force keeps growing through the large plastic strains of compaction, and
    on the coarse meshes of the tests (fineness 8) alpha = 0.05 raised the punch pressure at
    rho = 0.95 by 14% over alpha = 0.01 (2x2 Cu); the summary reports the hourglass energy as a
    fraction of the internal energy to check it.

    ``element = "fbar"`` runs the implicit solver's F-bar Q4 (2x2 Gauss, no hourglass modes),
    so that an implicit / explicit comparison tests the time integration alone. The default,
    "auto", is "onepoint" on Quad4 meshes and "fbar" on the Quad9 (``[mesh] order = 2``) and
    Hex8 ones, which have no one-point form. "onepoint" stays the Quad4 default: on the
    tetragonal Cu benchmarks the F-bar element agreed no better with the implicit pressures
    (4x4, fineness 8, 2 m/s: -7.6%, -12.6%, +20.3% at rho = 0.85, 0.90, 0.95 against -9.0%,
    -10.6%, +17.8%; 2x2: -0.5%, -5.9%, +2.9% against -2.5%, -4.3%, +4.5%) at 1.1 to 1.8 times
    the wall time. The differences sit where P(rho) steps up as pores close (a shift of the
    step by 0.003 in rho moves P there by 5-10%), not in the element.
    """

    safety_factor: float = 0.8
    time_step: float = 0.0
    force_time_step: bool = False
    mass_scaling: float = 1.0
    target_time_step: float = 0.0
    bulk_viscosity_linear: float = 0.06
    bulk_viscosity_quadratic: float = 1.2
    element: str = "auto"
    hourglass_coefficient: float = 0.01
    stable_step_every: int = 100
    kinetic_ratio_limit: float = 0.05
    kinetic_ratio_stop: float = 0.25
    quasi_static: bool = True
    energy_balance_limit: float = 0.05
    max_steps: int = 0
    penetration_warning: float = 0.1

    def __post_init__(self) -> None:
        _check_fields(self)


OPTIONS: dict[str, type] = {"implicit": ImplicitOptions, "explicit": ExplicitOptions}


# keys whose value must lie in a range: name -> (low, high, low open)
_RANGES: dict[str, tuple[float, float, bool]] = {
    "growth": (1.0, 10.0, False),
    "cutback": (0.0, 0.9, True),
    "safety_factor": (0.0, 1.0, True),
    "mass_scaling": (1.0, math.inf, False),
    "kinetic_ratio_stop": (0.0, math.inf, True),
    "stabilisation": (0.0, 1.0, False),
    "kinetic_estimate": (0.0, 1.0, False),
}
# the implicit solver's own ranges: its mass_scaling 0 means automatic (checked further in
# ImplicitOptions: 0 or >= 1)
_IMPLICIT_RANGES: dict[str, tuple[float, float, bool]] = {"mass_scaling": (0.0, math.inf, False)}
# integer keys with a lower bound above 0: a count of 0 has no meaning there (every step would
# divide by it, no Newton iteration would run, no increment would count as easy, the hold would
# take no increment); the other integer keys accept 0 (max_steps 0: no limit; max_cutbacks 0:
# stop at the first failed increment)
_SMALLEST_COUNT: dict[str, int] = {
    "stable_step_every": 1,
    "max_iterations": 1,
    "easy_iterations": 1,
    "hold_increments": 1,
}
# keys whose value is one of a few words
_CHOICES: dict[str, tuple[str, ...]] = {
    "linear_solver": ("auto", "direct", "krylov"),
    "dynamics": ("none", "backward_euler"),
    "element": ("auto", "fbar", "onepoint"),
}


def parse_options(kind: str, options: dict[str, Any]) -> ImplicitOptions | ExplicitOptions:
    """Typed options of solver ``kind`` ("implicit" or "explicit") from the raw [solver] keys
    (besides ``kind``); an unknown key is refused naming it and the known ones."""
    cls = OPTIONS.get(kind)
    if cls is None:
        raise SceneError(f"[solver] kind must be one of 'implicit', 'explicit', got {kind!r}")
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(options) - known)
    if unknown:
        raise SceneError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in [solver] for kind {kind!r}; "
            f"known: {', '.join(sorted(known))}"
        )
    return cls(**options)


def _check_fields(options: ImplicitOptions | ExplicitOptions) -> None:
    """Check every field of ``options`` against its default's type and its range; integers of
    float fields become floats (the scene file's ``max_increment = 1`` is 1.0)."""
    ranges = _IMPLICIT_RANGES if isinstance(options, ImplicitOptions) else {}
    for f in fields(options):
        value = _typed(f.name, getattr(options, f.name), f.default, ranges)
        object.__setattr__(options, f.name, value)


def _typed(key: str, value: Any, default: Any, ranges: dict) -> Any:
    where = f"[solver] {key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise SceneError(f"{where} must be true or false, got {value!r}")
        return value
    if isinstance(default, str):
        choices = _CHOICES[key]
        if not isinstance(value, str) or value not in choices:
            words = " or ".join(map(repr, choices))
            raise SceneError(f"{where} must be {words}, got {value!r}")
        return value
    if isinstance(default, int):
        smallest = _SMALLEST_COUNT.get(key, 0)
        if isinstance(value, bool) or not isinstance(value, Integral) or value < smallest:
            raise SceneError(f"{where} must be an integer >= {smallest}, got {value!r}")
        return int(value)  # a NumPy integer of a Python-built scene as a plain int
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"{where} must be a finite number, got {value!r}")
    value = float(value)
    low, high, low_open = ranges.get(key, _RANGES.get(key, (0.0, math.inf, False)))
    if value < low or value > high or (low_open and value == low):
        bracket = "(" if low_open else "["
        raise SceneError(f"{where} must lie in {bracket}{low}, {high}], got {value}")
    return value
