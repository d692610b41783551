"""Direct against AMG-preconditioned Krylov solves of the implicit solver's tangents, by size.

Run: ``python benchmarks/bench_linear_solvers.py [--packings 1,16,64,256,1024]
[--discs 24,48,96,192,272,384] [--converge] [--plot FILE]``

Two families of backward-Euler tangents (the default implicit path: inertia with automatic mass
scaling, smooth contact, F-bar Q4), each the first Newton tangent of the first increment (h0 /
400) of a Cu compaction (cu-packings-2d material, mu = 0.2):

- ``--packings``: square lattices of N discs of 2 mm at fineness 12 (108 elements a disc), the
  multi-particle tangents, coupled only through contacts;
- ``--discs``: one disc at fineness F (0.75 F^2 elements), a single continuum body, what a
  part-scale model assembles.

Each tangent is solved by SuperLU (:func:`mpfem.compaction.increment.regular_direct_solve`: the
factorisation and one solve) and by pyamg smoothed aggregation with the rigid-body modes as
near-nullspace, preconditioning GMRES to the scene default ``krylov_tolerance`` 1e-10
(:func:`mpfem.compaction.increment.krylov_solver`: set-up and solve), best of two. Prints the
elements, dofs, the direct fill (nnz of L + U over nnz of K), both times with the residual they
reach, the GMRES iterations and the ratio, and the least-squares exponents b of time = a dofs^b
per family. ``--converge`` lets each first increment run to its end (the cost of all its Newton
iterations and cutbacks) and prints whether it converged, with its iterations and wall time.
``--plot FILE`` draws time against elements for both solvers and families.

Measured (2026-12-25, alone on this 2-core machine; two runs, the second in brackets where it
differed by more than 10%): packings of 1 / 16 / 64 / 256 / 1024 discs (108-110,592 elements,
fill 2.86 at every size): direct 0.001 / 0.011 / 0.038 (0.042) / 0.163 / 0.651 s, AMG-GMRES
0.012 / 0.045 / 0.140 / 0.511 (0.439) / 2.130 s in 16-17 iterations, 2.7-3.7 times the direct
time from 64 discs on; one disc at fineness 24 / 48 / 96 / 192 / 272 / 384 (432-115,248
elements, fill 4.3-10.9): direct 0.002 (0.003) / 0.009 (0.013) / 0.077 (0.102) / 0.489 / 1.153
/ 2.473 s, AMG-GMRES 0.014 (0.018) / 0.038 (0.052) / 0.139 (0.176) / 0.679 / 1.296 (1.156) /
2.574 (2.942) s in 19-30 iterations: 1.4 times the direct time at 58,018 dofs, 0.99-1.27 times
at 117,040 and 231,282. ``--converge``
on the 1024-disc compact (one numba thread, the machine shared): converged, 14 iterations after
4 cutbacks, 94 solves, 369.6 s.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pyamg
import scipy.sparse.linalg as spla
from cu_scene import cu_scene

import packings
from mpfem.compaction import CompactionError, implicit, increment, run_compaction
from mpfem.mesh import mesh_packing, multibody
from mpfem.results import MemoryRecorder

MAX_SCENE_FINENESS = 200.0


class Captured(Exception):
    """Raised by the spy once it holds the first tangent (the increment is not finished)."""


def first_tangent(packing: packings.Packing, fineness: float, converge: bool) -> dict:
    """The first Newton tangent, its right-hand side and the free nodes' start coordinates of
    the first increment; with ``converge`` also how that increment ended."""
    held: dict = {}
    solve_increment, direct = implicit.solve_increment, increment.regular_direct_solve

    def spy_increment(model, nodes_n, *args, **kwargs):
        held.setdefault("nodes", nodes_n.copy())
        held.setdefault("fixed", np.asarray(model.symmetry_dofs))
        return solve_increment(model, nodes_n, *args, **kwargs)

    def spy_direct(matrix, rhs):
        if "matrix" not in held:
            held["matrix"], held["rhs"] = matrix.copy(), rhs.copy()
            if not converge:
                raise Captured
        held["solves"] = held.get("solves", 0) + 1
        return direct(matrix, rhs)

    scene = cu_scene(
        min(fineness, MAX_SCENE_FINENESS),
        {"target_density": 0.95, "punch_speed": 1.0, "unload": False},
        {"kind": "implicit", "max_steps": 1, "linear_solver": "direct"},
        contact={"surface": "smooth"},
    )
    if fineness > MAX_SCENE_FINENESS:
        # scenes and the mesher cap particle meshes at fineness 200 (30,000 elements a disc);
        # the continuum family charts one body up to 1e5 elements, so its mesh is set past
        # both checks (the O-grid itself has no such limit)
        object.__setattr__(scene.mesh, "fineness", fineness)
        multibody.FINENESS_RANGE = (multibody.FINENESS_RANGE[0], fineness)
    implicit.solve_increment, increment.regular_direct_solve = spy_increment, spy_direct
    start = time.perf_counter()
    try:
        summary = run_compaction(scene, packing, MemoryRecorder(), progress=None)
        held["outcome"] = (
            f"converged: {summary['statistics']['iterations']} iterations, "
            f"{summary['statistics']['cutbacks']} cutbacks, {held['solves']} solves"
        )
    except Captured:
        pass
    except CompactionError as error:
        held["outcome"] = f"failed: {str(error).split(';')[0]}"
    finally:
        implicit.solve_increment, increment.regular_direct_solve = solve_increment, direct
    held["increment_s"] = time.perf_counter() - start
    return held


def best_of(count: int, solve) -> tuple[float, np.ndarray]:
    """(least wall time s, solution) of ``count`` calls."""
    best, x = math.inf, None
    for _ in range(count):
        start = time.perf_counter()
        x = solve()
        best = min(best, time.perf_counter() - start)
    return best, x


def compare(held: dict, tolerance: float = 1e-10) -> dict:
    """Direct and Krylov times (s), residuals, fill and iterations on the captured tangent."""
    a, b = held["matrix"].tocsc(), held["rhs"]
    norm = float(np.linalg.norm(b))
    t_direct, x = best_of(2, lambda: increment.regular_direct_solve(a, b))
    factors = spla.splu(a, **increment.REGULAR_ORDERING)
    free = np.setdiff1d(np.arange(held["nodes"].size), held["fixed"])
    modes = increment.rigid_body_modes(held["nodes"])[free]
    solve = increment.krylov_solver(tolerance, modes)
    t_krylov, y = best_of(2, lambda: solve(a, b))
    iterations = []
    hierarchy = pyamg.smoothed_aggregation_solver(
        a.tocsr(), B=modes, strength=increment.KRYLOV_STRENGTH
    )
    spla.gmres(
        a.tocsr(), b, M=hierarchy.aspreconditioner(), rtol=tolerance, restart=50, maxiter=20,
        callback=iterations.append, callback_type="pr_norm",
    )  # fmt: skip
    return {
        "dofs": a.shape[0],
        "fill": (factors.L.nnz + factors.U.nnz) / a.nnz,
        "direct_s": t_direct,
        "direct_residual": float(np.linalg.norm(a @ x - b)) / norm,
        "krylov_s": t_krylov,
        "krylov_residual": float(np.linalg.norm(a @ y - b)) / norm
        if np.all(np.isfinite(y))
        else np.nan,
        "krylov_iterations": len(iterations),
    }


def exponent(dofs: list[int], times: list[float]) -> float:
    """b of the least-squares fit time = a dofs^b (NaN with fewer than two sizes)."""
    if len(dofs) < 2:
        return math.nan
    return float(np.polyfit(np.log(dofs), np.log(times), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", default="1,16,64,256,1024")
    parser.add_argument("--discs", default="24,48,96,192,272,384")
    parser.add_argument("--converge", action="store_true")
    parser.add_argument("--plot")
    args = parser.parse_args()
    cases = [("packing", int(n), 12.0) for n in args.packings.split(",") if n]
    cases += [("disc", 1, float(f)) for f in args.discs.split(",") if f]
    rows = []
    header = (
        f"{'family':8} {'N':>5} {'fineness':>8} {'elements':>9} {'dofs':>8} {'fill':>5} "
        f"{'direct s':>9} {'krylov s':>9} {'its':>4} {'krylov/direct':>13} "
        f"{'res direct':>10} {'res krylov':>10}  first increment"
    )
    print(header, flush=True)
    for family, n, fineness in cases:
        packing = packings.tetragonal(n=n, diameter=2.0, material="Cu")
        held = first_tangent(packing, fineness, args.converge)
        result = compare(held)
        elements = len(mesh_packing(packing, fineness=fineness).elements)
        row = {"family": family, "n": n, "fineness": fineness, "elements": elements, **result}
        rows.append(row)
        outcome = held.get("outcome", "not run to its end")
        print(
            f"{family:8} {n:5d} {fineness:8g} {elements:9d} {result['dofs']:8d} "
            f"{result['fill']:5.2f} {result['direct_s']:9.3f} {result['krylov_s']:9.3f} "
            f"{result['krylov_iterations']:4d} {result['krylov_s'] / result['direct_s']:13.2f} "
            f"{result['direct_residual']:10.1e} {result['krylov_residual']:10.1e}  {outcome}"
            f" ({held['increment_s']:.1f} s)",
            flush=True,
        )
    for family in ("packing", "disc"):
        chosen = [r for r in rows if r["family"] == family]
        dofs = [r["dofs"] for r in chosen]
        print(
            f"{family}: time ~ dofs^b, direct b = "
            f"{exponent(dofs, [r['direct_s'] for r in chosen]):.2f}, krylov b = "
            f"{exponent(dofs, [r['krylov_s'] for r in chosen]):.2f}"
        )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.5))
        for family, marker in (("packing", "o"), ("disc", "s")):
            chosen = [r for r in rows if r["family"] == family]
            if not chosen:
                continue
            e = [r["elements"] for r in chosen]
            ax.loglog(e, [r["direct_s"] for r in chosen], marker + "-", label=f"{family}: direct")
            ax.loglog(
                e, [r["krylov_s"] for r in chosen], marker + "--", label=f"{family}: AMG-GMRES"
            )
        ax.set_xlabel("elements")
        ax.set_ylabel("one tangent solve (s)")
        ax.set_title("backward-Euler tangent, first increment")
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
