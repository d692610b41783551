"""Scene files: the documented keys parse into typed objects; bad scenes are refused by name."""

import pytest
from cu_material import CU_MATERIAL

from mpfem.material import JohnsonCook, PowerLaw
from mpfem.scene import SceneError, load_scene, parse_scene

BASE = (
    """
[packing]
file = "t.json"
"""
    + CU_MATERIAL
    + """[contact]
friction = 0.2
wall_friction = 0.0
[mesh]
fineness = 12
[loading]
target_density = 0.95
unload = true
[solver]
kind = "implicit"
"""
)


def test_issue_example_parses(tmp_path):
    """The issue's example scene gives the documented values, paths relative to the file."""
    path = tmp_path / "scene.toml"
    path.write_text(BASE)
    scene = load_scene(path)
    assert scene.packing_file == tmp_path / "t.json"
    law = scene.materials["Cu"].law
    assert isinstance(law, PowerLaw) and law.strength_coefficient == 448.0
    assert scene.materials["Cu"].density == 8.96
    assert scene.contact.friction == 0.2 and scene.mesh.fineness == 12.0
    assert scene.loading.target_density == 0.95 and scene.loading.unload is True
    assert scene.solver.kind == "implicit" and scene.source == BASE


def test_johnson_cook_keys():
    """law = "johnson_cook" takes E, nu, A, B, C, n, epdot0."""
    text = BASE.replace(
        'law = "power"\nE = 120000.0\nnu = 0.3\nC = 448.0\nn = 0.126',
        'law = "johnson_cook"\nE = 112000.0\nnu = 0.34\nA = 870.0\nB = 632.0\nC = 0.032\n'
        "n = 0.45\nepdot0 = 0.001",
    )
    law = parse_scene(text).materials["Cu"].law
    assert isinstance(law, JohnsonCook) and law.reference_strain_rate == 0.001


@pytest.mark.parametrize(
    "old,new,message",
    [
        ("[mesh]", "[meshes]", r"unknown key\(s\) 'meshes' in the scene"),
        ("fineness = 12", "finesse = 12", r"unknown key\(s\) 'finesse' in \[mesh\]"),
        ("friction = 0.2", "friction = -0.2", r"\[contact\] friction must be >= 0"),
        ("nu = 0.3", "nu = 0.7", "poisson_ratio"),
        ("n = 0.126\n", "", "law 'power' needs n"),
        ('law = "power"', 'law = "hyper"', "law must be one of"),
        ("target_density = 0.95", "target_density = 1.2", "target_density must be < 1"),
        ("target_density = 0.95", "target_pressure = 100.0\ntarget_density = 0.9", "exactly one"),
        ('kind = "implicit"', 'kind = "magic"', r"\[solver\] kind must be one of"),
        ("unload = true", "unload = 1", "unload must be true or false"),
        ("fineness = 12", "fineness = 1", r"\[mesh\] fineness must be >= 2"),
        (
            "fineness = 12",
            "fineness = 2",
            r"\[mesh\] fineness 2 \(structured\) meshes each disc as a 4-sided polygon that "
            r"loses 36\.3% of the disc area \(at most 12%\); the smallest allowed structured "
            r"fineness is 2\.94",
        ),
        ("fineness = 12", "fineness = 12\nrotation = 1.0", r"\[mesh\] rotation .* \[0, 1\)"),
        ("fineness = 12", "fineness = 12\nrotation = -0.25", r"\[mesh\] rotation must be >= 0"),
        ('file = "t.json"', "file = 3", "needs file"),
        ("density = 8.96", "density = 0.0", "density must be > 0"),
    ],
)
def test_bad_scenes_are_refused(old, new, message):
    """Unknown keys and bad values raise SceneError naming the key."""
    assert old in BASE
    with pytest.raises(SceneError, match=message):
        parse_scene(BASE.replace(old, new, 1))


def test_not_toml_and_missing_file(tmp_path):
    """A broken file is named with its problem."""
    with pytest.raises(SceneError, match="not valid TOML"):
        parse_scene("[packing\nfile=")
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path / "none.toml")


