"""Output folder: CSV history, VTU snapshots with a .pvd index, NPZ checkpoints, resume."""

import json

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
