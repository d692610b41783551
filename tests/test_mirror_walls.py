"""Half discs on mirror walls: the packing, the half-disc mesh and the symmetry condition."""

import json

import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.compaction.model import build_model
from mpfem.mesh import mesh_packing
from mpfem.mesh.disc import MeshParameterError, half_unit_disc, structured_unit_disc
from mpfem.mesh.topology import quad_signed_areas
from mpfem.results import MemoryRecorder
from mpfem.scene import Scene, SceneError
from packings.io import dumps, from_dict
from packings.model import Die, Packing, PackingError

DIAMETER = 2.0


def _sorted_rows(points: np.ndarray) -> np.ndarray:
    """Points sorted by x, then y (keys rounded to 1e-12, so round-off does not reorder)."""
    keys = np.round(points, 12) + 0.0  # + 0.0 turns -0.0 into 0.0
    return points[np.lexsort((keys[:, 1], keys[:, 0]))]


@pytest.mark.parametrize("divisions", [(2, 1), (4, 2), (6, 3), (10, 5)])
def test_half_mesh_is_the_half_of_the_disc_mesh(divisions):
    """The half-disc mesh has exactly the full O-grid's nodes with x >= 0 (to 1e-15) and half
    its area (1e-14); its quads are counter-clockwise, its boundary loop runs along element
    edges that belong to one element each, and its cut nodes have x = 0 exactly."""
    half, full = half_unit_disc(*divisions), structured_unit_disc(*divisions)
    kept = full.nodes[full.nodes[:, 0] > -1e-12]
    assert np.abs(_sorted_rows(half.nodes) - _sorted_rows(kept)).max() < 1e-15
    areas = quad_signed_areas(half.nodes, half.elements)
    full_area = quad_signed_areas(full.nodes, full.elements).sum()
    assert areas.min() > 0.0 and areas.sum() == pytest.approx(0.5 * full_area, rel=1e-14)
    edges = np.sort(np.concatenate([half.elements[:, [a, (a + 1) % 4]] for a in range(4)]), 1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    free_edges = {tuple(e) for e, c in zip(np.unique(edges, axis=0), counts, strict=True) if c == 1}
    loop = np.sort(np.stack([half.boundary, np.roll(half.boundary, -1)], axis=1), axis=1)
    assert {tuple(e) for e in loop} == free_edges and len(loop) == len(free_edges)
    x, y = half.nodes[half.boundary].T
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.0  # counter-clockwise
    on_cut = np.abs(half.nodes[:, 0]) < 1e-9
    assert np.all(half.nodes[on_cut, 0] == 0.0) and on_cut.sum() == 2 * divisions[0] + 1


def test_half_mesh_needs_even_divisions():
    """An odd core division count has no node line on the diameter: refused, named."""
    with pytest.raises(MeshParameterError, match="even number of core divisions"):
        half_unit_disc(5, 3)


def test_mirror_hcp_packing():
    """4 rows of 5 between mirror walls: 22 particles, the odd rows' end discs cut (+1 on the
    left wall, -1 on the right), relative density 20 (pi/4) / (5 (1 + 3 sqrt(3)/2)) (1e-14),
    every row holding five disc areas."""
    p = packings.hcp_mirror(4, 5, DIAMETER).validate()
    sides = p.cut_sides()
    assert p.n_particles == 22 and sides.tolist().count(1) == 2 and sides.tolist().count(-1) == 2
    assert np.all(p.centres[sides == 1, 0] == 0.0) and np.all(p.centres[sides == -1, 0] == 10.0)
    expected = 20 * np.pi / 4 / (5 * (1 + 3 * np.sqrt(3) / 2))
    assert p.relative_density() == pytest.approx(expected, rel=1e-14)
    assert p.coordination_numbers().min() >= 2


def test_mirror_walls_validation_and_file():
    """A disc 1% of its radius off a mirror wall crosses it and is refused, with a hint; the
    flag survives the packing file; a box-fitted file has no mirror key (unchanged format);
    unknown die keys and a non-boolean flag are refused."""
    p = packings.hcp_mirror(2, 2, DIAMETER)
    centres = p.centres.copy()
    centres[p.cut_sides() == 1, 0] = 0.01
    with pytest.raises(PackingError, match="centre on the wall"):
        Packing(p.die, centres, p.radii, p.material).validate()
    back = from_dict(json.loads(dumps(p)))
    assert back.die.mirror_walls and np.array_equal(back.cut_sides(), p.cut_sides())
    assert "mirror_walls" not in json.loads(dumps(packings.hcp(20, DIAMETER)))["die"]
    data = json.loads(dumps(p))
    data["die"]["mirror"] = True
    with pytest.raises(PackingError, match="unknown key"):
        from_dict(data)
    data = json.loads(dumps(p))
    data["die"]["mirror_walls"] = 1
    with pytest.raises(PackingError, match="true or false"):
        from_dict(data)


def test_mesh_of_a_mirror_packing():
    """Halves are meshed as halves: body_cut follows the packing, the left-wall half and the
    right-wall half are mirror images about their centres (node sets equal to 1e-15), the cut
    faces lie on the walls, and the measure of a half is pi R^2 / 2. Turned, gmsh and odd-m
    meshes are refused."""
    p = packings.hcp_mirror(2, 2, DIAMETER)
    mesh = mesh_packing(p, fineness=12)
    assert np.array_equal(mesh.body_cut, p.cut_sides())
    left, right = np.flatnonzero(p.cut_sides() == 1)[0], np.flatnonzero(p.cut_sides() == -1)[0]
    a = mesh.nodes[mesh.body_nodes(left)] - p.centres[left]
    b = mesh.nodes[mesh.body_nodes(right)] - p.centres[right]
    assert np.abs(_sorted_rows(a * [-1.0, 1.0]) - _sorted_rows(b)).max() < 1e-15
    faces = mesh.nodes[mesh.cut_face_nodes(), 0]
    assert set(faces.tolist()) == {0.0, p.die.width} and len(faces) == 2 * (2 * 6 + 1)
    assert mesh.body_reference_measures()[left] == pytest.approx(np.pi / 2, rel=1e-15)
    for kwargs, match in (
        ({"fineness": 12, "rotation": 0.25}, "not turned"),
        ({"fineness": 12, "kind": "gmsh"}, "structured"),
        ({"fineness": 10}, "even number"),
    ):
        with pytest.raises(MeshParameterError, match=match):
            mesh_packing(p, **kwargs)


def _scene(kind: str, speed: float, solver: dict, wall_friction: float = 0.0) -> Scene:
    """A frictionless Cu pressing to rho = 0.95 at ``speed`` mm/s, fineness 8 unturned, the
    ``kind`` solver with the options ``solver``."""
    return cu_scene(
        "unused.json",
        contact={"friction": 0.0, "wall_friction": wall_friction},
        mesh={"fineness": 8, "rotation": 0.0},
        loading={"target_density": 0.95, "punch_speed": speed, "unload": False},
        solver={"kind": kind, **solver},
        output={"record_every": 1, "fields_every": 100000},
    )


IMPLICIT = ("implicit", 1.0, {"initial_increment": 0.005, "max_increment": 0.005})
EXPLICIT = ("explicit", 2000.0, {})


def _press(packing: Packing, kind: str, speed: float, solver: dict):
    scene = _scene(kind, speed, solver)
    recorder = MemoryRecorder()
    run_compaction(scene, packing, recorder, progress=None)
    return recorder


@pytest.mark.parametrize(
    ("settings", "densities", "tolerance"),
    [(IMPLICIT, (0.80, 0.85, 0.90, 0.95), 1e-3), (EXPLICIT, (0.80, 0.85, 0.90, 0.95), 1e-2)],
    ids=["implicit", "explicit"],
)
def test_half_disc_on_a_mirror_wall_is_half_the_whole_disc(settings, densities, tolerance):
    """One Cu disc pressed in a d x d die (frictionless) and its half in a d/2-wide die with the
    cut face on a mirror wall are the same problem by mirror symmetry: same punch pressure at
    rho = 0.80, 0.85, 0.90, 0.95, and the cut face stays on the wall (x = d/2 exactly).

    Implicit (increments of 0.005 mm in both): within 1e-3, measured 3.6e-4 (at rho 0.90); the
    one difference of the two discretisations is the cut face's corner node on the punch, which
    presses with the penalty of a whole node where its mirror share would be half. Explicit
    (2000 mm/s, each run at its own stable step: the half's cut-face nodes, half-mass slaves,
    lower it by 24%): within 1e-2, measured 1.8e-3 (at rho 0.90).
    """
    kind, speed, solver = settings
    whole = packings.tetragonal(1, DIAMETER, material="Cu")
    half = Packing(Die(1.0, 2.0, mirror_walls=True), [[1.0, 1.0]], [1.0], ["Cu"]).validate()
    results = [_press(p, kind, speed, solver) for p in (whole, half)]
    pressures = [
        np.interp(densities, r.column("relative_density"), r.column("punch_pressure_MPa"))
        for r in results
    ]
    assert np.abs(pressures[1] / pressures[0] - 1.0).max() < tolerance
    model_nodes = build_model(_scene(kind, speed, solver), half).symmetry_nodes
    final = results[1].snapshots[-1].nodes
    assert len(model_nodes) == 2 * 4 + 1 and np.all(final[model_nodes, 0] == 1.0)


def test_mirror_walls_need_frictionless_walls():
    """A mirror plane carries no shear: wall friction with mirror walls is refused, named."""
    scene = _scene("implicit", 1.0, {}, wall_friction=0.1)
    with pytest.raises(SceneError, match="wall_friction = 0"):
        build_model(scene, packings.hcp_mirror(2, 2, DIAMETER, material="Cu"))