def test_displacement_curve():
    """A prescribed curve must start at t = 0 and increase in time."""
    text = BASE.replace("unload = true", "displacement_curve = [[0.0, 0.0], [0.002, 0.525]]")
    assert parse_scene(text).loading.displacement_curve == ((0.0, 0.0), (0.002, 0.525))
    bad = BASE.replace("unload = true", "displacement_curve = [[0.001, 0.0], [0.0, 0.5]]")
    with pytest.raises(SceneError, match="displacement_curve"):
        parse_scene(bad)


def test_mesh_defaults_follow_the_accuracy_charts():
    """No [mesh] keys: fineness 20 and rotation 0.25 (mpfem.mesh.accuracy's defaults, the
    cheapest charted setting within 2%); a fineness from 12 on without rotation is turned by
    0.25, one below 12 is not (the implicit solver stalls on coarse turned meshes); a rotation
    given is kept."""
    from mpfem.mesh.accuracy import DEFAULT_FINENESS, DEFAULT_ROTATION, cheapest_fineness

    assert (DEFAULT_ROTATION, DEFAULT_FINENESS) == (0.25, cheapest_fineness(0.02, 0.25))
    bare = parse_scene(BASE.replace("[mesh]\nfineness = 12\n", "", 1))
    assert (bare.mesh.fineness, bare.mesh.rotation) == (20.0, 0.25)
    assert parse_scene(BASE).mesh.rotation == 0.25
    coarse = parse_scene(BASE.replace("fineness = 12", "fineness = 10", 1))
    assert coarse.mesh.rotation == 0.0
    kept = parse_scene(BASE.replace("fineness = 12", "fineness = 10\nrotation = 0.25", 1))
    assert kept.mesh.rotation == 0.25
    plain = parse_scene(BASE.replace("fineness = 12", "fineness = 12\nrotation = 0", 1))
    assert plain.mesh.rotation == 0.0


def test_accuracy_chooses_the_cheapest_charted_fineness():
    """[mesh] accuracy (instead of fineness) gives the smallest fineness of the charted table
    of the scene's rotation whose error is within it (mpfem.mesh.accuracy); both keys where they
    disagree, a target no charted fineness meets, and a gmsh mesh are refused naming the
    problem."""
    from mpfem.mesh.accuracy import ACCURACY_TABLES, cheapest_fineness

    table = ACCURACY_TABLES[0.0]
    target = sorted(table.values())[1]  # the second-best error: met by some fineness
    given = f"accuracy = {target!r}\nrotation = 0"
    scene = parse_scene(BASE.replace("fineness = 12", given, 1))
    assert scene.mesh.fineness == cheapest_fineness(target, 0.0)
    assert table[scene.mesh.fineness] <= target
    assert all(table[f] > target for f in table if f < scene.mesh.fineness)
    assert scene.mesh.accuracy == target and scene.mesh.rotation == 0.0
    # without a rotation: the cheapest over the charted rotations (2%: only the turned mesh)
    best = parse_scene(BASE.replace("fineness = 12", "accuracy = 0.02", 1)).mesh
    assert (best.rotation, best.fineness) == (0.25, 20.0)
    # both keys: accepted where they agree (as Scene.to_toml writes them), else refused
    agreeing = f"fineness = {scene.mesh.fineness!r}\n{given}"
    assert parse_scene(BASE.replace("fineness = 12", agreeing, 1)).mesh == scene.mesh
    other = f"fineness = {scene.mesh.fineness + 4.0!r}\n{given}"
    with pytest.raises(SceneError, match="fineness or accuracy, not both"):
        parse_scene(BASE.replace("fineness = 12", other, 1))
    too_tight = 0.5 * min(table.values())
    with pytest.raises(SceneError, match="no charted fineness at rotation 0 .* rotation = 0.25"):
        parse_scene(BASE.replace("fineness = 12", f"accuracy = {too_tight!r}\nrotation = 0", 1))
    with pytest.raises(SceneError, match="no charted mesh is within accuracy 0.001"):
        parse_scene(BASE.replace("fineness = 12", "accuracy = 0.001", 1))
    with pytest.raises(SceneError, match="structured meshes only"):
        parse_scene(BASE.replace("fineness = 12", 'accuracy = 0.2\nkind = "gmsh"', 1))


def _without_table(key: str) -> str:
    """BASE with its [key] table (header and keys up to the next table) removed."""
    kept, skipping = [], False
    for line in BASE.splitlines():
        if line.startswith("["):
            skipping = line == f"[{key}]"
        if not skipping:
            kept.append(line)
    return "\n".join(kept) + "\n"


