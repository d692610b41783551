"""Energy balance and friction dissipation of a rearranging random packing, smooth against faceted.

Run: ``python -u benchmarks/bench_contact_energy.py [--solver explicit|implicit|both]
[--frictions 0.01 0.1] [--surfaces smooth faceted] [--fineness 5] [--true-strain S]
[--increment H] [--augmented] [--slip-velocity V] [--max-steps N] [--max-wall S] [-o OUT]``.

Presses the packing of the Ti-6Al-4V study's quick size (studies/ti64_hvc_2d/compute.py: 40
gravity-deposited Gaussian-sized discs, die 1 mm, seed 1, fineness 5, the punch on the paper's
displacement-time line, particle and punch friction mu, smooth walls) once per solver, friction
and contact surface. Explicit: the study's solver (F-bar, mass scaling to 2e-7 s), without the
end-of-loading quasi-static check (a short ``--true-strain`` run ends dynamic). Implicit: the
default controls, or punch increments of ``--increment`` mm (initial and largest), with
``--augmented`` the augmented Lagrangian; a run that fails (issue 17: the implicit solver may
stall in rearrangement) is reported up to its last converged increment, and so is a run
stopped after ``--max-wall`` s (default 300: the two shared cores).

Printed per run, from the last history row: final density; the ledger
(mpfem.compaction.measures.EnergyLedger) W_ext, W_int, E_kin, D_f, E_pen, D_num (N mm / mm);
D_f / W_ext; the closure |W_ext - (W_int + E_kin + D_f + E_pen + D_num)| / W_ext (the ledger's
D_f is a residual, so the closure is its balance error W_c - W_int - E_kin - D_num over W_ext);
and min D_f / W_ext over the history rows with W_ext >= 5% of its final value ("min").

Independent check of D_f (``direct``): the friction dissipation summed step by step as the work
of the tangential contact forces on the step's motion, -sum f_T,n+1 . dx. Each accepted step's
contact evaluation is repeated with every friction law set to frictionless (same nodes, same
history, same masters: the search does not depend on friction); f_T is the difference of the
two forces. On the smooth surface f_T . dx = w J t_T dg_T point by point (the force goes to
the nodes with the weights of the slip), so this is the work of the tangential tractions on
the slip. The ledger's D_f splits exactly into two parts (``friction`` and ``normal`` columns):
the trapezoidal friction work -sum 1/2 (f_T,n + f_T,n+1) . dx, and the normal residual
W_ext - sum 1/2 (f_N,n + f_N,n+1) . dx - E_pen (f_N = f_c - f_T), which is zero for a
conservative normal contact; it collects the penalty energy that changes without work
(penalty stiffness and integration length taken at t_n, a point changing master, contact
onset within a step). Two diagnostics besides: ``flip%``, the share of particle contact points
in contact in two steps running whose t_T changes sign between them (chatter of the friction
law); ``Su_n%`` (implicit only) 1/2 sum (f_c,n - f_int,n) . dx over W_ext, which is
1/2 sum S u_n . u_n+1 (S the stabilisation, u_n the previous increment: the implicit
equilibrium is f_c = f_int + S u), the part of the stabilisation's work the ledger's
D_num = sum 1/2 u . S u leaves out. All figures are per unit thickness.

Measured 2026-12-17 (2 shared cores; ``python -u benchmarks/bench_contact_energy.py --solver
explicit`` and ``--solver implicit --max-wall 150``; percentages of W_ext):

    solver   surface  mu   rho     W_ext    D_f/W  closure  min    direct  fric   normal flip
    explicit smooth   0.01 0.9318  123.1     3.90  0.000     3.90   3.90   3.90  -0.00   1.3
    explicit smooth   0.10 0.9318  134.3    16.71  0.001    16.71  26.43  16.73  -0.02  49.0
    explicit faceted  0.01 0.8915   88.84  -10.35  0.000   -40.00   5.97   5.96 -16.31
    explicit faceted  0.10 0.8915  113.2     9.27  0.001     9.27  23.38  14.96  -5.69

(rho: the box density of each surface's solid area, the smooth one inside the curves, hence
the offset.) Explicit, smooth: D_f >= 0 throughout, the normal residual is nil (the normal
contact is conservative) and the balance closes to 1e-5. Faceted: the old -10.4% at mu = 0.01
is the normal contact creating 16.3% of W_ext (nodes sliding over segment ends), not the
friction, which dissipates 6.0%. At mu = 0.1 the explicit friction chatters: half of the
contact points reverse t_T every step (1.3% at mu = 0.01); the arctan law's slope
mu p (2 / pi) / (v_c dt) makes the tangential force a dashpot far beyond the central
difference's stability limit, capped by mu p: the slip of step n sets the force that moves
step n+1, a forward-Euler dashpot, unstable for eta dt / m > 2. With this run's numbers (node
mass 6.6e-8 t after mass scaling, segment 0.042 mm, v_c = 1.29 mm/s, dt = 1.69e-7 s) eta dt / m
of a node (one segment length of both passes, the two bodies' reduced mass) is about 9 at
p = 870 MPa for mu = 0.1 and 0.9 for mu = 0.01. The ledger (trapezoidal, 16.7%) is the figure
consistent with the balance; the backward sum (26.4%) counts each step's traction on a slip
it reversed. Check (``--surfaces smooth --frictions 0.1 --slip-velocity 12.87``, ten times
v_c, the slope a tenth): flip 20.9%, direct 17.84% against the ledger's 16.30% (closure
0.000%, normal -0.02%), the gap 1.5 points instead of 9.7, D_f itself nearly unchanged.

Explicit with the penalty stick / slip law, the explicit solver's default since 2026-12-17
(``[contact] friction_law = "auto"``; the rows above are of the arctan law, the default then),
measured 2026-12-17, ``python -u benchmarks/bench_contact_energy.py --solver explicit`` (2
shared cores; before the penalty energy held the stick springs' energy, which is at most
mu^2 of the normal penalty energy, below 0.02% of W_ext here):

    solver   surface  mu   rho     W_ext    D_f/W  closure  min    direct  fric   normal flip
    explicit smooth   0.01 0.9318  125.4     3.88  0.000     3.88   3.89   3.89  -0.01    0.7
    explicit smooth   0.10 0.9318  146.3    11.91  0.000    11.91  11.93  11.93  -0.02    0.3
    explicit faceted  0.01 0.8915   90.09  -10.75  0.000   -52.58   5.72   5.71 -16.46    1.8
    explicit faceted  0.10 0.8915  109.3    11.14  0.000    11.14  17.32  17.20  -6.05    1.9

The friction no longer chatters (flip 0.3-1.9% against 49% with the arctan law at mu = 0.1),
so the step-by-step friction work (direct) and the ledger's trapezoidal one agree (11.93 against
11.93%, smooth, mu = 0.1; 26.43 against 16.73% with the arctan law). Smooth: D_f >= 0 at every
row and the balance closes to 1e-5 at both frictions. Faceted: the normal contact still creates
16.5% of W_ext at mu = 0.01, whatever the friction law.

Implicit, the default path since 2026-12-25 (backward Euler with automatic mass scaling),
measured 2026-12-25, ``python -u benchmarks/bench_contact_energy.py --solver implicit
--surfaces smooth --max-wall 2400`` (2 shared cores, beside four other runs):

    solver   surface  mu   rho     W_ext     D_f/W  clos%  min    direct  fric   normal flip  Su_n
    implicit smooth   0.01 0.9318  115.4     3.60  0.000   3.60   3.22   3.16   0.43    8.1  2.48
    implicit smooth   0.10 0.9318  145.3    12.44  0.000  12.44  12.43  12.25   0.19    4.9  0.29

Both runs reach the end of the loading (220 and 120 increments, 160.3 and 81.4 s): D_f >= 0 at
every row and the balance closes to below 0.0005% of W_ext, as explicit. The ledger's D_f is
within 0.6 points of the explicit stick / slip runs' (3.60 / 12.44 against 3.88 / 11.91%);
W_ext is 8.0% / 0.7% below theirs (115.4 / 145.3 against 125.4 / 146.3; the mu = 0.01 gap
is not examined), E_kin is 5e-4 of
W_ext, and backward Euler's numerical dissipation D_num is 4.10 / 0.60 N mm / mm (3.6% /
0.4% of W_ext), the share that makes the mu = 0.01 ledger close. The normal residual
(0.43 / 0.19% of W_ext) is the penalty energy that changes without work (see above). With
``[solver] step_limit = 0.07`` (then the working tree's default) the same runs gave D_f / W
3.61 / 12.70%, closure 0.000%, min 3.61 / 12.70% (200 and 111 increments). Before backward
Euler (rows below) no implicit run left the rearrangement.

Implicit (the quasi-static path then, default controls; 150 s per run, then stopped): no run
leaves the rearrangement.
Smooth mu = 0.01 / 0.1: travel 0.0149 / 0.0140 mm of 0.257 (rho 0.7406 / 0.7400, W_ext
1.03e-5 / 1.04e-5 N mm/mm, 185 / 168 increments); faceted 0.0377 mm then no convergence
(mu = 0.01, rho 0.7225) and 0.043 mm in 150 s (mu = 0.1); smooth with the augmented Lagrangian: no
convergence at 0.0110 mm. There D_f / W_ext is 3.3% / 12.3% (smooth), 3.1% / 4.7% (faceted),
all >= 0, but the closure is 41-46%: W_int is ~0 (the discs move rigidly), the punch work
goes into the stabilisation, and Su_n% (46.46, 42.26, 41.36, 43.83) is the closure error
(46.21, 41.36, 41.36, 43.83) to within 0.9% of W_ext: the ledger's D_num takes half of the
stabilisation work the trapezoidal W_c sees.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mpfem.compaction.explicit as explicit_module
import mpfem.compaction.increment as increment_module
from mpfem.compaction.measures import EnergyLedger
from mpfem.contact.settings import Frictionless
from mpfem.results.files import read_history
from mpfem.scene import ImplicitOptions, SolverSpec
from studies import common
from studies.ti64_hvc_2d import compute as study

COLUMNS = (
    "external_work",
    "internal_energy",
    "kinetic_energy",
    "friction_dissipation",
    "penalty_energy",
    "numerical_dissipation",
)
MIN_FROM = 0.05  # the history minimum of D_f / W_ext counts from W_ext >= 5% of its final value


class WallTimeExceeded(RuntimeError):
    """A run stopped at the benchmark's wall-time limit (``--max-wall``)."""


