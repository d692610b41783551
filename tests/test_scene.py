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
