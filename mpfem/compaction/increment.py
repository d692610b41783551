"""One implicit quasi-static increment: Newton–Raphson on the residual with contact.

Unknown u = x - x_n (mm, all nodes free but the model's symmetry dofs, held at zero: the x
displacement of the cut faces of half discs on mirror walls, the point constraints of a 3D
body; the punches and walls act through penalty contact). Residual and tangent

    r(u) = f_int(x) - f_c(x) + S u + M (u - dt v_n) / dt^2,   K = K_int + K_c + S + M / dt^2,

with f_int the F-bar internal force of the model's element (Q4, or Hex8 in 3D), f_c the
contact force (walls, punches, particles) and S the stabilisation: a diagonal,
mass-proportional pseudo-viscous term c M (u - u_n) / dt with c = beta E_max dt / m_mean, i.e.
S_a = beta E_max m_a / m_mean per dof (beta = the ``stabilisation`` option). It removes the
rigid-body singularity of a particle that has lost all contacts. Its force S u enters the
equilibrium f_c = f_int + S u, so its work is taken by the same trapezoidal rule as the
contact and internal work, 1/2 (S u_n + S u) . u over an increment (u_n the previous
increment's), and reported as numerical dissipation: the ledger's balance then closes.

The last term is the inertia of ``[solver] dynamics = "backward_euler"`` (zero otherwise):
backward Euler in time, v = u / dt, a = (v - v_n) / dt, with the lumped masses M (times
``mass_scaling``). Unlike S u it acts on the change of velocity only, so a compact pressed at a
steady speed feels none of it, while a particle that loses its hold (a rearrangement, a snap
through) moves against its own inertia instead of leaving Newton without a tangent. Its work
goes by the same trapezoidal rule; the part the kinetic energy 1/2 v M v does not hold is the
method's numerical dissipation (backward Euler damps every motion it does not resolve).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mpfem.assembly import SparsityPattern, internal_force_and_tangent
from mpfem.compaction.die_contact import ContactEvaluation, evaluate_contacts
from mpfem.compaction.model import CompactionModel
from mpfem.contact import ContactState
from mpfem.element import HexResult, HexState, QuadResult, QuadState
from mpfem.scene.solver import ImplicitOptions
from mpfem.solver.augmented import augmented_lagrangian
from mpfem.solver.static import newton_solve


@dataclass
class Increment:
    """A converged increment: new coordinates, element results, contacts and iterations."""

    nodes: np.ndarray
    elements: QuadResult | HexResult
    internal_force: np.ndarray
    contacts: ContactEvaluation
    iterations: int
    stabilisation_force: np.ndarray
    contact_states: ContactState
    inertia_force: np.ndarray


def stabilisation_stiffness(model: CompactionModel, beta: float) -> np.ndarray:
    """Diagonal S (d n,) of the pseudo-viscous stabilisation, N/mm (see the module docstring)."""
    mass = model.node_mass
    return np.repeat(beta * model.largest_modulus * mass / mass.mean(), model.mesh.nodes.shape[1])


@dataclass(frozen=True)
class Inertia:
    """The backward-Euler inertia of an increment: with v = u / dt and a = (v - v_n) / dt the
    nodes' inertia force is M a = M (u - dt v_n) / dt^2.

    Attributes
    ----------
    stiffness : (d n,) M / dt^2 per dof, N/mm per mm thickness (3D: N/mm); M the lumped nodal
        masses (tonne / mm; 3D: tonne), dt the increment duration (s).
    drift : (d n,) dt v_n, the increment the nodes would make at their last velocity, mm.
    """

    stiffness: np.ndarray
    drift: np.ndarray

    @classmethod
    def backward_euler(cls, mass: np.ndarray, velocity: np.ndarray, dt: float) -> Inertia:
        """From the lumped masses (n,) tonne (per mm), velocities v_n (n, d) mm/s and dt (s)."""
        dim = velocity.shape[1]
        return cls(np.repeat(mass / (dt * dt), dim), dt * velocity.ravel())

    def force(self, u: np.ndarray) -> np.ndarray:
        """M (u - dt v_n) / dt^2 (d n,), N per mm thickness (3D: N), of an increment u (mm)."""
        return self.stiffness * (u - self.drift)


class SingularTangentError(RuntimeError):
    """The tangent is exactly singular: some rigid-body motion is held by nothing."""


def direct_solve(matrix: sp.csc_matrix, rhs: np.ndarray) -> np.ndarray:
    """scipy's sparse direct solve of K x = b. An exactly singular K raises
    SingularTangentError where scipy would warn and return NaN: a smaller increment leaves a
    free rigid-body motion free (its pivots may then merely miss the exact zero)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", spla.MatrixRankWarning)
        try:
            return spla.spsolve(matrix, rhs)
        except spla.MatrixRankWarning as error:
            raise SingularTangentError(str(error)) from None


