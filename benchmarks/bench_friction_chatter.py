"""Chatter of the arctan friction in explicit runs: how often a contact's traction flips sign.

Run: ``python -u benchmarks/bench_friction_chatter.py [--steps N] [--friction MU]
[--law arctan|stick_slip]``
(from the repository root with the package importable, e.g. ``PYTHONPATH=.``; default 20000
steps, mu = 0.2).

The 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml (benchmarks/cu_scene.py:
cu-packings-2d copper, smooth wall, meshes turned by a quarter node spacing) at fineness 12 is
pressed by the explicit solver (one-point elements, no mass scaling) at 1000 mm/s for N steps,
once with each contact surface, with the arctan Coulomb law of the scene (slip velocity v_c = 1%
of the punch speed) between particles and on the punches. Every contact evaluation of the run
is kept (the solver's :func:`mpfem.compaction.die_contact.unchecked_contact_forces` is wrapped
here, read only); over the last WINDOW steps it counts, for the contact points active in two
consecutive steps (p > 0 in both), how many reverse the sign of their tangential traction, and
the distribution of |t_T| / (mu p).

Why: the arctan law acts as a viscous damper of coefficient (2 / pi) mu p L / v_c at small slip
rates. The central-difference update of a damper is stable only while c dt / m < 2 and free
of oscillation while c dt / m <= 1. On this compact the stable step is 9.3e-9 s, a boundary
node's mass 2.4e-10 t (median) and its tributary length 0.26 mm; with v_c = 10 mm/s, c dt / m
is 13 at p = 100 MPa and 38 at 300 MPa. A contact that should stick then sees its slip
velocity overshoot zero every step and its traction jump between +mu p and -mu p (a sliding
mode around zero slip): the mean force can still hold the contact, but the traction the
history and the fields report is noise, and the friction dissipation includes the oscillation's.

Measured 2026-12-17 (``python -u benchmarks/bench_friction_chatter.py``: fineness 12, mu = 0.2, 1000
mm/s, 20000 steps): faceted: 49.5% of the active body contact points and 77.2% of the punch contact
points reverse their traction every step, |t_T| / (mu p) median 0.99 and 0.98; smooth: 83.8% and
60.7%, median 0.99 and 0.98. Implicit runs solve the arctan law with the equilibrium and do not
chatter. With ``--law stick_slip`` (the penalty stick / slip law, whose stick is elastic) no point
reverses its traction on either surface (0.0%), median |t_T| / (mu p) 0.28 (faceted body), 0.33
(punch), 0.51 and 0.36 (smooth); with it the explicit run of bench_disc_rotation.py agrees with the
implicit one within 0.6% (``--stick-slip`` there). A cap that lets one step's friction impulse stop
at most half of a point's relative slip (tried, not kept) removes the reversals (below 1%) but makes
the friction a damper of effective v_c about 1500 mm/s at p = 300 MPa (median |t_T| / (mu p) 0.05 to
0.44) and leaves the turned compact's collective disc rotation of bench_disc_rotation.py (+2.4 to
+2.9 degrees; P 13% above implicit at rho 0.85, 8% below at 0.90): an explicit stick needs an
elastic stick (as the stick / slip law has) or a predictor-corrector, not a smaller traction.
"""

from __future__ import annotations

import argparse

import numpy as np
from cu_scene import cu_scene

import mpfem.compaction.die_contact as die_contact
import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder

WINDOW = 2000
FINENESS = 12.0
ROTATION = 0.25
SPEED = 1000.0


def chatter(
    surface: str, steps: int, friction: float, law: str = "arctan"
) -> dict[str, tuple[int, float, float]]:
    """{"body" | "punch": (active point-steps, flip fraction, median |t| / (mu p))} of one run
    over its last WINDOW steps."""
    kept = []
    original = die_contact.unchecked_contact_forces

    def keeping(*args, **kwargs):
        result = original(*args, **kwargs)
        kept.append(
            (
                result.body_pressure.copy(),
                result.body_traction.copy(),
                result.plane_pressure.copy(),
                result.plane_traction.copy(),
            )
        )
        return result

    scene = cu_scene(
        FINENESS,
        {"target_density": 0.96, "punch_speed": SPEED, "unload": False},
        {"kind": "explicit", "max_steps": steps},
        {"record_every": 10 * steps, "fields_every": 10 * steps},
        rotation=ROTATION,
        contact={"surface": surface, "friction_law": law},
        friction=friction,
    )
    die_contact.unchecked_contact_forces = keeping
    try:
        run_compaction(
            scene, packings.tetragonal(n=16, diameter=2.0, material="Cu"), MemoryRecorder(),
            progress=None,
        )  # fmt: skip
    finally:
        die_contact.unchecked_contact_forces = original
    rows = {}
    for name, (p_column, t_column) in (("body", (0, 1)), ("punch", (2, 3))):
        active = flips = 0
        ratios = []
        for before, after in zip(kept[-WINDOW - 1 : -1], kept[-WINDOW:], strict=True):
            p0, t0, p1, t1 = before[p_column], before[t_column], after[p_column], after[t_column]
            both = (p0 > 0.0) & (p1 > 0.0)
            active += int(both.sum())
            flips += int((both & (t0 * t1 < 0.0)).sum())
            ratios.append(np.abs(t1[both]) / (friction * p1[both]))
        ratio = np.concatenate(ratios) if ratios else np.empty(0)
        median = float(np.median(ratio)) if ratio.size else float("nan")
        rows[name] = (active, flips / max(active, 1), median)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--friction", type=float, default=0.2)
    parser.add_argument("--law", default="arctan", choices=("arctan", "stick_slip"))
    args = parser.parse_args()
    print(
        f"16-disc tetragonal Cu, fineness {FINENESS:g}, rotation {ROTATION:g}, explicit at "
        f"{SPEED:g} mm/s, mu {args.friction:g} ({args.law}), {args.steps} steps; last {WINDOW} "
        "steps"
    )
    print("surface  contact  active point-steps  sign flips  median |t|/(mu p)")
    for surface in ("faceted", "smooth"):
        rows = chatter(surface, args.steps, args.friction, args.law)
        for name, (active, fraction, median) in rows.items():
            print(f"{surface:>7}  {name:>7}  {active:18d}  {100 * fraction:9.1f}%  {median:17.2f}")


if __name__ == "__main__":
    main()
