"""Parametric sweeps: many runs of one scene with varied values, in parallel through Dask.

The sweep file (TOML)::

    [sweep]
    scene = "base.toml"     # base scene file, relative to the sweep file (a valid scene itself)
    mode = "grid"           # "grid": every combination of the [vary] lists;
                            # "zip": the i-th values together (lists of equal length)
    workers = 2             # local worker processes (0: one per CPU core)
    scheduler = ""          # a dask.distributed scheduler address ("tcp://host:8786") to run
                            # on a cluster (pip install "mpfem[cluster]"); "" = local processes
    retry_failed = false    # rerun runs recorded as failed

    [generate]              # optional: build each run's packing with a packing recipe
    kind = "random"         # (packings.recipes) instead of the base scene's packing file.
    n = 20                  # Keys are the recipe's options, those of `mpfem pack KIND` (d-min
    diameter = 2.0          # or d_min alike), values as TOML gives them: true/false for flags
    seed = 1                # (vibrate = true), lists for bimodal and diameters, tables for mix
    material = "Cu"         # and density (mix = {soft = 0.25, hard = 0.75}). The recipe checks
                            # them and builds the packing, byte for byte as `mpfem pack` does.

    [vary]                  # dotted keys "<scene table>.<key>", "materials.<label>.<key>" or
    "contact.friction" = [0.0, 0.1, 0.2]    # "generate.<option>", each a non-empty list
    "generate.seed" = [1, 2]

Unknown tables or keys, a vary key whose table is neither a scene table nor ``generate``, empty
lists, unequal zip lengths, two runs with the same scene, a [generate] kind or option the
recipes do not know and an invalid base scene raise :class:`SweepError` before anything runs.
A bad value of one run (a negative friction, an invalid recipe option value) is not a sweep
error: that run is recorded as failed with the message and the others go on.

Each run gets the folder ``OUT/runs/<id>/`` holding what ``mpfem run`` writes: ``scene.toml``
(the base scene data with the run's values, ``[packing] file = "packing.json"``),
``packing.json`` (the base scene's packing file copied, or generated), ``history.csv``,
``summary.json``, ``fields/``, ``checkpoint.npz``, and ``error.txt`` when it failed. The id is
the first 12 hex digits of the sha256 of a canonical JSON (sorted keys) of the run's scene data
with the packing file replaced by the sha256 of the packing bytes, or by the generate dict: equal
scenes share an id, so a run is computed once whatever sweep asks for it (1 and 1.0 are
different values here).

Rerunning a sweep into the same OUT skips the runs whose summary.json says ``completed`` or
``max_steps``, and the failed ones unless ``retry_failed`` (then they start again from scratch);
a run folder with a checkpoint but no summary (a crash, an interrupt, a killed worker) resumes
from its checkpoint; any other run starts from scratch.

Runs are Dask tasks: locally ``dask.compute(..., scheduler="processes", num_workers=workers)``;
with a scheduler address, a ``distributed.Client`` (OUT must then be a folder that every worker
sees at the same path). Every task catches every Exception of its run, so one failure never
stops the sweep. Progress lines of the runs come from the worker processes, prefixed with the
run id.

At the end ``OUT/summary.csv`` holds one row per run: id, each varied parameter, status
(completed, failed, max_steps), cached (true if skipped), error, initial and final relative
density, peak punch pressure (MPa), the punch pressure at relative densities 0.85, 0.90, 0.95
(MPa, linear between loading rows, empty if not reached), the R^2 of the double-log fit of the
loading rows, wall time (s) and steps. ``OUT/density_pressure.png`` draws rho-P of the completed
runs, and ``OUT/pressure_vs_<key>.png`` the pressure at rho = 0.90 against each numeric varied
key (one line per combination of the other keys; not drawn if no run reached 0.90).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from mpfem.sweep.errors import SweepError
from mpfem.sweep.runs import SweepResult, cached_result, compute, folder_state
from mpfem.sweep.spec import (
    PlannedRun,
    SweepSpec,
    load_sweep,
    parse_sweep,
    plan_runs,
    run_id,
)
from mpfem.sweep.table import (
    draw_figures,
    format_table,
    result_row,
    sweep_table,
    write_summary_csv,
)

__all__ = [
    "PlannedRun",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "format_table",
    "load_sweep",
    "parse_sweep",
    "plan_runs",
    "run_id",
    "run_sweep",
    "sweep_table",
]


def run_sweep(
    spec: SweepSpec,
    output: str | os.PathLike,
    progress: Callable[[str], None] | None = print,
) -> list[SweepResult]:
    """Run a sweep into ``output`` (see the module docstring), skipping finished runs.

    Parameters
    ----------
    spec : SweepSpec
        The sweep (:func:`load_sweep`, :func:`parse_sweep` or built directly).
    output : path-like
        The sweep folder: created, or one an earlier sweep wrote (its runs are reused).
    progress : callable or None
        Receives the runs' progress lines (called in the worker processes, prefixed with the
        run id), what is skipped and the final table; None for silence.

    Returns
    -------
    list of SweepResult
        One per run, in the sweep's order (grid: the last vary key changes fastest).
    """
    runs = plan_runs(spec)
    output = Path(output)
    if output.exists() and any(output.iterdir()) and not (output / "runs").is_dir():
        raise SweepError(f"output folder {output} is not empty and holds no sweep (runs/)")
    (output / "runs").mkdir(parents=True, exist_ok=True)
    say = progress or _silent
    done: dict[str, SweepResult] = {}
    tasks = []
    for run in runs:
        folder = output / "runs" / run.id
        state = folder_state(folder)
        if state == "fresh" or state == "resume" or (state == "failed" and spec.retry_failed):
            tasks.append((run, folder, state == "resume"))
        else:
            done[run.id] = cached_result(run, folder, state)
            say(f"[{run.id}] {state} earlier: skipped")
    for result in compute(tasks, spec.workers, spec.scheduler, progress):
        done[result.id] = result
    results = [done[run.id] for run in runs]
    rows = [result_row(result) for result in results]
    parameters = list(spec.vary)
    write_summary_csv(rows, parameters, output / "summary.csv")
    draw_figures(results, rows, spec.vary, output, say)
    say(format_table(rows, parameters))
    return results


def _silent(line: str) -> None:
    """A progress callback that drops its line."""
