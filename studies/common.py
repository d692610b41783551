"""What the studies share: scene building, cached runs, density lookups, particle kinematics.

The studies are applications of the ``mpfem`` and ``packings`` libraries. Each study's compute
script builds its packings and scenes here, runs them into ``OUT/<case>/`` (a normal run folder,
see :mod:`mpfem.results.files`) and writes its derived numbers to ``OUT/results.json``; figure
scripts read those folders only. Units as in the library: mm, MPa, s, g/cm^3.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

import packings
import packings.io
from mpfem.analysis import RunOutput, Snapshot, pressure_at_density, read_run
from mpfem.compaction import run_scene
from mpfem.fits import fit_double_log, fit_heckel
from mpfem.fits.history import history_points
from mpfem.results.files import read_history
from mpfem.results.run_folder import open_run_folder
from mpfem.scene import (
    ContactSpec,
    ExplicitOptions,
    LoadingSpec,
    MaterialSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    SceneError,
    SolverSpec,
    build_scene,
    parse_scene,
)
from packings.io import atomic_write_bytes

COMPLETED = ("completed", "max_steps")
PACKING_FILE = "packing.json"  # the packing of a run folder, beside its scene.toml
# the particles' contact geometry of the studies: faceted, the one their READMEs' numbers and
# the trend tests were measured with; the scene default (smooth) comes with the paper-size runs
STUDY_SURFACE = "faceted"


def study_scene(
    materials: dict[str, MaterialSpec],
    *,
    contact: ContactSpec,
    mesh: MeshSpec,
    loading: LoadingSpec,
    solver: SolverSpec,
    output: OutputSpec,
) -> Scene:
    """A study's scene (:func:`mpfem.scene.build_scene`) for the packing file ``packing.json``
    beside it (:func:`run_case` writes both into the run folder)."""
    return build_scene(
        PACKING_FILE,
        materials,
        contact=contact,
        mesh=mesh,
        loading=loading,
        solver=solver,
        output=output,
    )


def run_case(
    folder: str | os.PathLike,
    scene: Scene | str,
    packing: packings.Packing,
    progress: Callable[[str], None] | None = print,
) -> dict:
    """Run one compaction into ``folder`` unless the same scene and packing already finished there.

    ``scene``: a :class:`~mpfem.scene.Scene` whose packing is the folder's ``packing.json``
    (:func:`study_scene`), or its scene TOML text. A folder holding a ``scene.toml`` that reads
    to an equal scene (whatever its formatting: a folder written from TOML text by an earlier
    version is recognised) and the same ``packing.json``, with a summary whose status is
    completed, is reused as it is; one with the same inputs and a checkpoint but no final
    summary (an interrupted run) is resumed; anything else is replaced by a fresh run, if mpfem
    made it (:func:`mpfem.results.run_folder.open_run_folder` refuses other folders, and one
    another process writes; the earlier run stays until the new one's first checkpoint).

    Returns
    -------
    dict
        The run's summary. A failed run raises its :class:`~mpfem.compaction.CompactionError`.
    """
    folder = Path(folder)
    if isinstance(scene, str):
        scene_text = scene
        scene = parse_scene(scene_text, base=folder)
    else:
        scene = replace(scene, packing_file=folder / PACKING_FILE)
        scene_text = scene.to_toml(base=folder)
        scene = parse_scene(scene_text, base=folder)  # the run reads what the folder holds
    packing_bytes = packings.io.dumps(packing).encode()  # exactly what packings.save writes
    same_inputs = (
        _stored_scene(folder) == scene
        and (folder / PACKING_FILE).is_file()
        and (folder / PACKING_FILE).read_bytes() == packing_bytes
    )
    summary = _read_summary(folder) if same_inputs else None
    if summary is not None and summary.get("status") in COMPLETED:
        if progress is not None:
            progress(f"{folder.name}: reusing the finished run in {folder}")
        return summary
    prefixed = None if progress is None else (lambda line: progress(f"{folder.name}: {line}"))
    if same_inputs and (folder / "checkpoint.npz").is_file() and summary is None:
        # same_inputs: a run of an mpfem before markers, with these inputs, is adopted
        with open_run_folder(folder, resume=True, adopt_unmarked=True) as opened:
            if progress is not None:
                progress(f"{folder.name}: resuming from step {int(opened.state.get('step', -1))}")
            return run_scene(scene, opened.recorder, resume=opened.state, progress=prefixed)
    with open_run_folder(folder, overwrite=True, keep_failed=True) as opened:
        opened.write_inputs(scene_text, packing_bytes)
        # an earlier run stays in folder until the first checkpoint: read the new packing
        scene = parse_scene(scene_text, base=opened.folder)
        return run_scene(scene, opened.recorder, resume=None, progress=prefixed)


def run_cases(
    cases: dict[str, tuple[Path, Scene, packings.Packing]],
    jobs: int = 1,
    progress: Callable[[str], None] | None = print,
) -> dict[str, dict]:
    """Run several independent cases (:func:`run_case` each: {name: (folder, scene, packing)});
    returns {name: summary} in the order given.

    ``jobs`` > 1 runs that many cases at once, each in its own process with one numba thread:
    an implicit increment spends about half its time in SuperLU's serial factorisation, so two
    cases side by side use two cores better than one case on both (its element loops gain
    1.11x, benchmarks/bench_threads.py). Measured on this 2-core machine (2026-12-25, nearly
    alone): cu_packings_2d's full-size tetragonal and HCP runs took 89.6 s one after the other
    (two numba threads) and 52.0 s with ``--jobs 2``, 1.72 times faster, bounded by the longer
    case. Processes are spawned, not forked, so no worker inherits the parent's numba threads.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if jobs == 1 or len(cases) == 1:
        return {
            name: run_case(folder, scene, packing, progress=progress)
            for name, (folder, scene, packing) in cases.items()
        }
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(jobs, mp_context=context, initializer=_one_numba_thread) as pool:
        futures = {
            name: pool.submit(run_case, folder, scene, packing, progress)
            for name, (folder, scene, packing) in cases.items()
        }
        return {name: future.result() for name, future in futures.items()}


def _one_numba_thread() -> None:
    import numba

    numba.set_num_threads(1)


def add_jobs_option(parser) -> None:
    """Add ``--jobs N`` (cases run at once, :func:`run_cases`) to a compute script's parser."""
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="cases run at once, each in its own process on one core (default 1)",
    )