@pytest.mark.parametrize("key", ["contact", "mesh", "loading", "solver", "output"])
def test_a_table_given_as_a_value_is_refused(key):
    """A scene table written as a value (contact = 3 before the first table, ...) is a
    SceneError naming the table, not a TypeError or AttributeError from inside the parser
    (found by the fuzz test of tests/test_fuzz_readers.py); so is a material law given as a
    list (unhashable)."""
    text = f"{key} = 3\n" + _without_table(key)
    with pytest.raises(SceneError, match=rf"\[{key}\] must be a table"):
        parse_scene(text)
    with pytest.raises(SceneError, match=r"\[materials.Cu\] law must be one of"):
        parse_scene(BASE.replace('law = "power"', "law = []"))


# --- the builder: Python and TOML give the same scene ------------------------------------------


def test_builder_and_toml_give_equal_scenes(tmp_path):
    """build_scene with spec objects, build_scene with the tables' dicts and parse_scene of
    the TOML text are one scene (the TOML front end only checks key names and calls the same
    constructors); ``source`` takes no part in the comparison."""
    from mpfem.scene import (
        ContactSpec,
        ImplicitOptions,
        LoadingSpec,
        MeshSpec,
        SolverSpec,
        build_scene,
        paper_material,
    )

    text = BASE.replace('kind = "implicit"', 'kind = "implicit"\nmax_increment = 0.1')
    parsed = parse_scene(text, base=tmp_path)
    typed = build_scene(
        tmp_path / "t.json",
        {"Cu": paper_material("cu-packings-2d", "Cu")},
        contact=ContactSpec(friction=0.2, wall_friction=0.0),
        mesh=MeshSpec(fineness=12),
        loading=LoadingSpec(target_density=0.95, unload=True),
        solver=SolverSpec(options=ImplicitOptions(max_increment=0.1)),
    )
    tables = build_scene(
        tmp_path / "t.json",
        {"Cu": {"law": "power", "E": 120000.0, "nu": 0.3, "C": 448.0, "n": 0.126, "density": 8.96}},
        contact={"friction": 0.2, "wall_friction": 0.0},
        mesh={"fineness": 12},
        loading={"target_density": 0.95, "unload": True},
        solver={"kind": "implicit", "max_increment": 0.1},
    )
    assert parsed == typed == tables
    assert parsed.source == text and typed.source == typed.to_toml()
    assert typed.solver.kind == "implicit" and typed.solver.options.max_increment == 0.1


ROUND_TRIPS = {
    "base": ("", ""),
    "explicit options": (
        'kind = "implicit"',
        'kind = "explicit"\nelement = "fbar"\nmass_scaling = 4',
    ),
    "accuracy mesh": ("fineness = 12", "accuracy = 0.02"),
    "turned coarse mesh": ("fineness = 12", "fineness = 8\nrotation = 0.25"),
    "curve and hold": (
        "target_density = 0.95",
        "punch_displacement = 0.525\ndisplacement_curve = [[0.0, 0.0], [0.002, 0.525]]\n"
        "hold_time = 0.001",
    ),
    "contact pairs": (
        "wall_friction = 0.0",
        'wall_friction = 0.1\npunch_friction = 0.0\nfriction_law = "stick_slip"',
    ),
    "johnson-cook": (
        'law = "power"\nE = 120000.0\nnu = 0.3\nC = 448.0\nn = 0.126',
        'law = "johnson_cook"\nE = 112000.0\nnu = 0.34\nA = 870.0\nB = 632.0\nC = 0.032\n'
        "n = 0.45\nepdot0 = 0.001",
    ),
    "rate term": ("n = 0.126", "n = 0.126\nD = 10.0\nk = 0.5"),
}


@pytest.mark.parametrize("case", ROUND_TRIPS)
def test_to_toml_reads_back_to_an_equal_scene(case, tmp_path):
    """Scene.to_toml writes every table (defaults included) so that parse_scene reads it back
    to an equal scene: typed solver options, a mesh chosen by accuracy (written with its
    fineness and rotation, which agree), a displacement curve, friction per pair, another law
    and the optional rate terms of the power law. The packing path is written relative to the
    folder given."""
    old, new = ROUND_TRIPS[case]
    scene = parse_scene(BASE.replace(old, new, 1), base=tmp_path)
    text = scene.to_toml(base=tmp_path)
    assert 'file = "t.json"' in text
    again = parse_scene(text, base=tmp_path)
    assert again == scene
    assert again.to_toml(base=tmp_path) == text  # a fixed point: the writer is deterministic


