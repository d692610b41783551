"""Measured accuracy of the structured disc meshes: fineness -> punch-pressure error.

The tables are benchmark results, shipped as the data file ``mpfem/data/mesh_accuracy.json``
(read once, on first use) and written by ``python -u benchmarks/bench_speed_accuracy.py
[--rotation R] --no-explicit --write-data``, which names itself, its command line, the date and
the machine in each table. The benchmark presses the 16-disc tetragonal Cu compact of
examples/cu_tetragonal16.toml to rho = 0.96 by the implicit solver with increments of at most
0.02 mm: the largest relative error of the punch pressure at rho = 0.80, 0.85, 0.90, 0.95
(meshed-area density) against the run at the reference fineness (24) with the same mesh
rotation. One table per charted ``[mesh] rotation``.

Rotation 0 (a node of every disc at 0, 90, 180, 270 degrees) makes every contact of the lattice
start vertex against vertex; node-to-segment contact then engages in jumps and P(rho) rises in
steps of up to 50% whose densities move with the mesh, so the error does not fall with the
fineness (fineness 20 is 9.8% off fineness 24, fineness 32 5.4%). A quarter-spacing turn puts
each vertex of one disc opposite the middle of its neighbour's facet: P(rho) is smooth and the
error falls with the fineness (fineness 32 differs from 24 by up to 2.13%). The implicit solver
does not converge on turned meshes coarser than fineness 12 with its default 20 Newton
iterations (the turned polygons start a few micrometres apart, and the loose compact's first
contacts do not settle), so the table for rotation 0.25 begins at 12. Random packings have
contacts in every direction, where neither table's numbers apply; they are the best figures
measured, on the worst case for the mesh.

:func:`read_measured` is the reader of every measured data file of ``mpfem/data`` (also the
cost constants of :mod:`mpfem.plan`): JSON with the numbers and a ``measured`` block naming the
benchmark, its command line, the date and the machine. A missing or malformed file raises
:class:`MeasuredDataError` naming the file and the problem.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

# the folder of the package's data files (shipped as package data, see mpfem/data/README.md)
DATA_DIR = Path(__file__).resolve().parents[1] / "data"
# the provenance every measured data file names (its "measured" block)
PROVENANCE_KEYS = ("benchmark", "command", "date", "machine")
ACCURACY_FILE = "mesh_accuracy.json"
# the benchmark that writes each kind of measured data file (with --write-data)
WRITERS = {
    "mesh_accuracy": "benchmarks/bench_speed_accuracy.py",
    "plan_costs": "benchmarks/bench_speed_accuracy.py",
    "memory_costs": "benchmarks/bench_memory.py",
    "plan_notes": "benchmarks/bench_unit_cell.py and benchmarks/bench_disc_rotation.py",
}


class MeasuredDataError(ValueError):
    """A measured data file of mpfem/data is missing or malformed."""


def read_measured(path: str | Path, kind: str) -> dict:
    """The content of the measured data file ``path`` (JSON) of ``kind`` (its "kind" entry).

    Raises MeasuredDataError naming the file if it is missing, is no JSON object, names
    another kind, or lacks the provenance (benchmark, command, date, machine): a "measured"
    block in every entry of its "tables" if it has tables, else at its top."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MeasuredDataError(
            f"measured data file {path} is missing (it ships with mpfem in mpfem/data; "
            f"{WRITERS.get(kind, 'its benchmark')} --write-data writes it)"
        ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise MeasuredDataError(f"measured data file {path} is no valid JSON: {error}") from None
    if not isinstance(data, dict):
        raise MeasuredDataError(f"measured data file {path} must hold a JSON object")
    if data.get("kind") != kind:
        raise MeasuredDataError(
            f"measured data file {path} holds kind {data.get('kind')!r}, expected {kind!r}"
        )
    tables = data.get("tables")
    if tables is None:
        blocks = [data.get("measured")]
    elif isinstance(tables, list) and all(isinstance(t, dict) for t in tables):
        blocks = [t.get("measured") for t in tables]
    else:
        raise MeasuredDataError(f"measured data file {path}: 'tables' must be a list of objects")
    for block in blocks:
        if not isinstance(block, dict) or any(key not in block for key in PROVENANCE_KEYS):
            raise MeasuredDataError(
                f"measured data file {path}: every 'measured' block must name "
                f"{', '.join(PROVENANCE_KEYS)}"
            )
    return data