def _stored_scene(folder: Path) -> Scene | None:
    """The scene of ``folder/scene.toml``, None where there is none or it does not read."""
    path = folder / "scene.toml"
    if not path.is_file():
        return None
    try:
        return parse_scene(path.read_text(), base=folder)
    except SceneError:
        return None


def _read_summary(folder: Path) -> dict | None:
    path = folder / "summary.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return None


def explicit_solver(target_time_step: float) -> SolverSpec:
    """The studies' solver: explicit, F-bar quads, mass scaling to ``target_time_step`` s (0:
    none)."""
    return SolverSpec(options=ExplicitOptions(element="fbar", target_time_step=target_time_step))


def solver_and_surface(kind: str, target_time_step: float) -> tuple[SolverSpec, str]:
    """A study size's solver and contact surface: ``kind`` "explicit", the studies' explicit
    solver (:func:`explicit_solver`, mass scaling to ``target_time_step`` s) with
    :data:`STUDY_SURFACE`; "default", the scene defaults for a quasi-static scene (implicit
    backward-Euler dynamics with automatic mass scaling, the smooth contact surface)."""
    if kind == "default":
        return SolverSpec(), ContactSpec().surface
    if kind == "explicit":
        return explicit_solver(target_time_step), STUDY_SURFACE
    raise ValueError(f"a study's solver is 'explicit' or 'default', got {kind!r}")


def add_fineness_option(parser) -> None:
    """Add ``--fineness F`` to a compute script's parser: its value overrides the study size's
    mesh fineness through :func:`size_with_fineness` (None: the size as it is)."""
    parser.add_argument(
        "--fineness",
        type=float,
        help="override the size's mesh fineness (and scale its target time step with it)",
    )


def size_with_fineness(size, fineness: float | None):
    """``size`` (a study's frozen Size dataclass) at mesh ``fineness``, None: unchanged.

    The mass-scaling target step scales with the element size, so the added mass stays that of
    ``size``.
    """
    if not fineness:
        return size
    step = size.target_time_step * size.fineness / fineness
    return replace(size, fineness=fineness, target_time_step=step)


def full_size_results(study: str) -> tuple[Path, dict | None]:
    """Where a study's full-size ``results.json`` lies and what it holds (None: not there).

    The folder is ``$MPFEM_STUDY_RUNS/<study>``, by default ``runs/<study>`` in the repository,
    where each study README's full-size command writes it. The ``-m study`` tests read it.
    """
    root = Path(os.environ.get("MPFEM_STUDY_RUNS", Path(__file__).parent.parent / "runs"))
    path = root / study / "results.json"
    return path, json.loads(path.read_text()) if path.is_file() else None