class DirectFriction:
    """Step-by-step friction work measured beside the ledger (see the module docstring).

    Installed over the solvers' ``evaluate_contacts`` and over ``EnergyLedger.advance``: every
    contact evaluation is remembered (the last few); when a step is committed, the evaluation
    whose force the ledger receives is repeated without friction.
    """

    def __init__(self) -> None:
        self.recent: list[tuple[tuple, object]] = []
        self.frictionless: dict[int, object] = {}
        self.reset()
        self._evaluate = explicit_module.evaluate_contacts
        self._advance = EnergyLedger.advance

    def reset(self) -> None:
        """Zero the sums (one run)."""
        self.direct = 0.0  # -sum f_T,n+1 . dx
        self.trapezoid = 0.0  # -sum 1/2 (f_T,n + f_T,n+1) . dx
        self.normal_work = 0.0  # sum 1/2 (f_N,n + f_N,n+1) . dx
        self.external = 0.0
        self.penalty = 0.0
        self.previous_tangential = None
        self.steps = 0
        self.unmatched = 0
        self.worst_step = 0.0  # most negative direct friction work of one step
        self.deadline = math.inf  # perf_counter time at which the run is stopped
        self.previous_traction = None  # (n_slaves, POINTS) t_T of the body points, last step
        self.pairs = 0  # body points in contact in two steps running
        self.flips = 0  # of which their t_T changed sign
        self.lagged = 0.0  # sum 1/2 (f_c,n - f_int,n) . dx: implicit, the stabilisation at t_n

    def _model_without_friction(self, model):
        key = id(model)
        if key not in self.frictionless:
            settings = dataclasses.replace(
                model.settings, particle_friction=Frictionless(), plane_friction=Frictionless()
            )
            self.frictionless[key] = dataclasses.replace(
                model, settings=settings, punch_friction=Frictionless()
            )
        return self.frictionless[key]

    def install(self) -> None:
        """Wrap the solvers' contact evaluation and the ledger's step."""
        owner = self

        def evaluate(model, nodes, nodes_n, height, states, dt, tangent):
            result = owner._evaluate(model, nodes, nodes_n, height, states, dt, tangent)
            owner.recent = [
                *owner.recent[-7:],
                ((model, nodes, nodes_n, height, states, dt), result),
            ]
            return result

        def advance(ledger, displacement, internal, contact, punch, travel, numerical, kinetic,
                    penalty):  # fmt: skip
            owner._step(displacement, contact, punch, travel, penalty)
            owner.lagged += 0.5 * float(np.sum((contact[0] - internal[0]) * displacement))
            return owner._advance(
                ledger, displacement, internal, contact, punch, travel, numerical, kinetic, penalty
            )

        explicit_module.evaluate_contacts = evaluate
        increment_module.evaluate_contacts = evaluate
        EnergyLedger.advance = advance

    def _step(self, displacement, contact, punch, travel, penalty) -> None:
        if time.perf_counter() > self.deadline:
            raise WallTimeExceeded(f"stopped after the --max-wall limit, step {self.steps}")
        match = [(call, result) for call, result in self.recent if result.force is contact[1]]
        self.recent = []
        self.external += 0.5 * (punch[0] + punch[1]) * travel
        self.penalty = penalty
        if not match:
            self.unmatched += 1
            self.previous_tangential = None
            self.previous_traction = None
            return
        (model, nodes, nodes_n, height, states, dt), evaluation = match[-1]
        contact_result = evaluation.result
        traction = np.where(contact_result.body_pressure > 0.0, contact_result.body_traction, 0.0)
        if self.previous_traction is not None:
            both = (traction != 0.0) & (self.previous_traction != 0.0)
            self.pairs += int(np.count_nonzero(both))
            self.flips += int(np.count_nonzero(both & (traction * self.previous_traction < 0.0)))
        self.previous_traction = traction
        plain = self._evaluate(self._model_without_friction(model), nodes, nodes_n, height,
                               states, dt, False)  # fmt: skip
        tangential = contact[1] - plain.force
        normal = plain.force
        previous = self.previous_tangential
        if previous is None:
            previous = np.zeros_like(tangential)
        step = -float(np.sum(tangential * displacement))
        self.direct += step
        self.worst_step = min(self.worst_step, step)
        self.trapezoid += -0.5 * float(np.sum((previous + tangential) * displacement))
        previous_normal = contact[0] - previous
        self.normal_work += 0.5 * float(np.sum((previous_normal + normal) * displacement))
        self.previous_tangential = tangential
        self.steps += 1

    @property
    def normal_residual(self) -> float:
        """W_ext - W_c,N - E_pen (N mm / mm)."""
        return self.external - self.normal_work - self.penalty