# SuperLU's settings for a tangent that inertia makes regular (M / dt^2 > 0 on every dof):
# the minimum-degree ordering of K + K^T fills the factors of a 2D compact about 1.7 times less
# than COLAMD's, and the threshold 0.1 keeps the diagonal pivots the FE tangent prefers. On the
# 65-disc random Cu packing at fineness 12 (15730 dofs) one solve took 0.028 s against 0.075 s
# (best of 7, residual 8e-13 against 1e-12). The quasi-static path keeps scipy's defaults:
# there an exactly zero COLAMD pivot is what finds a free rigid-body motion (direct_solve),
# and this ordering's pivots miss the exact zero (a loose disc ran on with an arbitrary motion).
# Supernode relaxation 1 and panel size 2 (SuperLU's defaults 10 and 20): a 2D tangent with 2
# dofs per node has small supernodes, and the first 60 increments of that packing at mass
# x3.2e5 spent 32.0-33.3 s in 712 factorisations against 45.6-53.7 s (three runs each on this
# 2-core machine, 2026-12-25; relax 2-4 with panels 2-6 took 34.2-45.2 s), with the same
# increments, iterations and pressures
REGULAR_ORDERING = {
    "permc_spec": "MMD_AT_PLUS_A",
    "diag_pivot_thresh": 0.1,
    "relax": 1,
    "panel_size": 2,
}


def regular_direct_solve(matrix: sp.csc_matrix, rhs: np.ndarray) -> np.ndarray:
    """SuperLU solve of K x = b for a tangent with inertia (REGULAR_ORDERING): no rigid-body
    motion is free, so none is tested for; a factorisation that fails gives NaN, which the
    Newton solver reports as a singular tangent of the attempt."""
    try:
        return spla.splu(matrix, **REGULAR_ORDERING).solve(rhs)
    except RuntimeError:  # "Factor is exactly singular"
        return np.full_like(rhs, np.nan)


def rigid_body_modes(nodes: np.ndarray) -> np.ndarray:
    """The rigid-body motions of a point set as columns (d n, 3) in 2D, (d n, 6) in 3D: the
    translations and the rotations about the centroid (infinitesimal, mm per radian), dof
    order x0, y0, (z0,) x1, ...: the near-nullspace that smoothed aggregation interpolates
    exactly on each aggregate (Vanek, Mandel & Brezina 1996)."""
    n, dim = nodes.shape
    centred = nodes - nodes.mean(axis=0)
    modes = np.zeros((n, dim, 3 if dim == 2 else 6))
    for axis in range(dim):
        modes[:, axis, axis] = 1.0
    if dim == 2:
        modes[:, 0, 2], modes[:, 1, 2] = -centred[:, 1], centred[:, 0]
    else:
        for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
            modes[:, a, 3 + k], modes[:, b, 3 + k] = -centred[:, b], centred[:, a]
    return modes.reshape(n * dim, -1)


# pyamg smoothed aggregation for a compaction tangent: strength threshold 0.08 (measured on the
# backward-Euler tangents of benchmarks/bench_linear_solvers.py: 36 against 44 GMRES iterations
# at theta 0 on a 256-disc compact, and a third of the set-up time)
KRYLOV_STRENGTH = ("symmetric", {"theta": 0.08})
# Bodies above this many dofs are solved by AMG-GMRES under linear_solver = "auto". Charted by
# benchmarks/bench_linear_solvers.py (2026-12-25, alone on this 2-core machine, first
# backward-Euler tangent, krylov_tolerance 1e-10, two runs): one disc of 115,248 Q4 elements
# (231,282 dofs) took 2.31-2.47 s direct and 2.57-2.94 s AMG-GMRES, of 58,241 elements (117,040
# dofs) 1.15-1.17 and 1.16-1.30 s: the two meet there, direct growing the faster (dofs^1.12 against
# dofs^1.01 between these sizes in the first run), so Krylov takes the bodies beyond; a
# 1024-disc compact of the same element count (247,808 dofs, bodies of 242) took 0.65-0.71 s
# direct and 2.11-2.13 s Krylov. 2D only: a 3D body fills its factors far more, and its
# crossing is not charted yet
KRYLOV_BODY_DOFS = 250_000


def krylov_solver(tolerance: float, near_nullspace: np.ndarray | None = None):
    """A pyamg smoothed-aggregation preconditioned GMRES solve (K CSC, b) -> x.

    ``near_nullspace`` (free dofs, k): the rigid-body modes of the free dofs
    (:func:`rigid_body_modes`), which cut the iterations about threefold against the
    translations alone; None: pyamg's default (constant per dof). GMRES (restart 50, at most
    1000 iterations) to the relative residual ``tolerance``; NaN where it does not get there,
    which the Newton solver reports as a failed attempt.
    """
    import pyamg

    def solve(matrix: sp.csc_matrix, rhs: np.ndarray) -> np.ndarray:
        csr = matrix.tocsr()
        hierarchy = pyamg.smoothed_aggregation_solver(
            csr, B=near_nullspace, strength=KRYLOV_STRENGTH
        )
        x, info = spla.gmres(
            csr, rhs, M=hierarchy.aspreconditioner(), rtol=tolerance, restart=50, maxiter=20
        )
        if info != 0:
            return np.full_like(rhs, np.nan)
        return x

    return solve


