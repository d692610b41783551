"""A single disc between two rigid plates (the die's punches), implicit, smooth contact.

The fast versions of benchmarks/bench_disc_plates.py (its module docstring derives the 2D
Hertz approach used here). The disc: radius 1 mm, in a die 4 mm wide and 2 mm high (no side
wall contact), mesh rotation 0 (a boundary node on the load axis) or 0.5 (a segment's middle on
it); both orientations are mirror-symmetric about the load axis, so the frictionless disc has
no torque and does not turn (a frictionless disc of another orientation turns to one of these
two, held by nothing but the stabilisation).

Issue 16's acceptance: the elastic force within 5% of the 2D Hertz solution at an approach of
0.5% of the diameter at fineness 24, and the elastoplastic disc at half height within 2% of a
converged reference at fineness 12. The Hertz point holds for the Quad9 at fineness 24 (its
contact on the elements' parabolic edges) and for the Quad4 at 48; the Quad4 at 24 with the
penalty fails (measured numbers in the xfail tests below).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import packings
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.model import build_model
from mpfem.compaction.run import run_model
from mpfem.results import MemoryRecorder
from mpfem.scene import build_scene, paper_material

RADIUS = 1.0  # mm
DIE_WIDTH = 4.0  # mm
ELASTIC = {"law": "linear", "E": 120000.0, "nu": 0.3, "sigma_y": 1.0e6, "H": 0.0, "density": 8.96}
E_STAR = ELASTIC["E"] / (1 - ELASTIC["nu"] ** 2)
APPROACH = 0.01  # mm: 0.5% of the diameter
COPPER = paper_material("cu-packings-2d", "Cu", label="disc")


def hertz_force(approach: float) -> float:
    """F (N/mm) with approach = (2 F / (pi E*)) (2 ln(4 R / a) - 1), a = sqrt(4 F R / (pi E*)):
    the change of the diameter of a disc between two rigid frictionless plates (linear, a <<
    R; derived in benchmarks/bench_disc_plates.py)."""

    def excess(force):
        a = math.sqrt(4 * force * RADIUS / (math.pi * E_STAR))
        return 2 * force / (math.pi * E_STAR) * (2 * math.log(4 * RADIUS / a) - 1) - approach

    return brentq(excess, 1e-9, E_STAR, xtol=1e-14, rtol=1e-14)


def press(fineness, rotation, material, friction, travel, increment, augmented=False, order=1):
    """History rows of the disc pressed by ``travel`` mm (increments <= ``increment`` mm) on
    a mesh of element ``order`` (1 Quad4, 2 Quad9)."""
    scene = build_scene(
        "unused.json",
        {"disc": material},
        contact={
            "friction": friction,
            "wall_friction": 0.0,
            "surface": "smooth",
            "augmented_lagrangian": augmented,
        },
        mesh={"fineness": fineness, "rotation": rotation, "order": order},
        loading={"punch_displacement": travel, "punch_speed": 1.0, "unload": False},
        solver={"kind": "implicit", "initial_increment": increment, "max_increment": increment},
        output={"record_every": 1, "fields_every": 100000},
    )
    die = packings.Die(width=DIE_WIDTH, height=2 * RADIUS)
    packing = packings.Packing(die, [[0.5 * DIE_WIDTH, RADIUS]], [RADIUS], ["disc"]).validate()
    model = build_model(scene, packing)
    program = LoadingProgram.from_scene(
        scene, model.initial_height, model.solid_area, model.width, model.nominal_speed
    )
    recorder = MemoryRecorder()
    _, status, _ = run_model(model, program, scene.solver.options, recorder, fields_every=10**6)
    assert status == "completed"
    assert all(row["wall_force_N_per_mm"] == 0.0 for row in recorder.rows)
    return recorder.rows


def elastic_force(fineness, rotation, augmented, order=1):
    """Mean punch reaction (N/mm) of the elastic disc at the approach APPROACH."""
    last = press(fineness, rotation, ELASTIC, 0.0, APPROACH, APPROACH / 4, augmented, order)[-1]
    return 0.5 * (last["punch_pressure_MPa"] + last["bottom_pressure_MPa"]) * DIE_WIDTH


@pytest.mark.parametrize("rotation", [0.0, 0.5])
def test_elastic_disc_augmented_fineness_48_within_5_percent_of_hertz(rotation):
    """With the penalty's compliance removed (augmented Lagrangian, penetration < 1e-3 element
    sizes) the smooth contact at fineness 48 (boundary segments 63 um, contact half-width a =
    51 um) is within the issue's 5% of the analytic 2D Hertz force at both orientations
    (measured -2.5% at rotation 0, +0.4% at 0.5; at fineness 96: +0.05% and -1.9%, the FE
    converging on Hertz, what remains being the finite-strain effect of a / R = 0.05)."""
    force = elastic_force(48, rotation, augmented=True)
    assert abs(force / hertz_force(APPROACH) - 1) < 0.05


@pytest.mark.parametrize("augmented", [False, True], ids=["penalty", "augmented"])
@pytest.mark.parametrize("rotation", [0.0, 0.5])
def test_elastic_quad9_fineness_24_within_5_percent_of_hertz(rotation, augmented):
    """Issue 16's Hertz point with curved elements: the F-bar Quad9 at fineness 24 (``[mesh]
    order = 2``, 96 boundary nodes; the contact on the elements' parabolic edges) is within
    the issue's 5% of the analytic 2D Hertz force at both orientations, with the penalty
    (factor 10) and with its compliance removed (augmented Lagrangian). Measured: penalty
    -4.20% (rotation 0) and -4.24% (0.5), augmented -3.69% and -3.36%; what is left is the
    discretisation where the contact patch (2 a = 100 um) spans one element (131 um). With the
    Catmull-Rom curve through the same nodes instead of the edges the Quad9 gave -6.05% (both
    rotations) and -4.85% / -4.38%; the Quad4 of the same size, augmented, -4.93% / +5.20%."""
    force = elastic_force(24, rotation, augmented=augmented, order=2)
    assert abs(force / hertz_force(APPROACH) - 1) < 0.05


@pytest.mark.parametrize(
    "rotation",
    [
        pytest.param(
            0.0,
            marks=pytest.mark.xfail(
                strict=True, reason="-7.7% at 24 with a node on the load axis (2 Gauss points)"
            ),
        ),
        0.5,
    ],
)
def test_elastic_disc_fineness_24_within_5_percent_of_hertz(rotation):
    """Issue 16's acceptance: smooth contact (penalty factor 10), fineness 24, force within 5%
    of 2D Hertz. Measured with 2 Gauss points per segment: -7.7% (rotation 0, a node on the
    load axis) and +1.6% (rotation 0.5, a segment's middle there); with 4 points -11.7% and
    +6.7%. Two causes: the penalty's compliance, a penetration p0 h / (10 E*) per contact,
    about h / (39 a) of the approach D (h = 131 um boundary segments, a = 51 um: 7%); and the
    contact patch (2 a = 100 um) narrower than one segment, so the force depends on where the
    patch sits on the cubic segments. The F-bar Quad9 of the same size (``[mesh] order = 2``)
    gives -6.05% at both rotations (-4.85% and -4.38% with the augmented Lagrangian); at
    fineness 12 / 14 / 16 / 18 / 20 (rotation 0) -24.8 / +8.1 / -27.1 / +2.8 / -14.7%: its
    projected dilatation softens it while the patch lies inside one element
    (benchmarks/bench_disc_element.py), and at rotation 0.5 Newton stalls at fineness 14 and
    16 (relative residual ~3e-3; not examined; those Quad9 figures are from the Catmull-Rom
    curve through its nodes, before the contact took the element edges)."""
    force = elastic_force(24, rotation, augmented=False)
    assert abs(force / hertz_force(APPROACH) - 1) < 0.05


# The converged reference of the elastoplastic disc: the smooth run at fineness 48, mu = 0.2,
# rotation 0, of ``PYTHONPATH=. python benchmarks/bench_disc_plates.py plastic --fineness 8 12
# 16 24 32 48``: the top punch force (N/mm) at cavity heights HEIGHTS (fractions of the
# diameter) and the punch work to half height (N mm/mm). How converged: fineness 32 differs
# from it by +4.5 / -0.2 / +1.1 / -1.5 / -3.1% in the forces (the steps below) and by -0.7% in
# the work; faceted 48 by +1.1 / +0.1 / -3.6 / -0.3 / -1.3% and -0.02%.
HEIGHTS = (0.9, 0.8, 0.7, 0.6, 0.5)
REFERENCE_FORCES = (392.06, 589.90, 860.78, 1231.02, 1788.13)
REFERENCE_WORK = 796.26
PLASTIC_INCREMENT = 0.02  # mm, as the benchmark


def plastic_run(fineness, order=1):
    """(forces at HEIGHTS, punch work to half height) of the Cu disc flattened to half its
    height between plates with mu = 0.2, smooth contact, rotation 0, elements of ``order``."""
    rows = press(fineness, 0.0, COPPER, 0.2, RADIUS, PLASTIC_INCREMENT, order=order)
    height = [row["cavity_height_mm"] for row in rows]
    travel = [row["punch_displacement_mm"] for row in rows]
    top = [row["punch_pressure_MPa"] * DIE_WIDTH for row in rows]
    forces = [float(np.interp(h * 2 * RADIUS, height[::-1], top[::-1])) for h in HEIGHTS]
    work = float(np.trapezoid(top, travel))
    return forces, work


def test_plastic_disc_work_to_half_height_fineness_24_within_2_percent():
    """The punch work to half height (the integral of the force, which averages out the steps
    of the force) at fineness 24 is within the issue's 2% of the fineness-48 reference
    (measured -1.3%; it rises monotonically with the fineness: -7.8, -3.4, -1.8, -1.3, -0.7%
    at 8, 12, 16, 24, 32)."""
    _, work = plastic_run(24)
    assert abs(work / REFERENCE_WORK - 1) < 0.02


@pytest.mark.xfail(strict=True, reason="the force rises in steps as nodes reach the plates")
def test_plastic_disc_fineness_12_within_2_percent_of_reference():
    """Issue 16's acceptance: the elastoplastic disc at fineness 12 within 2% of the converged
    reference, here at every height on the way to half height and in the work. Measured:
    -7.9 / -4.1 / +4.4 / -9.4 / +1.6% at heights 0.9 ... 0.5 D, work -3.4%. The force rises in
    steps of about 10% (fineness 24) as the contact edge passes each boundary node: the
    segment next to the edge lies almost flat when its outer node reaches the plate, and the
    Catmull-Rom curve through the kink between the flattened face and the free surface dips
    below its nodes, so the segment's Gauss points engage together; the faceted surface steps
    alike (the values at half height match by chance of the step's phase). Quad9 elements of
    the same size (``[mesh] order = 2``, 48 boundary nodes) at fineness 12: +7.4 / -6.4 / +0.9
    / +1.6 / -0.3%, work -1.0%; the Q9 at 24: +3.8 / +0.4 / -1.0 / -0.4 / -2.0%, work +0.04%;
    at 48: +4.0 / -0.2 / 0.0 / +0.1 / -0.1%, work +0.99%. Against the Q9 at 48 the Q9 at 12 is
    +3.3 / -6.2 / +0.9 / +1.5 / -0.3%, work -2.0%, and the Q9 at 24 within 2% everywhere, so
    the Q4 reference at 0.9 D (4% below both Q9 runs) carries a step of its own. Those Q9 runs
    had the Catmull-Rom curve through their nodes; with the contact on the elements' parabolic
    edges (now the Quad9 contact) the forces are 393.2 / 589.6 / 876.5 / 1234.3 / 1796.8 N/mm
    at fineness 12, 404.9 / 587.4 / 857.0 / 1227.3 / 1747.2 at 24 and 406.1 / 590.3 / 852.1 /
    1231.6 / 1791.3 at 48 (works -1.14 / -0.01 / +0.98% off the reference): against the Q9 at
    48 the Q9 at 12 is -3.2 / -0.1 / +2.9 / +0.2 / +0.3%, work -2.1%, so the point fails at
    0.9 and 0.7 D there too (and the Q9 at 24 is -2.5% at 0.5 D, a step near half height).
    Re-measured on the backward-Euler default (2026-12-25, ``plastic_run(F, order=2)`` above):
    Q9 48 406.0 / 591.0 / 855.8 / 1234.9 / 1790.9 N/mm;
    against it Q9 12 is -3.10 / -0.15 / +2.59 / +0.03 / +0.44%, Q9 16 +0.12 / +0.10 / +0.27 /
    -2.03 / -0.75%, Q9 24 -0.10 / -0.56 / +0.49 / -0.46 / +0.24% (the 0.5 D step of 24 is
    gone). Four Gauss points per contact segment instead of two (``POINTS`` of
    mpfem.contact.smooth, each fineness against its own 48) take the 0.9 D error of Q9 12 to
    +1.04% but leave 0.7 D at +3.02% (and give -3.08% at 0.6 D on Q9 16), so the step does
    not come from the contact's integration."""
    forces, work = plastic_run(12)
    worst = max(abs(f / r - 1) for f, r in zip(forces, REFERENCE_FORCES, strict=True))
    assert worst < 0.02
    assert abs(work / REFERENCE_WORK - 1) < 0.02
