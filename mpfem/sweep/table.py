"""A sweep's results as a table: ``summary.csv``, the printed table and the figures."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mpfem.analysis.density import pressure_at_density
from mpfem.fits import DOUBLE_LOG, FitError, fit_history
from mpfem.results.files import HISTORY, read_history
from mpfem.sweep.runs import SweepResult
from packings.io import atomic_write_bytes

DENSITY_LEVELS = (0.85, 0.90, 0.95)
PLOT_LEVEL = 0.90
# a run stopped at its target density reaches it to rounding; count that as reached
DENSITY_TOLERANCE = 1e-9


def level_column(level: float) -> str:
    """The summary.csv column of the punch pressure at relative density ``level``."""
    return f"punch_pressure_MPa_at_rho_{level:.2f}"


MEASURES = (
    "initial_relative_density",
    "final_relative_density",
    "peak_punch_pressure_MPa",
    *(level_column(level) for level in DENSITY_LEVELS),
    "doublelog_r_squared",
    "wall_time_s",
    "steps",
)


def loading_rows(result: SweepResult) -> list[dict]:
    """The run's history rows of the loading stage ([] if it has no history)."""
    path = result.folder / HISTORY
    if not path.exists():
        return []
    return [row for row in read_history(path) if row.get("stage") == "load"]


def level_pressures(rows: list[dict]) -> list[float | None]:
    """Punch pressure (MPa) at each of :data:`DENSITY_LEVELS`, linear between loading rows.

    :func:`mpfem.analysis.density.pressure_at_density` with :data:`DENSITY_TOLERANCE`: None
    where the loading never reaches a level or starts above it.
    """
    if not rows:
        return [None] * len(DENSITY_LEVELS)
    rho = np.array([row["relative_density"] for row in rows], dtype=float)
    pressure = np.array([row["punch_pressure_MPa"] for row in rows], dtype=float)
    return pressure_at_density(
        rho, pressure, DENSITY_LEVELS, tolerance=DENSITY_TOLERANCE, started_above="none"
    )


def _double_log_r_squared(rows: list[dict]) -> float | None:
    try:
        return fit_history(rows, DOUBLE_LOG).r_squared
    except FitError:
        return None


def result_row(result: SweepResult) -> dict[str, Any]:
    """One summary.csv row (values, None where unknown) of a run."""
    row: dict[str, Any] = {"id": result.id, **result.parameters}
    row.update(status=result.status, cached=result.cached, error=result.error)
    summary = result.summary or {}
    statistics = summary.get("statistics", {})
    rows = loading_rows(result)
    row["initial_relative_density"] = summary.get("model", {}).get("initial_relative_density")
    row["final_relative_density"] = summary.get("final", {}).get("relative_density")
    row["peak_punch_pressure_MPa"] = summary.get("peak", {}).get("punch_pressure_MPa")
    for level, pressure in zip(DENSITY_LEVELS, level_pressures(rows), strict=True):
        row[level_column(level)] = pressure
    row["doublelog_r_squared"] = _double_log_r_squared(rows) if rows else None
    row["wall_time_s"] = statistics.get("wall_time_s")
    row["steps"] = statistics.get("steps")
    return row


def cell(value: Any) -> str:
    """A CSV cell: empty for None, true/false, floats exact (repr), lists as JSON."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value)


def write_summary_csv(rows: list[dict], parameters: list[str], path: Path) -> None:
    """Write the rows as CSV (atomically): id, parameters, status, cached, error, measures."""
    columns = ["id", *parameters, "status", "cached", "error", *MEASURES]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([cell(row[column]) for column in columns])
    atomic_write_bytes(path, out.getvalue().encode())


def _short(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return cell(value)


def format_table(rows: list[dict], parameters: list[str]) -> str:
    """The sweep's table as text: id, parameters, status, densities, pressures (MPa), R^2."""
    columns = ["id", *parameters, "status", "cached", *MEASURES]
    titles = {
        "initial_relative_density": "rho0",
        "final_relative_density": "rho_end",
        "peak_punch_pressure_MPa": "P_peak",
        **{level_column(level): f"P@{level:.2f}" for level in DENSITY_LEVELS},
        "doublelog_r_squared": "R2_dlog",
        "wall_time_s": "wall_s",
    }
    table = [[titles.get(c, c) for c in columns]]
    table += [[_short(row[c]) for c in columns] for row in rows]
    widths = [max(len(line[k]) for line in table) for k in range(len(columns))]
    lines = ["  ".join(t.rjust(w) for t, w in zip(line, widths, strict=True)) for line in table]
    lines.insert(1, "-" * len(lines[0]))
    lines.append("pressures P in MPa at the peak and at relative densities 0.85, 0.90, 0.95")
    for row in rows:
        if row["error"]:
            lines.append(f"[{row['id']}] failed: {row['error']}")
    return "\n".join(lines)


def sweep_table(results: list[SweepResult], parameters: list[str]) -> str:
    """The printed table of a sweep's results (see :func:`format_table`)."""
    return format_table([result_row(result) for result in results], parameters)


def _label(parameters: dict[str, Any]) -> str:
    return ", ".join(f"{key}={_short(value)}" for key, value in parameters.items()) or "base"


def _numeric(values: list) -> bool:
    return all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values
    )


def draw_figures(
    results: list[SweepResult],
    rows: list[dict],
    vary: dict[str, list],
    output: Path,
    say: Callable[[str], None],
) -> None:
    """density_pressure.png of the completed runs; pressure_vs_<param>.png per numeric param."""
    from mpfem import plots

    completed = [(r, row) for r, row in zip(results, rows, strict=True) if r.status == "completed"]
    if not completed:
        say("no completed run: no figures drawn")
        return
    histories = [read_history(r.folder / HISTORY) for r, _ in completed]
    labels = [_label(r.parameters) for r, _ in completed]
    plots.plot_density_pressure(histories, output / "density_pressure.png", labels)
    column = level_column(PLOT_LEVEL)
    for key, values in vary.items():
        if not _numeric(list(values)):
            continue
        series: dict[str, tuple[list[float], list[float]]] = {}
        for result, row in completed:
            if row[column] is None:
                continue
            others = {k: v for k, v in result.parameters.items() if k != key}
            x, y = series.setdefault(_label(others) if others else key, ([], []))
            x.append(float(result.parameters[key]))
            y.append(row[column])
        if not series:
            say(f"no completed run reached rho = {PLOT_LEVEL:.2f}: pressure_vs_{key}.png not drawn")
            continue
        plots.plot_sweep_pressure(series, output / f"pressure_vs_{key}.png", key, PLOT_LEVEL)