def test_unknown_solver_key_is_refused_when_the_scene_is_read(tmp_path):
    """A misspelt [solver] key fails parse_scene / load_scene, naming it and the solver kind
    (before any output folder exists), as do a bad option value and options of the other
    kind; the option dataclasses check themselves when built in Python."""
    from mpfem.scene import ExplicitOptions, ImplicitOptions, SolverSpec

    bad = BASE.replace('kind = "implicit"', 'kind = "implicit"\nmax_incremnt = 0.1')
    with pytest.raises(SceneError, match=r"unknown key\(s\) 'max_incremnt' in \[solver\] for kind"):
        parse_scene(bad)
    path = tmp_path / "scene.toml"
    path.write_text(bad)
    with pytest.raises(SceneError, match="max_incremnt"):
        load_scene(path)
    explicit_key = BASE.replace(
        'kind = "implicit"', 'kind = "implicit"\nhourglass_coefficient = 0.1'
    )
    with pytest.raises(
        SceneError, match=r"'hourglass_coefficient' in \[solver\] for kind 'implicit'"
    ):
        parse_scene(explicit_key)
    # the implicit mass scaling scales backward Euler's inertia, and only it
    with pytest.raises(SceneError, match=r"mass_scaling = 2 scales the inertia of dynamics"):
        quasi_static = 'kind = "implicit"\ndynamics = "none"\nmass_scaling = 2'
        parse_scene(BASE.replace('kind = "implicit"', quasi_static))
    # backward Euler is the default, so a mass scaling alone is accepted
    plain = parse_scene(BASE.replace('kind = "implicit"', 'kind = "implicit"\nmass_scaling = 2'))
    assert plain.solver.options.dynamics == "backward_euler"
    assert plain.solver.options.mass_scaling == 2.0
    with pytest.raises(SceneError, match=r"\[solver\] dynamics must be 'none' or 'backward_eu"):
        ImplicitOptions(dynamics="newmark")
    assert ImplicitOptions(dynamics="backward_euler", mass_scaling=1e6).mass_scaling == 1e6
    with pytest.raises(SceneError, match=r"\[solver\] growth must lie in \[1.0, 10.0\]"):
        parse_scene(BASE.replace('kind = "implicit"', 'kind = "implicit"\ngrowth = 0.5'))
    with pytest.raises(SceneError, match=r"\[solver\] growth must lie in"):
        ImplicitOptions(growth=0.5)
    with pytest.raises(SceneError, match=r"\[solver\] element must be 'auto' or 'fbar' or"):
        ExplicitOptions(element="q8")
    with pytest.raises(SceneError, match="kind 'implicit' with options of kind 'explicit'"):
        SolverSpec(kind="implicit", options=ExplicitOptions())
    assert SolverSpec(options=ExplicitOptions()).kind == "explicit"
    assert SolverSpec(kind="explicit").options == ExplicitOptions()
    assert ImplicitOptions(max_increment=1).max_increment == 1.0  # stored as a float


@pytest.mark.parametrize("fineness", [None, 6, 8, 10, 12, 20])
def test_mesh_defaults_are_the_constructors(fineness):
    """MeshSpec applies its own derived defaults: MeshSpec(fineness=f) equals the [mesh]
    table ``fineness = f`` (rotation 0 below fineness 12, 0.25 from there on, fineness 20
    with neither), so a Python scene and a scene file agree; ContactSpec's punch friction
    is the particle friction where none is given, in both."""
    from mpfem.mesh.accuracy import default_rotation
    from mpfem.scene import ContactSpec, MeshSpec

    mesh = "" if fineness is None else f"fineness = {fineness}"
    text = BASE.replace("fineness = 12", mesh, 1)
    spec = MeshSpec() if fineness is None else MeshSpec(fineness=fineness)
    assert parse_scene(text).mesh == spec
    assert spec.rotation == default_rotation(spec.fineness)
    assert parse_scene(text).contact == ContactSpec(friction=0.2, punch_friction=0.2)
    assert ContactSpec(friction=0.3).punch_friction == 0.3


