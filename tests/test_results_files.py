"""Output folder: CSV history, VTU snapshots with a .pvd index, NPZ checkpoints, resume."""

import json
import re

import meshio
import numpy as np
import pytest

from mpfem.results import HISTORY_COLUMNS, FieldSnapshot
from mpfem.results.files import FileRecorder, ResumeError, open_for_resume, read_history


def _row(step):
    row = {k: 0.0 for k in HISTORY_COLUMNS}
    row.update(step=step, stage="load", relative_density=0.7 + 0.01 * step, iterations=3)
    return row


def _snapshot(step):
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    return FieldSnapshot(
        step=step,
        time_s=0.1 * step,
        nodes=nodes,
        elements=np.array([[0, 1, 2, 3]]),
        point_data={"displacement": nodes * 0.01 * step},
        cell_data={"von_mises": np.array([100.0 + step]), "body_id": np.array([0])},
    )


def test_history_round_trip_and_summary(tmp_path):
    """history.csv holds the contract columns in order; numbers read back exactly."""
    rec = FileRecorder(tmp_path)
    for step in range(3):
        rec.record(_row(step) | {"extra": 1.5})
    rec.finish({"final": {"relative_density": 0.72}, "array": np.arange(2)})
    header = (tmp_path / "history.csv").read_text().splitlines()[0].split(",")
    assert header[: len(HISTORY_COLUMNS)] == list(HISTORY_COLUMNS) and header[-1] == "extra"
    rows = read_history(tmp_path / "history.csv")
    assert [r["relative_density"] for r in rows] == [0.7, 0.71, 0.72]
    assert rows[0]["stage"] == "load" and rows[2]["step"] == 2
    assert json.loads((tmp_path / "summary.json").read_text())["array"] == [0, 1]


def test_snapshots_are_vtu_with_pvd_index(tmp_path):
    """Snapshots read back with meshio with their fields; the .pvd lists each with its time."""
    rec = FileRecorder(tmp_path)
    rec.snapshot(_snapshot(0))
    rec.snapshot(_snapshot(5))
    mesh = meshio.read(tmp_path / "fields" / "snapshot_00001.vtu")
    assert mesh.cell_data["von_mises"][0][0] == 105.0
    assert mesh.point_data["displacement"].shape == (4, 3)
    pvd = (tmp_path / "fields" / "series.pvd").read_text()
    assert 'timestep="0.5" file="snapshot_00001.vtu"' in pvd


def test_resume_drops_rows_after_checkpoint(tmp_path):
    """Resuming restores the state bit for bit and keeps only rows up to the checkpoint."""
    rec = FileRecorder(tmp_path)
    for step in range(4):
        rec.record(_row(step))
    rec.snapshot(_snapshot(3))
    state = {"x": np.linspace(0, 1, 7), "step": 3, "stage": "load"}
    rec.checkpoint(state)
    for step in range(4, 6):  # recorded after the checkpoint, then "crashed"
        rec.record(_row(step))
    rec.snapshot(_snapshot(5))
    rec.flush()
    resumed, restored = open_for_resume(tmp_path)
    assert [r["step"] for r in resumed.rows] == [0, 1, 2, 3]
    assert len(resumed.snapshots) == 1
    assert np.array_equal(restored["x"], state["x"]) and int(restored["step"]) == 3
    assert str(restored["stage"]) == "load"


def test_resume_needs_a_checkpoint(tmp_path):
    """A folder without checkpoint is refused with its name."""
    with pytest.raises(ResumeError, match="nothing to resume"):
        open_for_resume(tmp_path)


def test_checkpoint_refuses_objects(tmp_path):
    """Checkpoints hold plain arrays only (loaded without pickle)."""
    with pytest.raises(TypeError, match="not a plain array"):
        FileRecorder(tmp_path).checkpoint({"bad": np.array([{}], dtype=object)})


def _checkpointed(folder):
    rec = FileRecorder(folder)
    for step in range(3):
        rec.record(_row(step))
    rec.checkpoint({"x": np.linspace(0, 1, 50), "step": 2, "stage": "load"})
    return folder / "checkpoint.npz"


