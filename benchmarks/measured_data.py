"""Writers of the measured data files of mpfem/data (the benchmarks' ``--write-data``).

Each file holds the numbers and a ``measured`` block: the benchmark that wrote it (its path and
command line), the date (UTC) and the machine (CPU model, cores, Python, numpy and numba
versions). The library reads them with :func:`mpfem.mesh.accuracy.read_measured` (the plan
notes through :func:`mpfem.plan.plan_notes`); every writer here writes atomically (a temporary
file in the same folder, then ``os.replace``), so a reader never sees half a file.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import shlex
import sys
import tempfile
from pathlib import Path

from mpfem.mesh.accuracy import ACCURACY_FILE, DATA_DIR, parse_accuracy, read_measured

PLAN_COSTS_FILE = "plan_costs.json"
MEMORY_COSTS_FILE = "memory_costs.json"
PLAN_NOTES_FILE = "plan_notes.json"
PLAN_NOTES_DESCRIPTION = (
    "measured figures the notes of mpfem plan quote (mpfem.plan.plan_notes): the accuracy and "
    "cost of a lattice's column cell against its compact, and the explicit-implicit difference "
    "of lattice runs on turned and on unturned meshes; one part per measurement, each naming "
    "its own"
)


def machine() -> dict:
    """The machine this process runs on: CPU model, logical cores, Python, numpy, numba."""
    import numba
    import numpy

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
    }


def measured_block(benchmark: str, command: str | None = None, **extra) -> dict:
    """The provenance of a measurement made now by ``benchmark`` (repository path): its
    command line (default: this process's), today's UTC date, this machine; plus ``extra``
    entries (e.g. a note)."""
    return {
        "benchmark": benchmark,
        "command": command or "python " + shlex.join(sys.argv),
        "date": datetime.datetime.now(datetime.timezone.utc).date().isoformat(),
        "machine": machine(),
        **extra,
    }


def write_json_atomic(path: str | Path, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` atomically (floats as their shortest repr, exact)."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            json.dump(data, out, indent=1)
            out.write("\n")
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def write_accuracy_table(
    rotation: float,
    errors: dict[float, float],
    reference_fineness: float,
    measured: dict,
    path: str | Path = DATA_DIR / ACCURACY_FILE,
    note: str = "",
) -> None:
    """Put the table of mesh ``rotation`` ({fineness: largest relative error}) measured
    against ``reference_fineness`` into the accuracy file ``path``: it replaces the table of
    that rotation and keeps the others (each names its own measurement)."""
    path = Path(path)
    tables = []
    if path.exists():
        tables = [
            t
            for t in read_measured(path, "mesh_accuracy")["tables"]
            if float(t["rotation"]) != float(rotation)
        ]
    table = {
        "rotation": float(rotation),
        "reference_fineness": float(reference_fineness),
        "errors": [[float(f), float(errors[f])] for f in sorted(errors)],
        "measured": measured,
    }
    if note:
        table["note"] = note
    tables = sorted([*tables, table], key=lambda t: float(t["rotation"]))
    data = {
        "kind": "mesh_accuracy",
        "description": "largest relative punch-pressure error at rho = 0.80, 0.85, 0.90, 0.95 "
        "of the 16-disc tetragonal Cu compact (implicit, increments <= 0.02 mm) against the "
        "reference fineness at the same [mesh] rotation (mpfem.mesh.accuracy)",
        "tables": tables,
    }
    parse_accuracy(data, path)  # refuse to write what the library would refuse to read
    write_json_atomic(path, data)


def write_values(
    path: str | Path,
    kind: str,
    description: str,
    values: dict[str, dict],
    measured: dict,
) -> None:
    """Write the measured constants ``values`` ({name: {"value": number, "unit": ..., "how":
    ...}}) of ``kind`` to ``path`` with the provenance ``measured``."""
    for name, entry in values.items():
        if not isinstance(entry.get("value"), (int, float)):
            raise ValueError(f"{name}: a measured value must be a number, got {entry!r}")
    data = {"kind": kind, "description": description, "measured": measured, "values": values}
    write_json_atomic(path, data)


def write_measured_values(
    path: str | Path,
    kind: str,
    description: str,
    measured_now: dict[str, dict],
    measured: dict,
) -> None:
    """Write the constants ``measured_now`` ({name: {"value", "unit", "how"}}) of ``kind``
    to ``path`` with the provenance ``measured``, keeping the constants of the existing file
    that this run did not measure: each kept one gets a "carried_over_from" entry naming the
    measurement it came from (its file's benchmark, command and date)."""
    path = Path(path)
    values = dict(measured_now)
    if path.exists():
        old = read_measured(path, kind)
        source = {key: old["measured"][key] for key in ("benchmark", "command", "date")}
        for name, entry in old.get("values", {}).items():
            if name not in values:
                values[name] = {
                    **entry,
                    "carried_over_from": entry.get("carried_over_from", source),
                }
    write_values(path, kind, description, values, measured)


def write_plan_notes_part(
    part: str,
    description: str,
    values: dict[str, dict],
    measured: dict,
    path: str | Path = DATA_DIR / PLAN_NOTES_FILE,
) -> None:
    """Put the measured figures ``values`` ({name: {"value": number, "unit": ..., "how":
    ...}}) of ``part`` (a key of mpfem.plan.PLAN_NOTE_PARTS, described by ``description``)
    into the plan notes file ``path``: it replaces that part and keeps the others (each names
    its own measurement). The result is checked with the library's parser first, so a part
    with a missing or non-numeric figure raises MeasuredDataError and nothing is written."""
    from mpfem.plan import PLAN_NOTE_PARTS, parse_plan_notes

    path = Path(path)
    tables = []
    if path.exists():
        tables = [t for t in read_measured(path, "plan_notes")["tables"] if t.get("part") != part]
    table = {"part": part, "description": description, "measured": measured, "values": values}
    data = {"kind": "plan_notes", "description": PLAN_NOTES_DESCRIPTION, "tables": [*tables, table]}
    parse_plan_notes(data, path, complete=False)  # refuse what the library would refuse to read
    data["tables"].sort(key=lambda t: list(PLAN_NOTE_PARTS).index(t["part"]))
    write_json_atomic(path, data)
