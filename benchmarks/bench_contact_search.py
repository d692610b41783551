"""Cost of the contact search (and of the full contact evaluation) vs the number of particles.

Square lattices of N discs (d = 1 mm, fineness 10, 20 boundary nodes each), centres drawn together
by 3% (polygon overlap ~0.018 mm) with
jittered nodes, so every neighbour pair touches, inside the die planes. Prints per-call wall
times of find_masters (broad + narrow phase) and contact_forces (search + forces + tangent),
and the exponent of a least-squares power-law fit, time ~ N^k.

    python benchmarks/bench_contact_search.py [N ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from mpfem.contact import (
    ContactSettings,
    ContactState,
    contact_boundary,
    contact_forces,
    die_planes,
    find_masters,
    tributary_lengths,
)
from mpfem.material import LinearHardening
from mpfem.mesh import mesh_packing
from packings import lattice

LAW = LinearHardening(
    youngs_modulus=1000.0, poisson_ratio=0.3, yield_stress=1e6, hardening_modulus=0.0
)


def best_time(function, repeats):
    """Smallest wall time of ``repeats`` calls, s."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def measure(n):
    """(search time, full contact time, active slaves) for an N-disc lattice."""
    rows = round(float(np.sqrt(n)))
    packing = lattice.tetragonal(rows=rows, columns=n // rows)
    mesh = mesh_packing(packing, fineness=10)
    boundary = contact_boundary(mesh, {m: LAW for m in mesh.materials})
    rng = np.random.default_rng(0)
    centres = mesh.body_centres[mesh.node_body]
    nodes = mesh.nodes - 0.03 * centres + 1e-3 * rng.standard_normal(mesh.nodes.shape)
    width, height = 0.97 * packing.die.width, 0.97 * packing.die.height
    planes = die_planes(width, height)
    settings = ContactSettings()
    lengths = tributary_lengths(boundary, mesh.nodes)
    zeros = np.zeros(boundary.n_segments)
    state = ContactState.initial(boundary.n_segments, len(planes))
    master, _, _ = find_masters(boundary, nodes, lengths, zeros, settings)
    repeats = max(3, 2000 // n)
    search = best_time(lambda: find_masters(boundary, nodes, lengths, zeros, settings), repeats)
    full = best_time(
        lambda: contact_forces(boundary, nodes, mesh.nodes, planes, settings, state, 1.0), repeats
    )
    return packing.n_particles, search, full, int(np.count_nonzero(master >= 0))


def main(sizes):
    measure(16)  # compile / load the numba caches
    rows = [measure(n) for n in sizes]
    print(f"{'N':>6} {'active':>7} {'search ms':>10} {'us/particle':>12} {'full ms':>9}")
    for n, search, full, active in rows:
        print(f"{n:6d} {active:7d} {1e3 * search:10.3f} {1e6 * search / n:12.2f} {1e3 * full:9.3f}")
    n = np.array([r[0] for r in rows], dtype=float)
    for label, column in (("search", 1), ("full contact", 2)):
        slope = np.polyfit(np.log(n), np.log([r[column] for r in rows]), 1)[0]
        print(f"fitted exponent ({label}): time ~ N^{slope:.3f}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [100, 200, 500, 1000, 2000])
