"""Contact laws and settings: a normal law, a friction law per interface kind, search knobs.

Laws compose (normal + friction), each a frozen dataclass validated on construction that packs
itself into the float64 vector read by the numba kernels.

Normal laws (pressure p >= 0 in MPa, gap g in mm, negative when penetrating):

- :class:`PenaltyNormal`: p = <-eps_N g>, eps_N = stiffness_factor E* / h (MPa/mm) unless an
  explicit ``stiffness`` is given. E* = E / (1 - nu^2) of the slave body against a rigid plane
  and the Hertz pair modulus 1/E* = 1/E*_1 + 1/E*_2 between two bodies; h is the slave node's
  local boundary edge length (mean of its two boundary edges at the start of the increment).
  The default factor 10 makes the penalty spring of a node about ten times the stiffness of the
  element behind it (the usual choice of Abaqus and LS-DYNA), so the penetration under a
  pressure p is about p h / (10 E*): a tenth of the elastic deflection over one element.
- :class:`AugmentedLagrangianNormal`: the same penalty plus a multiplier lambda per slave node,
  p = <lambda - eps_N g>, updated (Uzawa) lambda <- p between converged solves until the largest
  penetration is below ``penetration_tolerance`` times the local element size.

Friction laws (tangential traction t_T in MPa along the master tangent, slip increment dg_T mm):

- :class:`Frictionless`.
- :class:`ArctanCoulomb` (MSC Marc): t_T = -mu p (2/pi) arctan(v_r / v_c), v_r = dg_T / dt the
  relative sliding velocity; for |v_r| >> v_c it is Coulomb sliding, below v_c it behaves as
  stick with a viscous creep v_r = v_c tan(pi |t_T| / (2 mu p)).
- :class:`PenaltyCoulomb`: elastic stick with a tangential penalty eps_T = stiffness_factor
  eps_N, return map onto |t_T| <= mu p (Wriggers, "Computational Contact Mechanics", sec. 5.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# packed friction law ids, read by the kernels in mpfem.contact.friction
FRICTIONLESS = 0
ARCTAN_COULOMB = 1
PENALTY_COULOMB = 2
# master geometries of body-body contact (ContactSettings.surface)
SURFACES = ("smooth", "faceted")
# packed normal law layout: [stiffness_factor, stiffness (0: automatic)]
NORMAL_PARAMETER_COUNT = 2
# packed friction law layout: [law id, mu, v_c (arctan, mm/s) or eps_T / eps_N (penalty)]
FRICTION_PARAMETER_COUNT = 3
# Default penalty stiffness factor eps_N h / E* (see the module docstring).
DEFAULT_PENALTY_FACTOR = 10.0
# Default v_c as a fraction of the punch speed (ArctanCoulomb.for_punch_speed): 1% keeps the
# friction at 99.4% of mu p for sliding at the punch speed, (2/pi) arctan(100) = 0.9936.
DEFAULT_SLIDING_VELOCITY_FRACTION = 0.01
# Default v_c in mm/s when no punch speed is at hand: 1% of 1 mm/s, the order of the
# quasi-static punch speeds of the implicit runs (h ~ 1-10 mm compacted in ~1-10 s).
DEFAULT_SLIDING_VELOCITY = 0.01


class ContactParameterError(ValueError):
    """A contact law or setting has a missing, non-finite or out-of-range value."""


def _positive(owner: object, name: str, value: float, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ContactParameterError(f"{type(owner).__name__}: {name} must be a number")
    value = float(value)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ContactParameterError(
            f"{type(owner).__name__}: {name} must be finite and {bound}, got {value!r}"
        )
    return value


@dataclass(frozen=True)
class PenaltyNormal:
    """Penalty normal law p = <-eps_N g>.

    Parameters
    ----------
    stiffness_factor : float
        eps_N h / E*, dimensionless, > 0 (default 10, see the module docstring).
    stiffness : float or None
        Explicit eps_N in MPa/mm for every contact, overriding the automatic scaling.
    """

    stiffness_factor: float = DEFAULT_PENALTY_FACTOR
    stiffness: float | None = None

    def __post_init__(self) -> None:
        _positive(self, "stiffness_factor", self.stiffness_factor)
        if self.stiffness is not None:
            _positive(self, "stiffness", self.stiffness)

    def pack(self) -> np.ndarray:
        """Packed (2,) vector [stiffness_factor, stiffness or 0]."""
        return np.array([self.stiffness_factor, self.stiffness or 0.0])


@dataclass(frozen=True)
class AugmentedLagrangianNormal(PenaltyNormal):
    """Penalty plus Uzawa multiplier updates, p = <lambda - eps_N g>.

    Parameters
    ----------
    stiffness_factor, stiffness : as :class:`PenaltyNormal`.
    penetration_tolerance : float
        Stop the updates when the largest penetration / local element size is below this, > 0.
    max_updates : int
        Most multiplier updates per increment, >= 1.
    """

    penetration_tolerance: float = 1e-3
    max_updates: int = 20

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "penetration_tolerance", self.penetration_tolerance)
        if int(self.max_updates) != self.max_updates or self.max_updates < 1:
            raise ContactParameterError(
                f"AugmentedLagrangianNormal: max_updates must be an integer >= 1, "
                f"got {self.max_updates!r}"
            )


@dataclass(frozen=True)
class Frictionless:
    """No tangential traction."""

    def pack(self) -> np.ndarray:
        """Packed (3,) vector [0, 0, 0]."""
        return np.array([FRICTIONLESS, 0.0, 0.0])


@dataclass(frozen=True)
class ArctanCoulomb:
    """Arctan-regularised Coulomb friction of MSC Marc.

    Parameters
    ----------
    coefficient : float
        Friction coefficient mu >= 0.
    sliding_velocity : float
        v_c in mm/s, > 0: the relative velocity below which the contact behaves as stick.
        Default DEFAULT_SLIDING_VELOCITY (0.01 mm/s); prefer :meth:`for_punch_speed`.
    """

    coefficient: float
    sliding_velocity: float = DEFAULT_SLIDING_VELOCITY

    def __post_init__(self) -> None:
        _positive(self, "coefficient", self.coefficient, allow_zero=True)
        _positive(self, "sliding_velocity", self.sliding_velocity)

    @classmethod
    def for_punch_speed(
        cls,
        coefficient: float,
        punch_speed: float,
        fraction: float = DEFAULT_SLIDING_VELOCITY_FRACTION,
    ) -> ArctanCoulomb:
        """The law with v_c = fraction x punch speed (mm/s); default fraction 0.01."""
        speed = _positive(cls, "punch_speed", punch_speed)
        return cls(coefficient, _positive(cls, "fraction", fraction) * speed)

    def pack(self) -> np.ndarray:
        """Packed (3,) vector [1, mu, v_c]."""
        return np.array([ARCTAN_COULOMB, self.coefficient, self.sliding_velocity])


@dataclass(frozen=True)
class PenaltyCoulomb:
    """Coulomb friction with a penalty stick and a return map onto the slip cone.

    Parameters
    ----------
    coefficient : float
        Friction coefficient mu >= 0.
    stiffness_factor : float
        eps_T / eps_N, > 0 (default 1: the tangential penalty equals the normal one).
    """

    coefficient: float
    stiffness_factor: float = 1.0

    def __post_init__(self) -> None:
        _positive(self, "coefficient", self.coefficient, allow_zero=True)
        _positive(self, "stiffness_factor", self.stiffness_factor)

    def pack(self) -> np.ndarray:
        """Packed (3,) vector [2, mu, eps_T / eps_N]."""
        return np.array([PENALTY_COULOMB, self.coefficient, self.stiffness_factor])


FrictionLaw = Frictionless | ArctanCoulomb | PenaltyCoulomb
_FRICTION_TYPES = (Frictionless, ArctanCoulomb, PenaltyCoulomb)


@dataclass(frozen=True)
class ContactSettings:
    """Everything contact needs besides geometry and materials.

    Parameters
    ----------
    normal : PenaltyNormal or AugmentedLagrangianNormal
        Normal law.
    particle_friction : Frictionless, ArctanCoulomb or PenaltyCoulomb
        Friction between two particles.
    plane_friction : Frictionless, ArctanCoulomb or PenaltyCoulomb
        Default plane friction: the law between a particle and every rigid plane given
        without one of its own (a RigidPlane whose ``friction`` is None, or a bare packed
        plane geometry), whatever the plane is (side wall, punch, mirror plane).
    two_pass_weight : float
        Weight of each pass of two-pass particle-particle contact, in (0, 1]; 0.5 (default)
        makes the interface as stiff as one pass with the full penalty.
    search_margin : float
        Bounding boxes are inflated by this fraction of the largest boundary edge, >= 0.
    depth_limit : float
        A slave node is paired with a master segment only if it penetrates it by less than this
        many master edge lengths (> 0): deeper projections are the far side of the body.
    surface : str
        Contact geometry of the 2D particles: "faceted" (default), node-to-segment contact on
        the boundary polygon with an averaged normal field and node-to-plane contact
        (:func:`mpfem.contact.assemble.node_segment_residual`); "smooth", Gauss points of each
        slave segment's C1 Catmull-Rom curve against the master curves and the planes, with
        work-conjugate friction (:mod:`mpfem.contact.smooth`). A scene's default is smooth
        (:class:`mpfem.scene.ContactSpec`); settings built in Python keep faceted.
    """

    normal: PenaltyNormal = field(default_factory=PenaltyNormal)
    particle_friction: FrictionLaw = field(default_factory=Frictionless)
    plane_friction: FrictionLaw = field(default_factory=Frictionless)
    two_pass_weight: float = 0.5
    search_margin: float = 1.0
    depth_limit: float = 1.0
    surface: str = "faceted"

    def __post_init__(self) -> None:
        if not isinstance(self.normal, PenaltyNormal):
            raise ContactParameterError(
                f"normal must be PenaltyNormal or AugmentedLagrangianNormal, got {self.normal!r}"
            )
        for name in ("particle_friction", "plane_friction"):
            if not isinstance(getattr(self, name), _FRICTION_TYPES):
                raise ContactParameterError(
                    f"{name} must be Frictionless, ArctanCoulomb or PenaltyCoulomb, "
                    f"got {getattr(self, name)!r}"
                )
        weight = _positive(self, "two_pass_weight", self.two_pass_weight)
        if weight > 1.0:
            raise ContactParameterError(f"two_pass_weight must lie in (0, 1], got {weight}")
        _positive(self, "search_margin", self.search_margin, allow_zero=True)
        _positive(self, "depth_limit", self.depth_limit)
        if self.surface not in SURFACES:
            raise ContactParameterError(f"surface must be one of {SURFACES}, got {self.surface!r}")

    @property
    def augmented(self) -> bool:
        """True when the normal law takes Uzawa multiplier updates."""
        return isinstance(self.normal, AugmentedLagrangianNormal)