def scene_for(solver: str, friction: float, surface: str, args, height: float):
    """The study's quick scene at ``friction`` with ``surface`` and ``solver``."""
    size = dataclasses.replace(study.QUICK, fineness=args.fineness)
    if args.true_strain:
        size = dataclasses.replace(size, true_strain=args.true_strain)
    scene = study.scene_for(size, friction, height)
    contact = dataclasses.replace(
        scene.contact,
        surface=surface,
        augmented_lagrangian=bool(args.augmented),
        slip_velocity=args.slip_velocity,
    )
    scene = dataclasses.replace(scene, contact=contact)
    if solver == "explicit":  # the end-of-loading check refuses short (--true-strain) runs
        options = dataclasses.replace(scene.solver.options, quasi_static=False)
        scene = dataclasses.replace(scene, solver=SolverSpec(options=options))
    if solver == "implicit":
        options = ImplicitOptions(
            initial_increment=args.increment,
            max_increment=args.increment,
            max_steps=args.max_steps,
        )
        scene = dataclasses.replace(scene, solver=SolverSpec(options=options))
    return scene


def run_one(solver, friction, surface, args, packing, out: Path, probe: DirectFriction) -> dict:
    """One run; its figures (see the module docstring)."""
    scene = scene_for(solver, friction, surface, args, packing.die.height)
    folder = out / f"{solver}_{surface}_mu{friction:g}"
    probe.reset()
    start = time.perf_counter()
    probe.deadline = start + args.max_wall
    status = "completed"
    try:
        common.run_case(folder, scene, packing, progress=None)
    except Exception as error:  # a stalled implicit run: report what it reached
        status = f"failed: {type(error).__name__}: {str(error)[:160]}"
        if args.verbose:
            traceback.print_exc()
    wall = time.perf_counter() - start
    rows = [r for r in read_history(folder / "history.csv") if r["stage"] == "load"]
    values = {c: np.array([float(r[c]) for r in rows]) for c in COLUMNS}
    rho = float(rows[-1]["relative_density"])
    w_ext, w_int, e_kin, d_f, e_pen, d_num = (float(values[c][-1]) for c in COLUMNS)
    if not w_ext > 0.0:  # a run that failed before the punch did work: ratios are NaN
        w_ext = math.nan
    closure = abs(w_ext - (w_int + e_kin + d_f + e_pen + d_num)) / w_ext
    later = values["external_work"] >= MIN_FROM * w_ext
    ratio = values["friction_dissipation"][later] / values["external_work"][later]
    ratio = ratio if ratio.size else np.array([math.nan])
    return {
        "solver": solver,
        "surface": surface,
        "mu": friction,
        "rho": rho,
        "W_ext": w_ext,
        "W_int": w_int,
        "E_kin": e_kin,
        "D_f": d_f,
        "E_pen": e_pen,
        "D_num": d_num,
        "ratio": d_f / w_ext,
        "closure": closure,
        "min": float(ratio.min()),
        "direct": probe.direct / w_ext,
        "friction": probe.trapezoid / w_ext,
        "normal": probe.normal_residual / w_ext,
        "worst_step": probe.worst_step / w_ext,
        "unmatched": probe.unmatched,
        "flips": probe.flips / max(probe.pairs, 1),
        "lagged": probe.lagged / w_ext,
        "steps": probe.steps,
        "wall": wall,
        "status": status,
        "folder": str(folder),
    }


