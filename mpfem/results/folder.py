"""A run's output folder as one unit: made by mpfem, one writer at a time, replaced atomically.

These are the building blocks; every caller (``mpfem run``, sweeps, studies) opens its run
folders with the one sequence of :func:`mpfem.results.run_folder.open_run_folder`.

Every run folder that mpfem creates (``mpfem run``, sweeps, studies) holds two files of its own
beside the outputs of :mod:`mpfem.results.files`:

- ``.mpfem-run``, the marker (JSON): ``format`` (1), ``created`` (UTC, ISO 8601), ``mpfem``
  (the version) and ``inputs``, the sha256 of ``scene.toml`` and ``packing.json`` as the run
  started (empty until they are written, :func:`seal`);
- ``.mpfem-lock``: the process writing into the folder holds an exclusive ``fcntl.flock`` on it
  and has written its PID into it. The kernel drops the lock when that process ends, however it
  ends, so the file a dead process left behind blocks nothing.

The rules:

- :func:`create` makes a run folder only of an absent or empty folder;
- :func:`remove` (``--overwrite``) deletes only a folder that carries the marker, holds nothing
  but :data:`RUN_FILES` (and ``fields/`` snapshots), is neither the working directory nor holds
  it or an input file, and no other process holds;
- :class:`mpfem.results.replace.NewRun` writes a run that replaces an earlier one into a hidden
  sibling folder and swaps the two (one ``renameat2(RENAME_EXCHANGE)`` where Linux offers it)
  only once the new run has written its first checkpoint or its summary: an invalid scene, a
  crash or Ctrl-C before that leaves the earlier run as it was; after that, it can be resumed;
- :func:`lock_for_resume` refuses a folder without the marker, one that another process is
  writing, and one whose scene.toml or packing.json changed since the run started.
"""

from __future__ import annotations

import datetime
import fcntl
import hashlib
import json
import os
import re
import shutil
from pathlib import Path

from mpfem.results.files import CHECKPOINT, HISTORY, ResumeError
from packings.io import atomic_write_bytes

MARKER = ".mpfem-run"
LOCK = ".mpfem-lock"
INPUTS = ("scene.toml", "packing.json")
RUN_FILES = frozenset(
    {*INPUTS, HISTORY, "summary.json", CHECKPOINT, "density_pressure.png", "error.txt"}
    | {MARKER, LOCK}
)
FIELD_FILE = re.compile(r"(snapshot_\d{5,}\.vtu|series\.pvd)")
MARKER_FORMAT = 1


class FolderError(ValueError):
    """An output folder that mpfem refuses to create, replace, remove or resume."""


class FolderInUse(FolderError):
    """An output folder that another process is writing into (it holds the lock)."""


class FolderLock:
    """An exclusive lock on a run folder (its ``.mpfem-lock``), held until :meth:`release`."""

    def __init__(self, fd: int, folder: Path) -> None:
        self.fd = fd
        self.folder = folder

    def release(self) -> None:
        """Drop the lock (closing the file drops the flock); safe to call twice."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock(folder: str | os.PathLike) -> FolderLock:
    """Take the exclusive lock of an existing run folder and write this process's PID into it.

    Raises
    ------
    FolderInUse
        Another live process holds it (its PID named).
    """
    folder = Path(folder)
    path = folder / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise FolderInUse(
            f"{folder} is in use by process {holder} (a run or resume still writing into it): "
            "wait for it to end or stop it"
        ) from None
    try:
        same = os.stat(path).st_ino == os.fstat(fd).st_ino
    except FileNotFoundError:
        same = False
    if not same:  # the folder was replaced or removed between open and flock
        os.close(fd)
        raise FolderInUse(f"{folder} was just replaced by another process: try again")
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return FolderLock(fd, folder)


def read_marker(folder: str | os.PathLike) -> dict | None:
    """The folder's marker (see the module docstring), None if it has none."""
    path = Path(folder) / MARKER
    try:
        marker = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        raise FolderError(f"{path} is not an mpfem marker ({type(e).__name__})") from None
    if not isinstance(marker, dict) or not isinstance(marker.get("inputs"), dict):
        raise FolderError(f"{path} is not an mpfem marker (no inputs table)")
    return marker


def _write_marker(folder: Path, inputs: dict[str, str], created: str | None = None) -> None:
    from mpfem import __version__

    marker = {
        "format": MARKER_FORMAT,
        "created": created
        or datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "mpfem": __version__,
        "inputs": inputs,
    }
    atomic_write_bytes(folder / MARKER, (json.dumps(marker, indent=1) + "\n").encode())


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def create(folder: str | os.PathLike) -> FolderLock:
    """Make an absent or empty ``folder`` a run folder: created, locked, marked.

    Returns the held lock. Raises :class:`FolderError` if the folder holds anything.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise FolderError(f"output {folder} is a file, not a folder: choose another -o")
    if folder.is_dir() and any(folder.iterdir()):
        raise FolderError(
            f"output folder {folder} is not empty (--resume continues a run, --overwrite "
            "replaces an earlier run)"
        )
    folder.mkdir(parents=True, exist_ok=True)
    held = lock(folder)
    if any(p.name != LOCK for p in folder.iterdir()):  # filled by another process meanwhile
        held.release()
        raise FolderError(f"output folder {folder} is not empty: another process writes there")
    _write_marker(folder, {})
    return held


def seal(folder: str | os.PathLike) -> None:
    """Record the sha256 of the folder's scene.toml and packing.json in its marker."""
    folder = Path(folder)
    marker = read_marker(folder) or {}
    _write_marker(folder, {n: _sha256(folder / n) for n in INPUTS}, marker.get("created"))


