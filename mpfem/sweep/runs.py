"""Running a sweep: the cache of run folders, one run as a Dask task, the local or cluster pool.

A run folder ``OUT/runs/<id>/`` is in one of these states (:func:`folder_state`):

- ``summary.json`` with status ``completed`` or ``max_steps`` and no ``error.txt``: done, skipped;
- ``error.txt``, or ``summary.json`` with status ``failed``: failed, skipped unless
  ``retry_failed`` (then it is run again from scratch);
- ``checkpoint.npz`` without ``summary.json`` (a crashed or interrupted run): resumed from
  the checkpoint (:func:`mpfem.results.files.open_for_resume`);
- anything else (absent, or stopped before its first checkpoint): run from scratch.

A run folder is opened by :func:`mpfem.results.run_folder.open_run_folder`, as ``mpfem run``
opens its own (the rules of :mod:`mpfem.results.folder`): only a folder carrying its marker is
replaced (atomically, at the new run's first checkpoint), a folder another process is writing
is refused (and gets no error.txt), a resumed folder's inputs must be those it started with.
A run that fails before its first checkpoint leaves its inputs and error.txt in the folder.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

from mpfem.results.files import CHECKPOINT
from mpfem.results.folder import FolderError
from mpfem.results.run_folder import open_run_folder
from mpfem.scene import load_scene
from mpfem.sweep.errors import SweepError
from mpfem.sweep.generate import generate_packing
from mpfem.sweep.spec import PACKING_FILE, PlannedRun
from packings.io import atomic_write_bytes

ERROR_FILE = "error.txt"
SUMMARY_FILE = "summary.json"
FINISHED = ("completed", "max_steps")


@dataclass(frozen=True)
class SweepResult:
    """The outcome of one run of a sweep.

    Attributes
    ----------
    id : str
        The run's id (12 hex digits, see :func:`mpfem.sweep.run_id`).
    parameters : dict
        Its varied values, ``{vary key: value}``.
    folder : Path
        Its run folder ``OUT/runs/<id>/``.
    status : str
        ``"completed"``, ``"max_steps"`` or ``"failed"``.
    cached : bool
        True if an earlier sweep had finished it and it was skipped.
    error : str or None
        The failure's message (``error.txt``).
    summary : dict or None
        Its ``summary.json`` (None if the run failed before writing one).
    """

    id: str
    parameters: dict[str, Any]
    folder: Path
    status: str
    cached: bool
    error: str | None
    summary: dict | None


def read_summary(folder: Path) -> dict | None:
    """A run folder's summary.json, or None if it has none (or an unreadable one)."""
    try:
        return json.loads((folder / SUMMARY_FILE).read_text())
    except (OSError, ValueError):
        return None


def folder_state(folder: Path) -> str:
    """``"completed"``, ``"max_steps"``, ``"failed"``, ``"resume"`` or ``"fresh"`` (see above)."""
    summary = read_summary(folder)
    if (folder / ERROR_FILE).exists() or (summary and summary.get("status") == "failed"):
        return "failed"
    if summary and summary.get("status") in FINISHED:
        return summary["status"]
    if (folder / CHECKPOINT).exists():
        return "resume"
    return "fresh"


def cached_result(run: PlannedRun, folder: Path, state: str) -> SweepResult:
    """The result of a run an earlier sweep finished (state completed, max_steps or failed)."""
    error = None
    if state == "failed":
        try:
            error = (folder / ERROR_FILE).read_text().strip()
        except OSError:
            error = (read_summary(folder) or {}).get("error", "failed")
    return SweepResult(run.id, run.parameters, folder, state, True, error, read_summary(folder))


def execute_run(
    run: PlannedRun,
    folder: str,
    resume: bool,
    progress: Callable[[str], None] | None,
) -> SweepResult:
    """Run one planned run into ``folder`` (a Dask task): never raises on the run's failure.

    Every Exception of the run becomes a failed result whose message is also written to
    ``folder/error.txt`` (atomically), so one failure never stops the sweep; a folder refused
    by :mod:`mpfem.results.folder` (not made by mpfem, or being written by another process) is
    left untouched and the run is tried again by the next sweep.
    """
    folder_path = Path(folder)
    say = _prefixed(progress, run.id)
    try:
        summary = _run(run, folder_path, resume, say)
    except Exception as error:
        message = f"{type(error).__name__}: {error}"
        if not isinstance(error, FolderError):
            atomic_write_bytes(folder_path / ERROR_FILE, (message + "\n").encode())
        say(f"failed: {message}")
        return SweepResult(
            run.id, run.parameters, folder_path, "failed", False, message, read_summary(folder_path)
        )
    say(f"{summary['status']}")
    return SweepResult(run.id, run.parameters, folder_path, summary["status"], False, None, summary)


def _prefixed(progress: Callable[[str], None] | None, prefix: str) -> Callable[[str], None]:
    def say(line: str) -> None:
        if progress is not None:
            progress(f"[{prefix}] {line}")
            sys.stdout.flush()  # worker processes: show lines as they come

    return say


def _run(run: PlannedRun, folder: Path, resume: bool, say: Callable[[str], None]) -> dict:
    from mpfem.compaction import run_scene

    if resume:
        # a folder of an mpfem before markers is adopted if its inputs are as planned
        adopt = _holds_planned_inputs(run, folder)
        with open_run_folder(folder, resume=True, adopt_unmarked=adopt) as opened:
            scene = load_scene(folder / "scene.toml")
            say(f"resuming from step {int(opened.state.get('step', -1))}")
            return run_scene(scene, opened.recorder, resume=opened.state, progress=say)
    with open_run_folder(folder, overwrite=True, keep_failed=True) as opened:
        atomic_write_bytes(opened.folder / "scene.toml", tomli_w.dumps(run.scene).encode())
        scene = load_scene(opened.folder / "scene.toml")
        if run.packing is not None:
            atomic_write_bytes(opened.folder / PACKING_FILE, run.packing)
        else:
            generate_packing(run.generate, opened.folder / PACKING_FILE, say)
        opened.seal()
        return run_scene(scene, opened.recorder, resume=None, progress=say)


def _holds_planned_inputs(run: PlannedRun, folder: Path) -> bool:
    """True if the folder's scene.toml and packing.json are byte for byte the run's inputs (a
    generated packing is not compared: its bytes follow from the generate options, in the id)."""
    try:
        scene = (folder / "scene.toml").read_bytes()
        packing = (folder / PACKING_FILE).read_bytes()
    except OSError:
        return False
    same_packing = run.packing is None or packing == run.packing
    return same_packing and scene == tomli_w.dumps(run.scene).encode()


def compute(
    tasks: list[tuple[PlannedRun, Path, bool]],
    workers: int,
    scheduler: str,
    progress: Callable[[str], None] | None,
) -> list[SweepResult]:
    """Execute (run, folder, resume) tasks with Dask: local processes or a cluster."""
    if not tasks:
        return []
    import dask

    run = dask.delayed(execute_run, pure=False)
    delayed = [run(task, str(folder), resume, progress) for task, folder, resume in tasks]
    if scheduler:
        client_class = _distributed_client()
        with client_class(scheduler) as client:
            return list(dask.compute(*delayed, scheduler=client))
    workers = workers or os.cpu_count() or 1
    return list(dask.compute(*delayed, scheduler="processes", num_workers=workers))


def _distributed_client() -> type:
    try:
        from distributed import Client
    except ImportError:
        raise SweepError(
            "a scheduler address needs dask.distributed, which is not installed: "
            "pip install 'mpfem[cluster]'"
        ) from None
    return Client