def linear_solver_for(model: CompactionModel, options: ImplicitOptions) -> str:
    """The linear solver of an implicit run: ``options.linear_solver``, or for "auto" the
    direct solver unless one body holds more than :data:`KRYLOV_BODY_DOFS` dofs ("krylov").

    A multi-particle tangent couples the bodies only through their contacts, so its sparse LU
    fills in about as much as the largest body's alone (fill factor 2.9 on a 256-disc compact):
    the direct solve grows nearly linearly with the particle count and stays ahead of AMG-GMRES
    at every charted size; one large continuum body fills as n log n and factors as n^1.5,
    where Krylov overtakes it (benchmarks/bench_linear_solvers.py).
    """
    if options.linear_solver != "auto":
        return options.linear_solver
    nodes = np.diff(model.mesh.body_node_start)
    largest = int(nodes.max()) * model.mesh.nodes.shape[1] if nodes.size else 0
    return "krylov" if largest > KRYLOV_BODY_DOFS else "direct"


def solve_increment(
    model: CompactionModel,
    nodes_n: np.ndarray,
    quad_state: QuadState | HexState,
    contact_states: ContactState,
    height: float,
    dt: float,
    start: np.ndarray,
    stabilisation: np.ndarray,
    pattern: SparsityPattern,
    options: ImplicitOptions,
    step: int,
    inertia: Inertia | None = None,
    step_limit: float = 0.0,
) -> Increment:
    """Solve one increment with the top punch at ``height`` (mm) over dt (s).

    ``start`` (d n,) is the predictor u0 (mm). Augmented-Lagrangian contact repeats the solve
    with updated multipliers until the penetration tolerance is met
    (:func:`mpfem.solver.augmented_lagrangian`; after ``max_updates`` the last solution is
    taken); internal force and tangent: :func:`mpfem.assembly.internal_force_and_tangent`.
    ``inertia`` adds the backward-Euler inertia force M (u - dt v_n) / dt^2 and its tangent
    M / dt^2 (:class:`Inertia`; None: quasi-static). ``step_limit`` (mm) shortens every
    Newton step whose largest dof change is longer (0: none; :func:`newton_solve`). Raises
    NewtonConvergenceError (its ``__cause__`` an ElementInversionError where one inverted), or
    SingularTangentError from the direct solver.
    """
    elements = model.mesh.elements
    n, dim = model.mesh.nodes.shape
    if linear_solver_for(model, options) == "krylov":
        free = np.setdiff1d(np.arange(n * dim), model.symmetry_dofs)
        linear = krylov_solver(options.krylov_tolerance, rigid_body_modes(nodes_n)[free])
    else:
        linear = direct_solve if inertia is None else regular_direct_solve
    normal = model.settings.normal
    augmented = model.settings.augmented
    predictor = [start]  # each multiplier update starts from the last solution
    # force scale E x reference area: h0 per mm thickness (2D, N/mm), h0^2 in 3D (N)
    reference_area = model.initial_height
    if dim == 3:
        reference_area = model.initial_height * model.initial_height

    if inertia is None:
        inertia = Inertia(np.zeros(dim * n), np.zeros(dim * n))
    diagonal = sp.diags(stabilisation + inertia.stiffness)

    def solve(states: ContactState):
        def residual(u):
            x = nodes_n + u.reshape(n, dim)
            f_int, k_int, quad = internal_force_and_tangent(
                x, nodes_n, elements, model.params, quad_state, dt, pattern, options.fbar,
                model.element,
            )  # fmt: skip
            contacts = evaluate_contacts(model, x, nodes_n, height, states, dt, True)
            r = f_int - contacts.force.ravel() + stabilisation * u + inertia.force(u)
            k_contact = sp.csr_matrix(
                (contacts.values, (contacts.rows, contacts.cols)), shape=(dim * n, dim * n)
            )
            k = k_int + k_contact + diagonal
            return r, k, (quad, contacts, f_int)

        solution = newton_solve(
            residual,
            predictor[0],
            model.symmetry_dofs,
            np.zeros(len(model.symmetry_dofs)),
            residual_tolerance=options.residual_tolerance,
            energy_tolerance=options.energy_tolerance,
            max_iterations=options.max_iterations,
            force_floor=1e-9 * model.largest_modulus * reference_area,
            step=step,
            reference_force=lambda r, aux: max(
                float(np.linalg.norm(aux[2])), float(np.linalg.norm(aux[1].force))
            ),
            linear_solver=linear,
            step_limit=step_limit,
        )
        predictor[0] = solution.displacement
        return solution.auxiliary[1], solution

    contacts, solution, _ = augmented_lagrangian(
        solve,
        contact_states,
        normal.penetration_tolerance if augmented else math.inf,
        normal.max_updates if augmented else 0,
    )
    quad, _, f_int = solution.auxiliary
    u = solution.displacement
    return Increment(
        nodes=nodes_n + u.reshape(n, dim),
        elements=quad,
        internal_force=f_int.reshape(n, dim),
        contacts=contacts,
        iterations=solution.iterations,
        stabilisation_force=(stabilisation * u).reshape(n, dim),
        contact_states=contacts.next_states(augmented),
        inertia_force=inertia.force(u).reshape(n, dim),
    )
