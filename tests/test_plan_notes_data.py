"""The measured figures of the notes of ``mpfem plan`` (mpfem/data/plan_notes.json): exact
conversion from the notes' former text, clear errors, writer/reader round trip."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import packings
from mpfem import plan
from mpfem.cli_plan import cell_note, chirality_note
from mpfem.mesh.accuracy import DATA_DIR, MeasuredDataError, read_measured

REPO = Path(__file__).resolve().parents[1]

# The figures of the notes of mpfem/cli_plan.py at commit b69ad71, before they moved into the
# data file (pinned here as the code had them in its text).
OLD_FIGURES = {
    "column_cell": {
        "tetragonal_error": 2.3e-5,
        "tetragonal_wall_ratio": 5.0,
        "hcp_error": 2.0e-4,
        "hcp_wall_ratio": 11.0,
        "fineness": 12.0,
        "rotation": 0.0,
        "wall_friction": 0.0,
    },
    "turned_explicit": {"error": 0.094, "punch_speed": 2000.0, "fineness": 12.0},
    "achiral_explicit": {
        "error": 0.011,
        "slowest_speed": 1000.0,
        "fastest_speed": 4000.0,
        "fineness": 10.0,
    },
}
# The notes as commit b69ad71 printed them (its string literals, joined).
OLD_BOX_HCP_NOTE = (
    "note: a box-fitted HCP has no symmetry cell (its walls are no mirror planes); the "
    "mirror-walled HCP\n  ('mpfem pack hcp --mirror-walls') reduces to a column of half "
    "discs: within 2.0e-4 of its pressure at 1/11\n  of the wall time (measured, "
    "benchmarks/bench_unit_cell.py)"
)
OLD_CELL_NOTE = (
    "note: the packing is a {kind} lattice ({variant}); its column cell "
    "('mpfem pack cell PACKING -o cell.json')\n  keeps the friction and ran "
    "{measured},\n  measured at fineness 12, [mesh] rotation = 0, wall_friction = 0 "
    "(benchmarks/bench_unit_cell.py)"
)
OLD_CELL_MEASURED = {
    "hcp": "within 2.0e-4 of the compact's pressure at 1/11 of its wall time (4 rows of 5)",
    "tetragonal": "within 2.3e-5 of the compact's pressure at 1/5 of its wall time (4 x 4)",
}
CHIRALITY_NOTE = (
    "note: explicit run of a {kind} lattice on turned meshes: the turn makes every "
    "disc mesh chiral and explicit runs\n  turn the discs collectively, which the implicit "
    "solver does not (16-disc tetragonal, fineness 12: 9.4% off the\n  implicit P at "
    "2000 mm/s, benchmarks/bench_knobs.py; unturned, mirror-symmetric meshes: within 1.1% at\n"
    "  1000-4000 mm/s, benchmarks/bench_disc_rotation.py --achiral)"
)
MEASURED = {"benchmark": "b.py", "command": "python b.py", "date": "2026-12-17",
            "machine": {"cpu": "x"}}  # fmt: skip


def _benchmark(name: str, monkeypatch):
    """benchmarks/``name``.py (no package: loaded by path, the benchmarks folder on sys.path
    for its own imports)."""
    monkeypatch.syspath_prepend(str(REPO / "benchmarks"))
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _notes_file(**parts) -> dict:
    """A complete plan notes file's content (the old figures; ``parts`` replace tables)."""
    tables = []
    for part, values in OLD_FIGURES.items():
        table = {"part": part, "measured": MEASURED,
                 "values": {name: {"value": v} for name, v in values.items()}}  # fmt: skip
        tables.append(parts.get(part, table))
    return {"kind": "plan_notes", "tables": [t for t in tables if t is not None]}