def _truncated(data):
    return data[: len(data) // 2]


def _corrupted(data):
    middle = len(data) // 2
    return data[:middle] + bytes(b ^ 0xFF for b in data[middle : middle + 64]) + data[middle + 64 :]


def _byte_lost(data):
    return data[:4] + data[5:]  # zip offsets shifted: zipfile seeks to a negative position


def _empty(data):
    return b""


def _text(data):
    return b"not a checkpoint\n"


def _foreign_npz(data):
    import io

    buffer = io.BytesIO()
    np.savez(buffer, weights=np.ones(3))
    return buffer.getvalue()


def _npy(data):
    import io

    buffer = io.BytesIO()
    np.save(buffer, np.ones(3))
    return buffer.getvalue()


def _pickled(data):
    import io

    buffer = io.BytesIO()
    np.savez(buffer, _history_rows=np.array([{}], dtype=object), _snapshots=np.array(0))
    return buffer.getvalue()


@pytest.mark.parametrize(
    "damage",
    [_truncated, _corrupted, _empty, _text, _foreign_npz, _npy, _pickled, _byte_lost],
    ids=["truncated", "corrupted", "empty", "text", "foreign npz", "npy", "pickled", "byte lost"],
)
def test_resume_of_a_damaged_checkpoint_is_one_line(tmp_path, damage):
    """A truncated, corrupted, empty, text, foreign (no mpfem keys), .npy, pickled or
    byte-shifted checkpoint.npz raises ResumeError (a ValueError), one line naming the file."""
    path = _checkpointed(tmp_path)
    path.write_bytes(damage(path.read_bytes()))
    with pytest.raises(ResumeError) as caught:
        open_for_resume(tmp_path)
    message = str(caught.value)
    assert "\n" not in message and str(path) in message


def _history_text():
    from mpfem.results.files import history_csv

    return history_csv([_row(step) for step in range(3)])


@pytest.mark.parametrize(
    ("damage", "line"),
    [
        (lambda text: text[: text.rindex("\n", 0, -1) + 25], 4),  # cut mid-line
        (lambda text: text[:-1], 4),  # last line without its end: cut inside its last cell
        (lambda text: text.replace("load", "load,1.0", 1), 2),  # one cell too many
        (lambda text: text.replace("0.0", "\0", 1), 2),  # a NUL byte
        (lambda text: "", 1),  # empty
        (lambda text: text.replace("time_s", "step", 1), 1),  # a duplicate column
    ],
    ids=["cut mid-line", "no line end", "extra cell", "nul", "empty", "duplicate column"],
)
def test_malformed_history_names_the_line(tmp_path, damage, line):
    """read_history on a history.csv cut mid-line or otherwise malformed raises a ValueError
    subclass (HistoryError) naming the file and the line, instead of returning None cells."""
    from mpfem.results.files import HistoryError

    path = tmp_path / "history.csv"
    path.write_text(damage(_history_text()))
    with pytest.raises(HistoryError, match=f"{path} line {line}:") as caught:
        read_history(path)
    assert isinstance(caught.value, ValueError) and "\n" not in str(caught.value)


def test_history_that_is_not_utf8_is_a_history_error(tmp_path):
    """Bytes that are not UTF-8 raise HistoryError naming the file (not a bare
    UnicodeDecodeError)."""
    from mpfem.results.files import HistoryError

    path = tmp_path / "history.csv"
    path.write_bytes(_history_text().encode() + b"\xff\xfe,\n")
    with pytest.raises(HistoryError, match=str(path)):
        read_history(path)


@pytest.mark.parametrize(
    "damage",
    [
        lambda text: text[: text.index("<DataSet")],
        lambda text: re.sub('timestep="[^"]+"', 'timestep="x"', text),
    ],
    ids=["cut short", "time not a number"],
)
def test_resume_with_a_damaged_series_pvd_is_a_resume_error(tmp_path, damage):
    """A fields/series.pvd listing fewer snapshots than the checkpoint counts, or a time that
    is not a number, raises ResumeError naming the file (not a ValueError from float() or a
    resumed run that renumbers and overwrites snapshots)."""
    rec = FileRecorder(tmp_path)
    rec.record(_row(0))
    rec.snapshot(_snapshot(3))
    rec.checkpoint({"x": np.zeros(2), "step": 3, "stage": "load"})
    pvd = tmp_path / "fields" / "series.pvd"
    pvd.write_text(damage(pvd.read_text()))
    with pytest.raises(ResumeError, match="series.pvd"):
        open_for_resume(tmp_path)


def test_checkpoint_without_solver_arrays_is_a_resume_error():
    """A checkpoint holding mpfem's counters but not the solver's arrays (another solver kind or
    version, or hand-made) is refused as a ResumeError naming the missing entry, not a KeyError
    from deep in the state rebuild."""
    import packings
    from mpfem.compaction import run_compaction
    from mpfem.results.recorder import MemoryRecorder
    from tests.cu_material import cu_scene

    scene = cu_scene(mesh={"fineness": 6}, loading={"target_density": 0.85})
    packing = packings.tetragonal(n=1, diameter=2.0, material="Cu")
    with pytest.raises(ResumeError, match="the checkpoint lacks 'contacts.body_multiplier'"):
        run_compaction(scene, packing, MemoryRecorder(), resume={"step": np.array(3)})


def test_hex8_snapshot_reads_back_as_hexahedra(tmp_path):
    """A Hex8 snapshot (3D nodes, 8-node cells; descriptor taken from the shapes) is written as
    VTU hexahedra: meshio reads back one "hexahedron" block with the connectivity, the points
    and the 3-component displacement and cell fields unchanged (exact: VTU stores float64);
    the descriptor's VTK cell id is meshio's for that name."""
    from meshio._vtk_common import meshio_to_vtk_type

    from mpfem.element.types import HEX8

    nodes = HEX8.reference_nodes * 0.5 + 0.5
    displacement = np.random.default_rng(0).standard_normal((8, 3))
    rec = FileRecorder(tmp_path)
    rec.snapshot(
        FieldSnapshot(
            step=1,
            time_s=0.25,
            nodes=nodes,
            elements=np.arange(8)[None, :],
            point_data={"displacement": displacement},
            cell_data={"von_mises": np.array([123.5])},
        )
    )
    mesh = meshio.read(tmp_path / "fields" / "snapshot_00000.vtu")
    assert [block.type for block in mesh.cells] == ["hexahedron"]
    assert np.array_equal(mesh.cells[0].data, np.arange(8)[None, :])
    assert np.array_equal(mesh.points, nodes)
    assert np.array_equal(mesh.point_data["displacement"], displacement)
    assert mesh.cell_data["von_mises"][0][0] == 123.5
    assert meshio_to_vtk_type[HEX8.meshio_cell] == HEX8.vtk_cell_id


def test_quad_snapshot_bytes_equal_a_direct_meshio_quad_write(tmp_path):
    """2D output is unchanged by the descriptor: the snapshot file is byte for byte the VTU
    meshio writes for the same points, "quad" cells and fields (the former literal)."""
    from meshio._vtk_common import meshio_to_vtk_type

    from mpfem.element.types import QUAD4

    snapshot = _snapshot(3)
    FileRecorder(tmp_path / "rec").snapshot(snapshot)
    points = np.column_stack([snapshot.nodes, np.zeros(4)])
    displacement = np.column_stack([snapshot.point_data["displacement"], np.zeros(4)])
    reference = tmp_path / "reference.vtu"
    meshio.write(
        reference,
        meshio.Mesh(
            points,
            [("quad", snapshot.elements)],
            point_data={"displacement": displacement},
            cell_data={k: [v] for k, v in snapshot.cell_data.items()},
        ),
        file_format="vtu",
    )
    written = (tmp_path / "rec" / "fields" / "snapshot_00000.vtu").read_bytes()
    assert written == reference.read_bytes()
    assert meshio_to_vtk_type[QUAD4.meshio_cell] == QUAD4.vtk_cell_id


def test_snapshot_with_cells_of_no_known_type_is_refused(tmp_path):
    """Elements of 3 nodes on 2D points match no descriptor: a ValueError names the shapes."""
    snapshot = _snapshot(0)
    bad = FieldSnapshot(0, 0.0, snapshot.nodes, np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="no element type has 3 nodes in 2D"):
        FileRecorder(tmp_path).snapshot(bad)
