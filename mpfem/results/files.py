"""A run's output folder: history.csv, summary.json, fields/*.vtu + series.pvd, checkpoint.npz.

Layout of ``out/``:

- ``scene.toml``, ``packing.json``: the inputs as run (a resumed run reads these);
- ``history.csv``: one row per recorded step (columns :data:`HISTORY_COLUMNS` first);
- ``summary.json``: final and peak values, solver statistics, warnings, the scene echoed back;
- ``fields/snapshot_NNNNN.vtu`` and ``fields/series.pvd``: VTU snapshots (meshio) and the
  ParaView index of the series (open the ``.pvd``);
- ``checkpoint.npz``: the solver state at the last checkpoint (NPZ, no pickle).

Every file is written atomically (temporary file, then rename). The history is rewritten at
least every :data:`FLUSH_SECONDS` and at every checkpoint, so a crash or Ctrl-C loses at most the
rows since the last checkpoint, and resuming drops rows recorded after it.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import struct
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np

from mpfem.element.types import ElementType, element_type_of
from mpfem.results.recorder import HISTORY_COLUMNS, FieldSnapshot
from packings.io import atomic_write_bytes

FLUSH_SECONDS = 5.0
CHECKPOINT = "checkpoint.npz"
HISTORY = "history.csv"


class ResumeError(ValueError):
    """An output folder that cannot be resumed."""


class HistoryError(ValueError):
    """A history.csv that is not a complete table (cut mid-line or otherwise malformed)."""


class FileRecorder:
    """Writes a run's outputs into a folder (see the module docstring).

    Parameters
    ----------
    folder : path-like
        Output folder, created if missing.
    rows : list of dict, optional
        History rows already recorded (when resuming).
    snapshots : list of (time_s, file name), optional
        Snapshots already written (when resuming).
    element : ElementType, optional
        Descriptor of the mesh's cells (``mpfem.element.types``), whose ``meshio_cell`` names the
        VTU cell type; by default taken from each snapshot's node dimension and nodes per
        element (Q4 for (n, 2) nodes and (m, 4) elements, Hex8 for (n, 3) and (m, 8)).
    """

    def __init__(
        self,
        folder: str | os.PathLike,
        rows=None,
        snapshots=None,
        element: ElementType | None = None,
    ) -> None:
        self.folder = Path(folder)
        self.element = element
        (self.folder / "fields").mkdir(parents=True, exist_ok=True)
        self.rows: list[dict] = list(rows or [])
        self.snapshots: list[tuple[float, str]] = list(snapshots or [])
        self._last_flush = time.monotonic()

    # ---- the Recorder interface --------------------------------------------------------------
    def record(self, row: dict) -> None:
        """Append one history row; rewrite history.csv if the last write is old."""
        self.rows.append(dict(row))
        if time.monotonic() - self._last_flush > FLUSH_SECONDS:
            self.flush()

    def snapshot(self, fields: FieldSnapshot) -> None:
        """Write one VTU snapshot and update the .pvd index."""
        import meshio

        name = f"snapshot_{len(self.snapshots):05d}.vtu"
        points = np.zeros((len(fields.nodes), 3))
        points[:, : fields.nodes.shape[1]] = fields.nodes
        point_data = {}
        for key, value in fields.point_data.items():
            value = np.asarray(value, dtype=float)
            if value.ndim == 2 and value.shape[1] == 2:  # ParaView wants 3-component vectors
                value = np.column_stack([value, np.zeros(len(value))])
            point_data[key] = value
        elements = np.asarray(fields.elements)
        element = self.element
        if element is None:
            element = element_type_of(fields.nodes.shape[1], elements.shape[1])
        element.check_elements(elements)
        mesh = meshio.Mesh(
            points,
            [(element.meshio_cell, elements)],
            point_data=point_data,
            cell_data={k: [np.asarray(v)] for k, v in fields.cell_data.items()},
        )
        target = self.folder / "fields" / name
        tmp = target.with_name(f".{name}.tmp")
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, target)
        self.snapshots.append((float(fields.time_s), name))
        self._write_pvd()

    def checkpoint(self, state: dict) -> None:
        """Store the solver state (NPZ without pickle) and the history up to this point."""
        buffer = io.BytesIO()
        arrays = {k: np.asarray(v) for k, v in state.items()}
        for key, value in arrays.items():
            if value.dtype == object:
                raise TypeError(f"checkpoint entry {key!r} is not a plain array")
        arrays["_history_rows"] = np.array(len(self.rows))
        arrays["_snapshots"] = np.array(len(self.snapshots))
        np.savez(buffer, **arrays)
        self.flush()
        atomic_write_bytes(self.folder / CHECKPOINT, buffer.getvalue())

    def finish(self, summary: dict) -> None:
        """Write history.csv and summary.json."""
        self.flush()
        text = json.dumps(summary, indent=2, sort_keys=True, default=_json_default) + "\n"
        atomic_write_bytes(self.folder / "summary.json", text.encode())

    # ---- files -------------------------------------------------------------------------------
    def flush(self) -> None:
        """Rewrite history.csv from the rows recorded so far."""
        atomic_write_bytes(self.folder / HISTORY, history_csv(self.rows).encode())
        self._last_flush = time.monotonic()

    def _write_pvd(self) -> None:
        lines = [
            '<?xml version="1.0"?>',
            '<VTKFile type="Collection" version="0.1">',
            "<Collection>",
        ]
        lines += [f'<DataSet timestep="{t!r}" file="{name}"/>' for t, name in self.snapshots]
        lines += ["</Collection>", "</VTKFile>", ""]
        atomic_write_bytes(self.folder / "fields" / "series.pvd", "\n".join(lines).encode())


def history_csv(rows: list[dict]) -> str:
    """The rows as CSV text, contract columns first, then any extra keys in first-seen order."""
    columns = list(HISTORY_COLUMNS)
    for row in rows:
        columns += [k for k in row if k not in columns]
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, lineterminator="\n", restval="")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _csv_value(v) for k, v in row.items()})
    return out.getvalue()


def _csv_value(value):
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, np.integer):
        return int(value)
    return value


def read_history(path: str | os.PathLike) -> list[dict]:
    """Read history.csv back: numbers as int or float, other cells as str.

    Raises
    ------
    HistoryError
        A file that is not a complete table as :class:`FileRecorder` writes it, naming the
        line: empty, not UTF-8, cut before its last line end, a line with more or fewer cells
        than the header, an empty or duplicate column name, a contract column
        (:data:`HISTORY_COLUMNS` but ``stage``) holding a cell that is not a number.
    """
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
    except UnicodeDecodeError as e:
        raise HistoryError(f"{path} is not UTF-8 text (byte {e.start}): not a history") from None
    if not text:
        raise HistoryError(f"{path} line 1: the file is empty (no header)")
    if not text.endswith("\n"):
        raise HistoryError(
            f"{path} line {text.count(chr(10)) + 1}: cut before its end (the file was "
            "truncated): resume the run or run it again"
        )
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
        if len(set(header)) != len(header) or "" in header:
            raise HistoryError(f"{path} line 1: empty or duplicate column names in the header")
        numeric = [k for k, name in enumerate(header) if name in _NUMERIC_COLUMNS]
        rows = [_history_row(path, reader.line_num, header, cells, numeric) for cells in reader]
    except csv.Error as e:
        raise HistoryError(f"{path} line {reader.line_num}: {e}") from None
    return rows


_NUMERIC_COLUMNS = frozenset(HISTORY_COLUMNS) - {"stage"}


def _history_row(path, line: int, header: list[str], cells: list[str], numeric: list[int]) -> dict:
    if len(cells) != len(header):
        raise HistoryError(
            f"{path} line {line}: {len(cells)} cells where the header has {len(header)} "
            "(cut mid-line or edited)"
        )
    values = [_parse(cell) for cell in cells]
    for k in numeric:
        if isinstance(values[k], str) and values[k]:
            raise HistoryError(f"{path} line {line}: {header[k]} is {cells[k]!r}, not a number")
    return dict(zip(header, values, strict=True))


def _parse(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def open_for_resume(folder: str | os.PathLike) -> tuple[FileRecorder, dict]:
    """A recorder continuing ``folder`` and the checkpointed state to resume from.

    Rows and snapshots written after the checkpoint are dropped: the resumed run records them
    again.

    Raises
    ------
    ResumeError
        No checkpoint, or one that is truncated, corrupted, empty or not mpfem's (one line
        naming the file); a history.csv shorter than the checkpoint expects.
    HistoryError
        A malformed history.csv.
    """
    folder = Path(folder)
    if not (folder / CHECKPOINT).exists():
        raise ResumeError(
            f"{folder} holds no {CHECKPOINT}: nothing to resume (a run stopped before its "
            "first checkpoint leaves none); run it again with --overwrite"
        )
    state = read_checkpoint(folder / CHECKPOINT)
    n_rows = int(state.pop("_history_rows"))
    n_snapshots = int(state.pop("_snapshots"))
    rows = read_history(folder / HISTORY)[:n_rows] if (folder / HISTORY).exists() else []
    if len(rows) != n_rows:
        raise ResumeError(f"{folder / HISTORY} holds fewer rows than the checkpoint expects")
    snapshots = _read_pvd(folder / "fields" / "series.pvd")[:n_snapshots]
    if len(snapshots) != n_snapshots:
        raise ResumeError(
            f"{folder / 'fields' / 'series.pvd'} lists fewer snapshots than the checkpoint "
            f"expects ({n_snapshots}): the folder was edited; start the run again"
        )
    return FileRecorder(folder, rows=rows, snapshots=snapshots), state


_UNREADABLE = (
    ValueError,
    EOFError,
    KeyError,
    OSError,
    NotImplementedError,
    RuntimeError,
    OverflowError,
    struct.error,
    zipfile.BadZipFile,
    zlib.error,
)


def read_checkpoint(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The arrays of a checkpoint.npz that :meth:`FileRecorder.checkpoint` wrote.

    Raises
    ------
    ResumeError
        One line naming the file: unreadable as NPZ (truncated, corrupted, empty, pickled
        objects) or without the recorder's row and snapshot counts (not mpfem's).
    """
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ResumeError(f"{path} holds a single array, not an mpfem checkpoint (NPZ)")
        with data:
            state = {k: data[k] for k in data.files}
    except _UNREADABLE as e:  # zipfile and numpy's ways of failing on damaged or foreign bytes
        if isinstance(e, ResumeError):
            raise
        reason = " ".join(str(e).split())[:120] or type(e).__name__
        raise ResumeError(
            f"{path} is damaged or not a checkpoint ({reason}): start the run again "
            "(mpfem run SCENE -o FOLDER --overwrite)"
        ) from None
    for key in ("_history_rows", "_snapshots"):
        value = state.get(key)
        if value is None or value.shape != () or value.dtype.kind not in "iu" or value < 0:
            raise ResumeError(
                f"{path} has no row and snapshot counts: it is not an mpfem checkpoint"
            )
    return state


def _read_pvd(path: Path) -> list[tuple[float, str]]:
    if not path.exists():
        return []
    try:
        text = path.read_text(encoding="utf-8")
        found = re.findall(r'timestep="([^"]+)" file="([^"]+)"', text)
        return [(float(t), n) for t, n in found]
    except ValueError as e:  # not UTF-8, or a time that is not a number
        raise ResumeError(f"{path} is damaged ({type(e).__name__}): start the run again") from None


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
