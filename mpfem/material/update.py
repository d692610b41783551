"""Public stress update: validates input, then calls the numba kernels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.material.kernels import update_points, update_points_solid
from mpfem.material.laws import (
    FlowStressLaw,
    JohnsonCook,
    LinearHardening,
    PerfectlyPlastic,
    PowerLaw,
)

_LAW_TYPES = (PerfectlyPlastic, LinearHardening, PowerLaw, JohnsonCook)


class InvertedDeformationError(ValueError):
    """An incremental deformation gradient has det f <= 0 (an inverted element)."""


@dataclass(frozen=True)
class PointState:
    """Plastic state of one integration point, or of n points (leading axis n).

    Attributes
    ----------
    be : (4,) or (n, 4) float64, or (6,) or (n, 6) in 3D
        Elastic left Cauchy-Green tensor [b11, b22, b33, b12] (plane strain) or
        [b11, b22, b33, b12, b23, b13] (3D), dimensionless.
    ebar : float or (n,) float64
        Equivalent plastic strain.
    """

    be: np.ndarray
    ebar: float | np.ndarray

    @classmethod
    def initial(cls, n_points: int | None = None) -> PointState:
        """Undeformed, unstressed state (be = [1, 1, 1, 0], ebar = 0); n points if n_points."""
        if n_points is None:
            return cls(be=np.array([1.0, 1.0, 1.0, 0.0]), ebar=0.0)
        be = np.zeros((n_points, 4))
        be[:, :3] = 1.0
        return cls(be=be, ebar=np.zeros(n_points))

    @classmethod
    def initial_solid(cls, n_points: int | None = None) -> PointState:
        """Undeformed 3D state (be = [1, 1, 1, 0, 0, 0], ebar = 0); n points if n_points."""
        if n_points is None:
            return cls(be=np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]), ebar=0.0)
        be = np.zeros((n_points, 6))
        be[:, :3] = 1.0
        return cls(be=be, ebar=np.zeros(n_points))


def _checked_increment(law, f, dt: float, dim: int) -> tuple[np.ndarray, bool]:
    """``f`` as a contiguous (n, dim, dim) stack and whether one (dim, dim) gradient was given,
    after checking the law, the shape, finiteness, det f > 0 (InvertedDeformationError) and dt."""
    if not isinstance(law, _LAW_TYPES):
        raise TypeError(f"law must be one of {[t.__name__ for t in _LAW_TYPES]}, got {law!r}")
    f = np.asarray(f, dtype=np.float64)
    shape = (dim, dim)
    single = f.shape == shape
    if not single and (f.ndim != 3 or f.shape[1:] != shape):
        raise ValueError(f"f must have shape {shape} or (n, {dim}, {dim}), got {f.shape}")
    f = np.ascontiguousarray(f.reshape(-1, dim, dim))
    if not np.all(np.isfinite(f)):
        raise ValueError("f contains non-finite values")
    if dim == 2:
        determinant = f[:, 0, 0] * f[:, 1, 1] - f[:, 0, 1] * f[:, 1, 0]
    else:
        determinant = np.linalg.det(f)
    if np.any(determinant <= 0.0):
        point = int(np.argmin(determinant))
        raise InvertedDeformationError(
            f"det f = {determinant[point]:.6g} <= 0 at point {point}: the increment inverts "
            "the material (cut the increment)"
        )
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"time increment dt must be finite and > 0 s, got {dt!r}")
    return f, single


def _validated_state(
    state: PointState, n_points: int, components: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    be = np.ascontiguousarray(state.be, dtype=np.float64)
    if be.shape[-1] != components:
        raise ValueError(
            f"state.be must hold {components} components per point, got shape {be.shape}"
        )
    be = be.reshape(-1, components)
    ebar = np.ascontiguousarray(state.ebar, dtype=np.float64).reshape(-1)
    if be.shape[0] != n_points or ebar.shape[0] != n_points:
        raise ValueError(
            f"state holds {be.shape[0]} be and {ebar.shape[0]} ebar values for {n_points} "
            "deformation increments"
        )
    if not (np.all(np.isfinite(be)) and np.all(np.isfinite(ebar))):
        raise ValueError("state contains non-finite values")
    if np.any(ebar < 0.0):
        raise ValueError("equivalent plastic strain ebar must be >= 0")
    if components == 4:
        in_plane_det = be[:, 0] * be[:, 1] - be[:, 3] ** 2
        definite = np.all(be[:, 0] > 0.0) and np.all(be[:, 2] > 0.0) and np.all(in_plane_det > 0.0)
    else:
        definite = bool(np.all(np.linalg.eigvalsh(symmetric_tensor(be)) > 0.0))
    if not definite:
        raise ValueError("elastic left Cauchy-Green tensor be must be positive definite")
    return be, ebar


def symmetric_tensor(vector: np.ndarray) -> np.ndarray:
    """[v11, v22, v33, v12, v23, v13] (..., 6) -> symmetric tensors (..., 3, 3)."""
    vector = np.asarray(vector, dtype=np.float64)
    index = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2]])
    return vector[..., index]


def stress_update(
    law: FlowStressLaw, f: np.ndarray, state: PointState, dt: float, tangent: bool = True
) -> tuple[np.ndarray, np.ndarray | None, PointState]:
    """Finite-strain von Mises stress update of one or n plane-strain points.

    Hencky elasticity, exponential-map return, yield condition on the Cauchy stress
    (von Mises of sigma = sigma_y(ebar, ebardot), as in MSC Marc and Abaqus); equations in
    ``mpfem.material.kernels.update_point``, ``mpfem.material.return_mapping`` and
    ``mpfem.material.tangent``.

    Parameters
    ----------
    law : PerfectlyPlastic, LinearHardening, PowerLaw or JohnsonCook
        Material (MPa).
    f : (2, 2) or (n, 2, 2) array
        In-plane incremental deformation gradient(s) from t_n to t_n+1 (f33 = 1), det f > 0.
    state : PointState
        State at t_n, one point for f of shape (2, 2), n points for (n, 2, 2).
    dt : float
        Time increment in s, > 0 (used by rate-dependent terms).
    tangent : bool
        Also return the consistent spatial tangent.

    Returns
    -------
    sigma : (4,) or (n, 4) float64
        Cauchy stress [s11, s22, s33, s12] in MPa at t_n+1.
    a : (4, 4) or (n, 4, 4) float64, or None
        Spatial tangent modulus (MPa), a_ijkl = (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk,
        order [11, 22, 12, 21]; None when ``tangent`` is False.
    new_state : PointState
        State at t_n+1.
    """
    f, single = _checked_increment(law, f, dt, 2)
    n_points = f.shape[0]
    be_n, ebar_n = _validated_state(state, n_points)
    sigma = np.empty((n_points, 4))
    be = np.empty((n_points, 4))
    ebar = np.empty(n_points)
    a = np.empty((n_points if tangent else 0, 4, 4))
    update_points(law.pack(), f, be_n, ebar_n, float(dt), bool(tangent), sigma, be, ebar, a)
    if single:
        return sigma[0], (a[0] if tangent else None), PointState(be=be[0], ebar=float(ebar[0]))
    return sigma, (a if tangent else None), PointState(be=be, ebar=ebar)


def stress_update_solid(
    law: FlowStressLaw, f: np.ndarray, state: PointState, dt: float, tangent: bool = True
) -> tuple[np.ndarray, np.ndarray | None, PointState]:
    """Finite-strain von Mises stress update of one or n 3D points (the return of
    :func:`stress_update` on the full 3 x 3 deformation gradient).

    Parameters
    ----------
    law : PerfectlyPlastic, LinearHardening, PowerLaw or JohnsonCook
        Material (MPa).
    f : (3, 3) or (n, 3, 3) array
        Incremental deformation gradient(s) from t_n to t_n+1, det f > 0.
    state : PointState
        State at t_n with be (6,) or (n, 6) [b11, b22, b33, b12, b23, b13]
        (:meth:`PointState.initial_solid`).
    dt : float
        Time increment in s, > 0.
    tangent : bool
        Also return the consistent spatial tangent.

    Returns
    -------
    sigma : (6,) or (n, 6) float64
        Cauchy stress [s11, s22, s33, s12, s23, s13] in MPa at t_n+1.
    a : (9, 9) or (n, 9, 9) float64, or None
        Spatial tangent (MPa), a_ijkl = (1/J) (d tau_ij / d F_km) F_lm - sigma_il delta_jk,
        order [11, 22, 33, 12, 21, 23, 32, 13, 31]; None when ``tangent`` is False.
    new_state : PointState
        State at t_n+1.
    """
    f, single = _checked_increment(law, f, dt, 3)
    n_points = f.shape[0]
    be_n, ebar_n = _validated_state(state, n_points, components=6)
    sigma = np.empty((n_points, 6))
    be = np.empty((n_points, 6))
    ebar = np.empty(n_points)
    a = np.empty((n_points if tangent else 0, 9, 9))
    update_points_solid(law.pack(), f, be_n, ebar_n, float(dt), bool(tangent), sigma, be, ebar, a)
    if single:
        return sigma[0], (a[0] if tangent else None), PointState(be=be[0], ebar=float(ebar[0]))
    return sigma, (a if tangent else None), PointState(be=be, ebar=ebar)
