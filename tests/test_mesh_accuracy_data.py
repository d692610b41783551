"""The measured tables of mpfem/data: exact conversion, clear errors, writer/reader round trip."""

import importlib.util
import json
import math
from pathlib import Path

import pytest

from mpfem import plan
from mpfem.mesh import accuracy
from mpfem.mesh.accuracy import (
    MeasuredDataError,
    load_accuracy,
    load_values,
    measured_values,
    read_measured,
)

REPO = Path(__file__).resolve().parents[1]

# The constants of mpfem/mesh/accuracy.py and mpfem/plan.py at commit 84b14fd, before they
# moved into the data files (pinned here as the code had them).
OLD_REFERENCE_FINENESS = 24.0
OLD_ACCURACY_TABLES = {
    0.0: {6.0: 0.4659, 8.0: 0.2150, 10.0: 0.1488, 12.0: 0.1421, 16.0: 0.2146, 20.0: 0.0980},
    0.25: {12.0: 0.0530, 16.0: 0.0300, 20.0: 0.0168},
}
OLD_COSTS = {
    "IMPLICIT_INCREMENT_COST": 0.0633,
    "IMPLICIT_COST_EXPONENT": 1.20,
    "IMPLICIT_INCREMENT_GROWTH": 1.01,
    "CALIBRATED_LARGEST_INCREMENT": 1.0 / 400.0,
    "LARGE_INCREMENT_WALL_RATIO": 18.8,
    "TURNED_MESH_ITERATION_RATIO": 1.9,
    "EXPLICIT_STEP_SECONDS": 5.17e-4,
    "EXPLICIT_ELEMENT_STEP_COST": 5.08e-7,
    "EXPLICIT_STEP_GROWTH": 1.0145,
    "MEMORY_BASE_BYTES": 180e6,
    "EXPLICIT_ELEMENT_BYTES": 1.15e3,
    "IMPLICIT_ELEMENT_BYTES": 12.0e3,
}


def _writer():
    """benchmarks/measured_data.py, the benchmarks' writer (no package: loaded by path)."""
    spec = importlib.util.spec_from_file_location(
        "measured_data", REPO / "benchmarks" / "measured_data.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_package_tables_are_the_old_constants_exactly():
    """The shipped data files read back to the very floats the code held before the move
    (exact equality: the conversion must not change a plan line or a default in any digit),
    and every file names its benchmark, command line, date and machine."""
    reference, tables = load_accuracy()
    assert reference == OLD_REFERENCE_FINENESS
    assert tables == OLD_ACCURACY_TABLES
    assert accuracy.ACCURACY_TABLES == OLD_ACCURACY_TABLES
    assert plan.ACCURACY_TABLES == OLD_ACCURACY_TABLES
    assert plan.REFERENCE_FINENESS == OLD_REFERENCE_FINENESS
    assert plan.measured_costs() == OLD_COSTS
    for name, value in OLD_COSTS.items():
        assert getattr(plan, name) == value, name
    for name, kind in [
        ("mesh_accuracy.json", "mesh_accuracy"),
        ("plan_costs.json", "plan_costs"),
        ("memory_costs.json", "memory_costs"),
    ]:
        data = read_measured(accuracy.DATA_DIR / name, kind)
        blocks = [t["measured"] for t in data["tables"]] if "tables" in data else [data["measured"]]
        for block in blocks:
            assert (REPO / block["benchmark"]).is_file(), block["benchmark"]
            assert block["benchmark"] in block["command"]
            assert set(block["machine"]) >= {"cpu", "cores", "python", "numpy", "numba"}


def test_missing_file_is_a_clear_error(tmp_path):
    """A missing data file raises MeasuredDataError naming the file and that it is missing."""
    path = tmp_path / "mesh_accuracy.json"
    with pytest.raises(MeasuredDataError, match=r"mesh_accuracy\.json is missing"):
        load_accuracy(path)
    with pytest.raises(MeasuredDataError, match="missing"):
        load_values(tmp_path / "plan_costs.json", "plan_costs", ("explicit_step_growth",))


def _accuracy_file(**table) -> dict:
    """An accuracy file's content with one table (entries replaced by ``table``)."""
    measured = {"benchmark": "b.py", "command": "python b.py", "date": "2026-12-17",
                "machine": {"cpu": "x"}}  # fmt: skip
    base = {"rotation": 0.0, "reference_fineness": 24.0, "errors": [[6.0, 0.4]],
            "measured": measured}  # fmt: skip
    return {"kind": "mesh_accuracy", "tables": [{**base, **table}]}


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "no valid JSON"),
        ("[1, 2]", "JSON object"),
        (json.dumps({**_accuracy_file(), "kind": "plan_costs"}), "kind 'plan_costs'"),
        (json.dumps(_accuracy_file(measured={"benchmark": "b.py"})), "must name benchmark"),
        (json.dumps(_accuracy_file(errors=[[6.0, -0.1]])), "errors >= 0"),
        (json.dumps(_accuracy_file(errors=[[6.0, "0.1"]])), "an error must be a finite number"),
        (json.dumps(_accuracy_file(errors=[])), "has no errors"),
        (json.dumps(_accuracy_file(errors=[[6.0]])), r"\[fineness, error\] pairs"),
        (json.dumps({"kind": "mesh_accuracy", "tables": []}), "non-empty list"),
        (json.dumps({"kind": "mesh_accuracy", "tables": 3}), "list of objects"),
    ],
)
def test_malformed_accuracy_file_is_a_clear_error(tmp_path, content, message):
    """Each malformed accuracy file raises MeasuredDataError naming the file and its fault."""
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(MeasuredDataError, match=message) as error:
        load_accuracy(path)
    assert str(path) in str(error.value)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({}, "lacks explicit_step_growth"),
        ({"explicit_step_growth": {"value": None}}, "must be a finite number"),
        ({"explicit_step_growth": {"value": math.inf}}, "must be a finite number"),
        ({"explicit_step_growth": {"value": True}}, "must be a finite number"),
    ],
)
def test_malformed_constants_file_is_a_clear_error(tmp_path, values, message):
    """A constants file without a constant the plan needs, or with a non-number, raises
    MeasuredDataError naming the constant."""
    measured = {"benchmark": "b.py", "command": "c", "date": "d", "machine": {}}
    path = tmp_path / "costs.json"
    path.write_text(json.dumps({"kind": "plan_costs", "measured": measured, "values": values}))
    with pytest.raises(MeasuredDataError, match=message):
        load_values(path, "plan_costs", ("explicit_step_growth",))


