"""Elastic disc between rigid plates against 2D Hertz: which element, which contact.

Run: ``python benchmarks/bench_disc_element.py [--fineness 12 16 24 32 48] [--penalty 1000]``
(from the repository root).

One elastic disc (R = 1 mm, E = 120 GPa, nu = 0.3, plane strain) between two frictionless rigid
plates, each moved towards the centre by D / 2 = 0.25% of the diameter in four Newton
increments (a total approach D of 0.5% of the diameter, the contact issue's case); the nodes on
the vertical diameter are held in x and the centre in y (exact by symmetry, and it removes the
rigid modes). The force F (N/mm, the mean of the two plate reactions) against the 2D Hertz
force of the same D, from D = (2 F / (pi E*)) (2 ln(4 R / a) - 1), a = sqrt(4 F R / (pi E*)),
as in benchmarks/bench_disc_plates.py (Johnson, Contact Mechanics, sec. 5.6). The penalty
factor (eps_N h / E*) is 1000 by default, so the penalty's compliance (about h / (39 a) of the
approach at factor 10, bench_disc_plates.py) is below 0.1%.

Meshes: the structured O-grid (mpfem.mesh.disc, unturned: a node on the load axis) at each
fineness, as Quad4 elements, and as Quad9 elements whose element size is the same
(mpfem.mesh.disc.structured_unit_disc_quad9: the Q4 lattice of twice the divisions, grouped in
2 x 2 blocks, twice the boundary nodes). Elements:
F-bar (the solver's, mpfem.element.quad_fbar; Quad9 with its dilatation projected onto
{1, xi, eta}) and plain full integration. Contact: the boundary nodes on the plates
("faceted") or the Gauss points of the smooth C1 curve through the boundary nodes ("smooth",
mpfem.contact.smooth); the forces go to the boundary nodes either way (not with the Q9 edge
shape functions).

Measured 2026-12-17 (2 shared cores; F / F_Hertz - 1; 0.2-11 s a run):

    element     contact   12       16       24       32       48
    Q4 F-bar    faceted   +9.79%   +1.81%   -7.71%  -13.48%   -1.62%
    Q4 plain    faceted  +21.14%  +12.07%   +1.19%   -5.42%   +1.29%
    Q4 F-bar    smooth   -12.73%   -3.86%   -3.86%   -7.32%   -2.10%
    Q4 plain    smooth    -5.46%   +3.90%   +3.50%   -0.50%   +1.49%
    Q9 F-bar    faceted  -26.62%  -31.05%  -11.13%   +0.16%   -3.33%
    Q9 plain    faceted   -6.13%  -12.05%  -11.02%   +0.86%   -1.86%
    Q9 F-bar    smooth   -22.25%  -24.81%   -3.24%   +1.83%   -2.27%
    Q9 plain    smooth    -3.59%   -7.06%   -1.86%   +3.49%   -2.36%

The Q9 F-bar with the mean dilatation (one volumetric mode per element, the Q9/P0 constraint)
gave -58.25% / -17.50% (smooth) and -61.49% / -22.16% (faceted) at 12 / 24: its two conformal
zero-energy modes (mpfem.element.quad_fbar) make it useless, and the projection onto {1, xi,
eta} removes them.

What it shows: (1) the contact patch (2a = 0.1 mm at this approach) is narrower than an element
up to fineness 20, and where it falls among the boundary nodes moves the force by several
percent on every element: no row converges monotonically, and every row scatters by 2-7% from
fineness 24 on; (2) the F-bar, which keeps from the in-plane dilatation only its projection,
is softer than the plain element while the patch lies inside one element (Q4 -12.7% against
-5.5%, Q9 -22% against -3.6% at fineness 12): in this compressible elastic contact the
dilatation under the load is far from constant or linear in the element; from fineness 24 on
the Q9 F-bar is within 3.3% with the smooth contact; (3) with faceted contact the Q9's corner
and mid-edge nodes take equal penalty forces where the element's consistent loads are
1 : 4 : 1, and it is 11% low at 24.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import brentq

from mpfem.assembly import internal_force_and_tangent, sparsity_pattern
from mpfem.contact import (
    ContactSettings,
    ContactState,
    PenaltyNormal,
    RigidPlane,
    contact_forces,
    segment_surface,
)
from mpfem.contact.boundary import boundary_corners
from mpfem.element import QuadState
from mpfem.element.types import QUAD4, QUAD9
from mpfem.material.laws import LinearHardening
from mpfem.mesh.disc import (
    divisions_for_fineness,
    structured_unit_disc,
    structured_unit_disc_quad9,
)
from mpfem.solver import newton_solve

E, NU, RADIUS = 120e3, 0.3, 1.0
CONTACT_MODULUS = E / (1.0 - NU**2)
ELASTIC = LinearHardening(youngs_modulus=E, poisson_ratio=NU, yield_stress=1e9, hardening_modulus=0)
APPROACH = 0.005 * 2.0 * RADIUS  # mm, total
INCREMENTS = 4


def hertz_force(approach: float) -> float:
    """The 2D Hertz force (N/mm) of a total approach (mm) of the disc between two plates."""

    def mismatch(force: float) -> float:
        a = np.sqrt(4.0 * force * RADIUS / (np.pi * CONTACT_MODULUS))
        return 2.0 * force / (np.pi * CONTACT_MODULUS) * (2.0 * np.log(4.0 * RADIUS / a) - 1.0)

    return brentq(lambda force: mismatch(force) - approach, 1e-6, 1e5)


def plate_force(kind: str, fineness: float, fbar: bool, surface: str, penalty: float) -> tuple:
    """(F N/mm, elements, boundary nodes) of one disc, element ``kind`` "Q4" or "Q9"."""
    m, k = divisions_for_fineness(fineness)
    if kind == "Q9":
        disc = structured_unit_disc_quad9(m, k)
        nodes, elements, loop = np.array(disc.nodes), np.array(disc.elements), disc.boundary
        element = QUAD9
    else:
        disc = structured_unit_disc(m, k)
        nodes, elements, loop = np.array(disc.nodes), np.array(disc.elements), disc.boundary
        element = QUAD4
    nodes = RADIUS * nodes
    n = len(loop)
    index = np.arange(n)
    segments = np.stack([loop, np.roll(loop, -1)], axis=1)
    boundary = segment_surface(
        len(nodes), segments, (index - 1) % n, (index + 1) % n, np.zeros(n, dtype=np.int64),
        np.array([0, n]), np.array([CONTACT_MODULUS]),
        corner=boundary_corners(nodes, segments, (index - 1) % n),
    )  # fmt: skip
    params = np.tile(ELASTIC.pack(), (len(elements), 1))
    pattern = sparsity_pattern(elements, len(nodes), element)
    settings = ContactSettings(normal=PenaltyNormal(stiffness_factor=penalty), surface=surface)
    axis = np.flatnonzero(np.abs(nodes[:, 0]) < 1e-9)
    centre = np.flatnonzero(np.hypot(nodes[:, 0], nodes[:, 1]) < 1e-9)
    fixed = np.concatenate([2 * axis, 2 * centre + 1])
    contact_state = ContactState.initial(boundary.n_segments, 2)
    state = QuadState.initial(len(elements), element.n_gauss)
    u = np.zeros(nodes.size)
    for step in range(1, INCREMENTS + 1):
        half = 0.5 * APPROACH * step / INCREMENTS
        planes = [
            RigidPlane("bottom", (0.0, -RADIUS + half), (0.0, 1.0)),
            RigidPlane("top", (0.0, RADIUS - half), (0.0, -1.0)),
        ]
        nodes_n = nodes + u.reshape(-1, 2)

        def residual(
            trial, state=state, contact_state=contact_state, nodes_n=nodes_n, planes=planes
        ):
            x = nodes + trial.reshape(-1, 2)
            f, stiffness, result = internal_force_and_tangent(
                x, nodes_n, elements, params, state, 1.0, pattern, fbar, element
            )
            contact = contact_forces(boundary, x, nodes_n, planes, settings, contact_state, 1.0)
            return (
                f - contact.force.ravel(),
                stiffness + contact.stiffness_matrix(),
                (result, contact),
            )

        solution = newton_solve(
            residual, u, fixed, np.zeros(fixed.size), step=step,
            reference_force=lambda r, aux: float(np.linalg.norm(aux[1].force)),
        )  # fmt: skip
        u = solution.displacement
        result, contact = solution.auxiliary
        state, contact_state = result.state, contact.next_state()
    force = 0.5 * float(np.abs(contact.plane_reactions[:, 1]).sum())
    return force, len(elements), n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fineness", type=float, nargs="+", default=[12, 16, 24, 32, 48])
    parser.add_argument("--penalty", type=float, default=1000.0, help="eps_N h / E*")
    args = parser.parse_args()
    reference = hertz_force(APPROACH)
    print(f"2D Hertz force at D = {APPROACH:g} mm: {reference:.3f} N/mm")
    print("element     contact  fineness  elements  boundary nodes   F (N/mm)   F / F_Hertz - 1")
    for kind in ("Q4", "Q9"):
        for fbar in (True, False):
            for surface in ("faceted", "smooth"):
                for fineness in args.fineness:
                    start = time.perf_counter()
                    force, count, boundary_nodes = plate_force(
                        kind, fineness, fbar, surface, args.penalty
                    )
                    name = f"{kind} {'F-bar' if fbar else 'plain'}"
                    print(
                        f"{name:11s} {surface:8s} {fineness:8g} {count:9d} {boundary_nodes:15d} "
                        f"{force:10.3f}   {force / reference - 1.0:+.2%}  "
                        f"({time.perf_counter() - start:.1f} s)",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