def write_json(path: str | os.PathLike, data: dict) -> None:
    """Write ``data`` as indented JSON, atomically (non-finite numbers become null)."""
    atomic_write_bytes(Path(path), json.dumps(_finite(data), indent=1).encode())


def _finite(value):
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def loading_curve(folder: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Relative density (-) and punch pressure (MPa) of a run's loading rows."""
    return history_points(read_history(Path(folder) / "history.csv"), "load")


def quasi_static_start(folder: str | os.PathLike, limit: float = 0.05) -> int:
    """Index (in the loading rows) from which kinetic / internal energy stays at or below ``limit``.

    The project's quasi-static criterion (KE / IE <= 5%); an explicit run's start-up, while the
    first contacts form and the internal energy is still tiny, does not meet it.
    """
    rows = [r for r in read_history(Path(folder) / "history.csv") if r["stage"] == "load"]
    kinetic = np.array([float(r["kinetic_energy"]) for r in rows])
    internal = np.array([float(r["internal_energy"]) for r in rows])
    dynamic = np.flatnonzero(kinetic > limit * internal)
    return int(dynamic[-1] + 1) if dynamic.size else 0


def read_rows(folder: str | os.PathLike) -> list[dict]:
    """A run's history rows (every stage)."""
    return read_history(Path(folder) / "history.csv")


def density_at(rho: np.ndarray, pressure: np.ndarray, levels) -> list[float | None]:
    """Relative density where the loading pressure first reaches each level, MPa (None: never).

    Linear interpolation between the two rows around the first crossing.
    """
    return pressure_at_density(pressure, rho, levels, started_above="first")


def pressure_at(rho: np.ndarray, pressure: np.ndarray, levels) -> list[float | None]:
    """Punch pressure (MPa) where the loading curve first reaches each density (None: never).

    Linear interpolation between the two rows around the first crossing; a curve that starts
    at or past a level gives its first row's value there
    (:func:`mpfem.analysis.pressure_at_density`).
    """
    return pressure_at_density(rho, pressure, levels, started_above="first")


def fits(
    rho: np.ndarray, pressure: np.ndarray, p_min: float = 1.0, initial_density: float | None = None
) -> dict:
    """Double-log and Heckel fits of a loading curve above ``p_min`` MPa.

    ``initial_density`` is the double-log law's rho0 (default rho[0]). Returns
    ``{"doublelog": {"R2", "m", "M"}, "heckel": {"R2", "K", "A"}}`` (M in MPa, K in 1/MPa).
    """
    rho0 = float(rho[0]) if initial_density is None else initial_density
    double_log = fit_double_log(rho, pressure, initial_density=rho0, p_min=p_min)
    heckel = fit_heckel(rho, pressure, p_min=p_min)
    dl = {p.name: p.value for p in double_log.parameters}
    hk = {p.name: p.value for p in heckel.parameters}
    return {
        "doublelog": {"R2": double_log.line.r_squared, **dl},
        "heckel": {"R2": heckel.line.r_squared, **hk},
    }


def snapshot_index_at_density(run: RunOutput, density: float, stage: str = "load") -> int:
    """Index of the ``stage`` snapshot whose relative density is nearest ``density``."""
    best, best_gap = -1, math.inf
    for k, (time_s, _) in enumerate(run.snapshot_files):
        row = run.history_row_at(time_s)
        if row is None or row.get("stage") != stage:
            continue
        gap = abs(float(row["relative_density"]) - density)
        if gap < best_gap:
            best, best_gap = k, gap
    if best < 0:
        raise ValueError(f"{run.folder}: no {stage!r} snapshot")
    return best


def snapshot_density(run: RunOutput, index: int) -> float:
    """Relative density of the history row of snapshot ``index``."""
    row = run.history_row_at(run.snapshot_files[index][0])
    return float(row["relative_density"])


def non_affine_displacement(start: Snapshot, now: Snapshot) -> np.ndarray:
    """Per-particle centroid displacement not explained by uniform die compaction, mm.

    Uniform (affine) compaction of the cavity from height H0 to H maps a centroid (X, Y) to
    (X, Y H / H0) (bottom punch at y = 0, walls fixed). The distance of each particle's
    centroid from that image measures how far it moved relative to its neighbours: sliding,
    rolling and rearrangement, not the deformation every particle shares.
    """
    ratio = now.cavity_height / start.cavity_height
    image = start.body_centroids * np.array([1.0, ratio])
    return np.linalg.norm(now.body_centroids - image, axis=1)


def open_run(folder: str | os.PathLike) -> RunOutput:
    """The run output folder, opened for analysis (:func:`mpfem.analysis.read_run`)."""
    return read_run(folder)