def adopt(folder: str | os.PathLike) -> None:
    """Mark a folder that a caller knows to hold a run with its right inputs (made by an mpfem
    before markers), recording the sha256 of its inputs as they are now."""
    folder = Path(folder)
    with lock(folder):
        _write_marker(folder, {name: _sha256(folder / name) for name in INPUTS})


def lock_for_resume(folder: str | os.PathLike) -> FolderLock:
    """Lock a run folder for a resume after checking its marker and that its inputs are unchanged.

    Raises
    ------
    ResumeError
        No folder, no marker, inputs never recorded, or a scene.toml or packing.json whose
        sha256 differs from the marker's (the file named).
    FolderInUse
        Another process is writing into it.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ResumeError(f"{folder} is not a folder: nothing to resume")
    if read_marker(folder) is None:
        raise ResumeError(
            f"{folder} has no {MARKER} marker (not made by this version of mpfem run): its "
            "inputs cannot be checked, so it is not resumed; start a new run"
        )
    held = lock(folder)
    try:
        inputs = read_marker(folder)["inputs"]
        for name in INPUTS:
            path = folder / name
            if name not in inputs:
                raise ResumeError(f"{folder} stopped before its inputs were written: start anew")
            if not path.is_file() or _sha256(path) != inputs[name]:
                raise ResumeError(
                    f"{path} changed since the run started (its sha256 differs from {MARKER}): "
                    "a resume continues with the inputs it started with; restore the file, "
                    "or start a new run with the edited inputs (mpfem run SCENE -o NEW_FOLDER)"
                )
    except BaseException:
        held.release()
        raise
    return held


def check_removable(folder: str | os.PathLike, protected: dict[str, Path] | None = None) -> None:
    """Refuse, naming why, to remove anything but a run folder that mpfem made.

    ``protected`` maps a description (``"the scene file"``) to a path the folder must not hold.
    Raises :class:`FolderError`.
    """
    folder = Path(folder)
    if folder.is_symlink():
        raise FolderError(f"{folder} is a symbolic link: give -o the folder itself")
    real, cwd = folder.resolve(), Path.cwd().resolve()
    if real == cwd or real in cwd.parents:
        where = "is" if real == cwd else "holds"
        raise FolderError(
            f"{folder} {where} the working directory: --overwrite never removes it; give -o a "
            "folder of its own (e.g. runs/NAME)"
        )
    for what, path in (protected or {}).items():
        if real in Path(path).resolve().parents:
            raise FolderError(
                f"{folder} holds {what} {path}: --overwrite would delete it; write the run "
                "into another folder (-o)"
            )
    if read_marker(folder) is None:
        raise FolderError(
            f"{folder} has no {MARKER} marker: mpfem did not make it and does not remove it "
            "(--overwrite included); remove it yourself or choose another output folder"
        )
    for path in sorted(folder.rglob("*")):
        if not _is_run_file(path.relative_to(folder)):
            raise FolderError(
                f"{folder} holds {path.relative_to(folder)}, which mpfem did not write: mpfem "
                "removes only its own files (--overwrite included); move it out or choose "
                "another output folder"
            )


def _is_run_file(relative: Path) -> bool:
    parts = relative.parts
    if parts == ("fields",):
        return True
    if len(parts) == 2 and parts[0] == "fields":
        return _known_or_temporary(parts[1], lambda name: bool(FIELD_FILE.fullmatch(name)))
    return len(parts) == 1 and _known_or_temporary(parts[0], RUN_FILES.__contains__)


def _known_or_temporary(name: str, known) -> bool:
    """A known name, or the temporary file of one (``.NAME.*tmp*``, left by an interrupted
    atomic write of mpfem's files, plots or snapshots)."""
    if known(name):
        return True
    if not name.startswith(".") or ".tmp" not in name:
        return False
    stem = name[1:]
    return any(known(stem[:k]) for k, char in enumerate(stem) if char == "." and k > 0)


def remove(folder: str | os.PathLike, protected: dict[str, Path] | None = None) -> None:
    """Delete a run folder that mpfem made (:func:`check_removable`), holding its lock."""
    check_removable(folder, protected)
    with lock(folder):
        check_removable(folder, protected)
        shutil.rmtree(folder)


def remove_run_files(folder: Path, created: bool) -> None:
    """Delete what a run wrote into ``folder`` (and the folder if this process created it)."""
    for path in sorted(folder.iterdir()):
        if _is_run_file(Path(path.name)) and path.is_dir():
            shutil.rmtree(path)
        elif _is_run_file(Path(path.name)):
            path.unlink()
    if created and not any(folder.iterdir()):
        folder.rmdir()