def test_package_file_holds_the_old_figures_exactly():
    """The shipped file reads back to the very floats of the former note text (exact
    equality: the conversion must not change a printed digit), every part names its
    benchmark (a file of the repository), command line, date and machine."""
    assert plan.plan_notes() == OLD_FIGURES
    data = read_measured(DATA_DIR / plan.PLAN_NOTES_FILE, "plan_notes")
    for table in data["tables"]:
        block = table["measured"]
        assert (REPO / block["benchmark"]).is_file(), block["benchmark"]
        assert block["benchmark"] in block["command"]
        assert set(block["machine"]) >= {"cpu", "cores", "python", "numpy", "numba"}


@pytest.mark.parametrize("kind", ["tetragonal", "hcp"])
def test_notes_print_the_old_text_exactly(kind):
    """The notes built from the data file equal the former literal text byte for byte, for a
    tetragonal and a mirror-walled HCP lattice (column cell), a box-fitted HCP (no cell) and
    an explicit run on turned meshes (chirality)."""
    lattice = packings.tetragonal(n=4, diameter=2.0) if kind == "tetragonal" else None
    if kind == "hcp":
        lattice = packings.hcp_mirror(2, 2, 2.0, material="Cu")
    info = packings.detect_lattice(lattice)
    expected = OLD_CELL_NOTE.format(kind=kind, variant=info.variant,
                                    measured=OLD_CELL_MEASURED[kind])  # fmt: skip
    assert cell_note(info, lattice) == expected
    assert chirality_note(info, 0.25, "explicit") == CHIRALITY_NOTE.format(kind=kind)
    # the discs turn with the arctan law's chatter: with stick / slip there is nothing to note
    assert chirality_note(info, 0.25, "explicit", "stick_slip") is None
    box = packings.hcp(rows=2, columns=3, diameter=2.0)
    assert cell_note(packings.detect_lattice(box), box) == OLD_BOX_HCP_NOTE


def test_missing_file_is_a_clear_error(tmp_path):
    """A missing plan notes file raises MeasuredDataError naming the file and that it is
    missing."""
    with pytest.raises(MeasuredDataError, match=r"plan_notes\.json is missing"):
        plan.plan_notes(tmp_path / "plan_notes.json")


def _turned(error: object) -> dict:
    """A turned_explicit part with this error figure."""
    values = {"error": {"value": error}, "punch_speed": {"value": 2000.0},
              "fineness": {"value": 12.0}}  # fmt: skip
    return {"part": "turned_explicit", "measured": MEASURED, "values": values}


NO_VALUES = {"part": "achiral_explicit", "measured": MEASURED, "values": {}}
UNKNOWN = {"part": "cells", "measured": MEASURED}


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (_notes_file(turned_explicit=None), "lacks the parts turned_explicit"),
        (_notes_file(column_cell=UNKNOWN), "unknown part 'cells'"),
        ({**_notes_file(), "tables": _notes_file()["tables"] * 2}, "part 'column_cell' twice"),
        (_notes_file(achiral_explicit=NO_VALUES), "lacks error"),
        (_notes_file(turned_explicit=_turned("9.4%")), "error must be a finite number"),
        (_notes_file(turned_explicit=_turned(-0.1)), "negative error"),
        ({**_notes_file(), "tables": 3}, "'tables' must be a list"),
        ({**_notes_file(), "kind": "plan_costs"}, "kind 'plan_costs'"),
    ],
)
def test_malformed_file_is_a_clear_error(tmp_path, content, message):
    """Each malformed plan notes file raises MeasuredDataError naming the file and its fault."""
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(MeasuredDataError, match=message) as error:
        plan.plan_notes(path)
    assert str(path) in str(error.value)