def test_writer_and_reader_round_trip(tmp_path):
    """The benchmarks' writer and the library's reader agree: tables written (two rotations,
    one rewritten) read back to the same floats, with the writer's provenance; constants
    written read back exactly, and a rewrite keeps the constants it did not measure, naming
    their first measurement. Exact equality: JSON keeps a float's shortest repr."""
    writer = _writer()
    path = tmp_path / "mesh_accuracy.json"
    measured = writer.measured_block("benchmarks/bench_speed_accuracy.py", "python b --write-data")
    assert set(measured["machine"]) == {"cpu", "cores", "python", "numpy", "numba"}
    writer.write_accuracy_table(0.25, {16.0: 0.03, 12.0: 1 / 3}, 24.0, measured, path)
    writer.write_accuracy_table(0.0, {6.0: 0.1}, 24.0, measured, path)
    writer.write_accuracy_table(0.0, {6.0: 0.4659, 8.0: 0.215}, 24.0, measured, path)
    assert load_accuracy(path) == (
        24.0,
        {0.0: {6.0: 0.4659, 8.0: 0.215}, 0.25: {12.0: 1 / 3, 16.0: 0.03}},
    )
    assert read_measured(path, "mesh_accuracy")["tables"][0]["measured"] == measured
    assert list(tmp_path.iterdir()) == [path]  # the atomic write left no temporary file

    costs = tmp_path / "plan_costs.json"
    first = {"a": {"value": 5.17e-4, "unit": "s", "how": "x"}, "b": {"value": 1.0 / 400.0}}
    writer.write_measured_values(costs, "plan_costs", "test", first, measured)
    assert load_values(costs, "plan_costs", ("a", "b")) == {"a": 5.17e-4, "b": 0.0025}
    later = {**measured, "date": "2027-01-01"}
    writer.write_measured_values(costs, "plan_costs", "test", {"a": {"value": 2.0}}, later)
    data = read_measured(costs, "plan_costs")  # load_values has the first read cached
    assert measured_values(data, ("a", "b"), costs) == {"a": 2.0, "b": 0.0025}
    assert data["measured"]["date"] == "2027-01-01"
    assert data["values"]["b"]["carried_over_from"]["date"] == measured["date"]
    assert "carried_over_from" not in data["values"]["a"]


def test_writer_refuses_a_table_the_reader_would_refuse(tmp_path):
    """write_accuracy_table checks its table with the reader's parser before writing: a
    negative error raises MeasuredDataError and no file is written."""
    writer = _writer()
    measured = writer.measured_block("benchmarks/bench_speed_accuracy.py", "c")
    path = tmp_path / "mesh_accuracy.json"
    with pytest.raises(MeasuredDataError, match="errors >= 0"):
        writer.write_accuracy_table(0.0, {6.0: -0.1}, 24.0, measured, path)
    assert not path.exists()