def measured_number(value: object, what: str, path: str | Path) -> float:
    """``value`` as a finite float, else MeasuredDataError naming ``what`` and the file."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MeasuredDataError(f"measured data file {path}: {what} must be a finite number, "
                                f"got {value!r}")  # fmt: skip
    return float(value)


def parse_accuracy(data: dict, path: str | Path) -> tuple[float, dict[float, dict[float, float]]]:
    """(reference fineness, {rotation: {fineness: largest relative error}}) of the content of
    a mesh accuracy file (:func:`read_measured` of kind "mesh_accuracy"); MeasuredDataError
    for a malformed table (no pairs, a fineness <= 0, a negative error, a rotation twice,
    tables of different reference fineness)."""
    tables: dict[float, dict[float, float]] = {}
    references = set()
    if not isinstance(data.get("tables"), list) or not data["tables"]:
        raise MeasuredDataError(f"measured data file {path}: 'tables' must be a non-empty list")
    for table in data["tables"]:
        try:
            rotation = measured_number(table["rotation"], "a table's rotation", path)
            reference = measured_number(table["reference_fineness"], "reference_fineness", path)
            pairs = table["errors"]
        except (KeyError, TypeError):
            raise MeasuredDataError(
                f"measured data file {path}: every table needs rotation, reference_fineness "
                "and errors ([fineness, error] pairs)"
            ) from None
        if rotation in tables:
            raise MeasuredDataError(f"measured data file {path}: rotation {rotation:g} twice")
        if not isinstance(pairs, list) or not pairs:
            raise MeasuredDataError(
                f"measured data file {path}: the table of rotation {rotation:g} has no errors"
            )
        errors = {}
        for pair in pairs:
            if not isinstance(pair, list) or len(pair) != 2:
                raise MeasuredDataError(
                    f"measured data file {path}: errors of rotation {rotation:g} must be "
                    f"[fineness, error] pairs, got {pair!r}"
                )
            fineness = measured_number(pair[0], "a fineness", path)
            error = measured_number(pair[1], "an error", path)
            if fineness <= 0.0 or error < 0.0 or fineness in errors:
                raise MeasuredDataError(
                    f"measured data file {path}: rotation {rotation:g} needs distinct "
                    f"finenesses > 0 and errors >= 0, got {pair!r}"
                )
            errors[fineness] = error
        tables[rotation] = errors
        references.add(reference)
    if len(references) != 1:
        raise MeasuredDataError(
            f"measured data file {path}: the tables have different reference finenesses "
            f"{sorted(references)}"
        )
    return references.pop(), tables


def measured_values(data: dict, names: tuple[str, ...], path: str | Path) -> dict[str, float]:
    """The measured constants ``names`` of the content of a constants file (:func:`
    read_measured`: {"values": {name: {"value": number, ...}}}) as floats; MeasuredDataError
    naming the file and the constant if one is missing or not a finite number."""
    values = data.get("values")
    if not isinstance(values, dict):
        raise MeasuredDataError(f"measured data file {path}: 'values' must be an object")
    missing = [name for name in names if not isinstance(values.get(name), dict)]
    if missing:
        raise MeasuredDataError(f"measured data file {path} lacks {', '.join(missing)}")
    return {name: measured_number(values[name].get("value"), name, path) for name in names}


@functools.cache
def load_values(path: str | Path, kind: str, names: tuple[str, ...]) -> dict[str, float]:
    """The measured constants ``names`` of the file ``path`` of ``kind``, read once."""
    return measured_values(read_measured(path, kind), names, path)


@functools.cache
def load_accuracy(
    path: str | Path = DATA_DIR / ACCURACY_FILE,
) -> tuple[float, dict[float, dict[float, float]]]:
    """The measured accuracy tables of ``path`` (default: the package's), read once:
    (reference fineness, {rotation: {fineness: largest relative error}})."""
    return parse_accuracy(read_measured(path, "mesh_accuracy"), path)


def __getattr__(name: str) -> object:
    """The measured tables as module attributes, read on first use (so that a missing data
    file fails where a table is needed, with its MeasuredDataError): REFERENCE_FINENESS, the
    fineness of the reference runs; ACCURACY_TABLES, rotation (fraction of the boundary node
    spacing) -> {fineness: largest relative error}."""
    if name == "REFERENCE_FINENESS":
        return load_accuracy()[0]
    if name == "ACCURACY_TABLES":
        return load_accuracy()[1]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# The scene defaults (mpfem.scene.MeshSpec) follow from these tables: the cheapest charted
# setting within 2% is fineness 20 at rotation 0.25; the turn is the default from
# TURNED_FROM_FINENESS on, where the implicit solver converges on turned meshes.
DEFAULT_FINENESS = 20.0
DEFAULT_ROTATION = 0.25
TURNED_FROM_FINENESS = 12.0


def default_rotation(fineness: float) -> float:
    """The [mesh] rotation a scene gets when it names none: DEFAULT_ROTATION from fineness
    TURNED_FROM_FINENESS on, 0 below (where turned meshes stall the implicit solver)."""
    return DEFAULT_ROTATION if fineness >= TURNED_FROM_FINENESS else 0.0


def accuracy_table(rotation: float = 0.0) -> dict[float, float] | None:
    """The measured fineness -> error table of a mesh ``rotation``, None where none was
    measured."""
    return load_accuracy()[1].get(float(rotation))


def expected_error(fineness: float, rotation: float = 0.0) -> float | None:
    """Largest relative punch-pressure error at ``fineness`` and ``rotation``, interpolated
    linearly in the measured table (None outside its range or for an unmeasured rotation)."""
    table = accuracy_table(rotation)
    if not table:
        return None
    measured = sorted(table)
    if not measured[0] <= fineness <= measured[-1]:
        return None
    return float(np.interp(fineness, measured, [table[f] for f in measured]))


def cheapest_fineness(accuracy: float, rotation: float = 0.0) -> float | None:
    """The smallest measured fineness at ``rotation`` whose error is within ``accuracy``
    (relative, 0.02 = 2%); None if none is, or the rotation was not measured."""
    table = accuracy_table(rotation) or {}
    within = [f for f in sorted(table) if table[f] <= accuracy]
    return within[0] if within else None


def best_charted(accuracy: float) -> tuple[float, float, float] | None:
    """The cheapest (rotation, fineness, error) over all measured tables that is within
    ``accuracy``, the smallest fineness first; None if no table reaches it."""
    tables = load_accuracy()[1]
    found = []
    for rotation in sorted(tables):
        fineness = cheapest_fineness(accuracy, rotation)
        if fineness is not None:
            found.append((fineness, rotation, tables[rotation][fineness]))
    if not found:
        return None
    fineness, rotation, error = min(found)
    return rotation, fineness, error