def test_writer_and_reader_round_trip(tmp_path, monkeypatch):
    """The benchmarks' writer and the library's reader agree: parts written one by one read
    back to the same floats with their own provenance, a rewrite of one part keeps the others,
    the atomic write leaves no temporary file, and a part the reader would refuse is not
    written (the file stays as it was). Exact equality: JSON keeps a float's shortest repr."""
    writer = _benchmark("measured_data", monkeypatch)
    path = tmp_path / "plan_notes.json"
    for part, values in OLD_FIGURES.items():
        measured = writer.measured_block(f"benchmarks/{part}.py", f"python {part}.py")
        entries = {
            name: {"value": value, "unit": "1", "how": "x"} for name, value in values.items()
        }
        writer.write_plan_notes_part(part, "test", entries, measured, path)
    assert plan.plan_notes(path) == OLD_FIGURES
    later = writer.measured_block("benchmarks/b.py", "python b.py")
    third = {"error": {"value": 1 / 3}, "punch_speed": {"value": 1000.0}, "fineness": {"value": 8}}
    writer.write_plan_notes_part("turned_explicit", "test", third, later, path)
    data = read_measured(path, "plan_notes")  # plan_notes has the first read cached
    parts = plan.parse_plan_notes(data, path)
    assert parts == {**OLD_FIGURES, "turned_explicit": {"error": 1 / 3, "punch_speed": 1000.0,
                                                        "fineness": 8.0}}  # fmt: skip
    assert [t["part"] for t in data["tables"]] == list(plan.PLAN_NOTE_PARTS)
    assert data["tables"][1]["measured"] == later
    assert data["tables"][0]["measured"]["command"] == "python column_cell.py"
    assert list(tmp_path.iterdir()) == [path]
    before = path.read_text()
    with pytest.raises(MeasuredDataError, match="must be a finite number"):
        bad = {name: {"value": math.nan} for name in plan.PLAN_NOTE_PARTS["achiral_explicit"]}
        writer.write_plan_notes_part("achiral_explicit", "test", bad, later, path)
    assert path.read_text() == before


def test_benchmark_writers_on_synthetic_runs(tmp_path, monkeypatch):
    """The --write-data paths of bench_unit_cell.py and bench_disc_rotation.py, fed synthetic
    run results (no run), write figures the reader takes: the largest relative P difference
    rounded to two significant digits, the wall-time ratio to a whole number (the rounding of
    the shipped figures), the speeds and settings as given."""
    path = tmp_path / "plan_notes.json"
    path.write_text(json.dumps(_notes_file()))
    cells = _benchmark("bench_unit_cell", monkeypatch)
    a = (np.array([100.0, 200.0, 300.0, 400.0]), 11.71, 400, 1728)
    d = (a[0] * (1.0 + np.array([1e-6, -2.34e-5, 0.0, 1e-5])), 2.28, 400, 432)
    e = (np.array([100.0, 200.0, 300.0, 400.0]), 8.38, 400, 2160)
    f = (e[0] * (1.0 + np.array([0.0, 1.96e-4, 0.0, 0.0])), 0.75, 400, 216)
    cells.write_column_cell(cells.column_cell_values({"a": a, "d": d}, {"e": e, "f": f}, 12, 400),
                            path)  # fmt: skip
    rotation = _benchmark("bench_disc_rotation", monkeypatch)
    implicit_p = np.linspace(100.0, 400.0, len(rotation.GRID))
    explicit_p = implicit_p.copy()
    explicit_p[5] *= 1.0937  # rho 0.85
    explicit_p[1] *= 1.5  # rho 0.81: not one of the figure's densities, not counted
    rotation.write_part("turned_explicit", rotation.turned_values(implicit_p, explicit_p, 2000.0),
                        path)  # fmt: skip
    differences = {4000.0: np.array([-0.0112, 0.0, 0.0, 0.01]), 1000.0: np.array([0.006])}
    rotation.write_part("achiral_explicit", rotation.achiral_values(differences), path)
    assert plan.parse_plan_notes(read_measured(path, "plan_notes"), path) == OLD_FIGURES
    benchmarks = [t["measured"]["benchmark"] for t in read_measured(path, "plan_notes")["tables"]]
    assert benchmarks == [
        "benchmarks/bench_unit_cell.py",
        *2 * ["benchmarks/bench_disc_rotation.py"],
    ]