HEADER = (
    f"{'solver':8} {'surface':7} {'mu':>5} {'rho':>6} {'W_ext':>9} {'W_int':>9} {'E_kin':>9} "
    f"{'D_f':>10} {'E_pen':>9} {'D_num':>9} {'D_f/W%':>7} {'clos%':>6} {'min%':>7} "
    f"{'direct%':>7} {'fric%':>7} {'normal%':>7} {'flip%':>6} {'Su_n%':>6} "
    f"{'steps':>6} {'wall s':>7}"
)


def line(r: dict) -> str:
    """One row of the table."""
    return (
        f"{r['solver']:8} {r['surface']:7} {r['mu']:5.2f} {r['rho']:6.4f} {r['W_ext']:9.3e} "
        f"{r['W_int']:9.3e} {r['E_kin']:9.2e} {r['D_f']:10.3e} {r['E_pen']:9.2e} "
        f"{r['D_num']:9.2e} {100 * r['ratio']:7.2f} {100 * r['closure']:6.3f} "
        f"{100 * r['min']:7.2f} {100 * r['direct']:7.2f} {100 * r['friction']:7.2f} "
        f"{100 * r['normal']:7.2f} {100 * r['flips']:6.1f} "
        f"{100 * r['lagged']:6.2f} {r['steps']:6d} {r['wall']:7.1f}"
    )


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the cases; print the table; returns its rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solver", choices=("explicit", "implicit", "both"), default="both")
    parser.add_argument("--frictions", nargs="*", type=float, default=[0.01, 0.1])
    parser.add_argument("--surfaces", nargs="*", default=["smooth", "faceted"])
    parser.add_argument("--fineness", type=float, default=study.QUICK.fineness)
    parser.add_argument("--true-strain", type=float, default=0.0)
    parser.add_argument("--increment", type=float, default=0.0, help="implicit increment, mm")
    parser.add_argument("--augmented", action="store_true")
    parser.add_argument(
        "--slip-velocity", type=float, default=0.0, help="arctan v_c, mm/s (0: 1%% of the punch)"
    )
    parser.add_argument("--max-steps", type=int, default=0)
    parser.add_argument("--max-wall", type=float, default=300.0, help="s per run, then stop")
    parser.add_argument("--verbose", action="store_true")
    parser.add_argument("-o", "--output", help="run folders (default: a temporary folder)")
    args = parser.parse_args(argv)
    solvers = ("explicit", "implicit") if args.solver == "both" else (args.solver,)
    packing = study.build_packing(study.QUICK.discs, study.QUICK.width, study.QUICK.seed)
    probe = DirectFriction()
    probe.install()
    rows = []
    with tempfile.TemporaryDirectory() as temporary:
        out = Path(args.output or temporary)
        print(HEADER, flush=True)
        for solver in solvers:
            for surface in args.surfaces:
                for friction in args.frictions:
                    r = run_one(solver, friction, surface, args, packing, out, probe)
                    rows.append(r)
                    print(line(r), flush=True)
                    if r["status"] != "completed" or r["unmatched"]:
                        print(f"    {r['status']}; unmatched steps {r['unmatched']}", flush=True)
    print(
        "D_f/W%: ledger D_f over W_ext at the end; clos%: |W_ext - sum| / W_ext; min%: min of "
        f"D_f / W_ext over rows with W_ext >= {MIN_FROM:g} W_ext,final; direct%: -sum f_T,n+1 . "
        "dx; fric% + normal% = D_f/W% (trapezoidal friction work, normal residual); flip%: "
        "particle contact points whose t_T changes sign from one step to the next; Su_n%: "
        "implicit only, 1/2 sum (f_c,n - f_int,n) . dx = 1/2 sum S u_n . u_n+1"
    )
    if any(not math.isfinite(r["ratio"]) for r in rows):
        print("non-finite ratios: see the run folders")
    return rows


if __name__ == "__main__":
    main()