def test_spec_constructors_check_their_values():
    """The checks of the scene file are the constructors': a bad value built in Python is
    refused with the same message naming the table and key."""
    from mpfem.scene import ContactSpec, LoadingSpec, MeshSpec, OutputSpec

    with pytest.raises(SceneError, match=r"\[mesh\] rotation .* \[0, 1\)"):
        MeshSpec(fineness=12, rotation=1.0)
    with pytest.raises(SceneError, match=r"\[contact\] friction must be >= 0"):
        ContactSpec(friction=-0.2)
    with pytest.raises(SceneError, match="exactly one"):
        LoadingSpec(target_density=0.9, target_pressure=100.0)
    with pytest.raises(SceneError, match=r"\[output\] record_every must be a positive integer"):
        OutputSpec(record_every=0)
    with pytest.raises(SceneError, match=r"\[mesh\] fineness 2 \(structured\)"):
        MeshSpec(fineness=2)
    import numpy as np

    # NumPy numbers of a Python-built scene are stored as plain ones (TOML can write them)
    output = OutputSpec(record_every=np.int64(2), checkpoint_every=np.float64(5.0))
    assert type(output.record_every) is int and type(output.checkpoint_every) is float


# --- the papers' material constants -------------------------------------------------------------

# (paper, material) -> scene table, pinned from the papers' tables (E in MPa: the papers give
# GPa): cu-packings-2d section 2 (E = 120 GPa, nu = 0.3, K = 448 MPa, m = 0.126);
# cu-release-2d Table 1; feal-3d Table 1 (soft, hard); ti64-hvc-2d3d Table 2 (Johnson-Cook)
# and Table 1 (theoretical density). Densities the papers do not give are handbook values
# (Cu 8.96, Al 2.70, Fe 7.87 g/cm^3).
PAPER_TABLES = {
    ("cu-packings-2d", "Cu"): {
        "law": "power", "E": 120000.0, "nu": 0.3, "C": 448.0, "n": 0.126, "density": 8.96
    },
    ("cu-release-2d", "Cu"): {
        "law": "power", "E": 128000.0, "nu": 0.33, "C": 575.3, "n": 0.237, "density": 8.96
    },
    ("feal-3d", "soft"): {
        "law": "power", "E": 62590.0, "nu": 0.33, "C": 225.9, "n": 0.25, "density": 2.70
    },
    ("feal-3d", "hard"): {
        "law": "power", "E": 120000.0, "nu": 0.25, "C": 575.3, "n": 0.237, "density": 7.87
    },
    ("ti64-hvc-2d3d", "Ti64"): {
        "law": "johnson_cook", "E": 112000.0, "nu": 0.34, "A": 870.0, "B": 632.0, "C": 0.032,
        "n": 0.45, "epdot0": 1.0e-3, "density": 4.42,
    },
}  # fmt: skip


@pytest.mark.parametrize("key", PAPER_TABLES)
def test_paper_materials_are_the_papers_numbers(key):
    """mpfem/data/materials.toml holds each paper's constants as its table gives them (pinned
    above, an independent copy), and paper_material builds the scene material of them."""
    from mpfem.scene import paper_material, paper_material_table
    from mpfem.scene.parse import material_from_table

    paper, name = key
    assert paper_material_table(paper, name) == PAPER_TABLES[key]
    spec = paper_material(paper, name)
    assert spec == material_from_table(name, PAPER_TABLES[key])
    assert paper_material(paper, name, label="Cu2").label == "Cu2"


def test_paper_material_data_has_no_other_entries():
    """Every material of the data file is pinned by the test above (a new one needs its
    table here), and an unknown paper or material is refused naming the known ones."""
    from mpfem.scene import paper_material, paper_materials

    listed = {(paper, name) for paper, names in paper_materials().items() for name in names}
    assert listed == set(PAPER_TABLES)
    with pytest.raises(SceneError, match="no paper 'cu-2d'.*known: cu-packings-2d"):
        paper_material("cu-2d", "Cu")
    with pytest.raises(SceneError, match="no material 'Al' of paper 'feal-3d'.*known: soft, hard"):
        paper_material("feal-3d", "Al")
