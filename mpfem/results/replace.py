"""Replacing an earlier run atomically: the new run writes beside it and swaps in at its first save.

:class:`NewRun` is the output folder of a new ``mpfem run``: a fresh folder made by
:func:`mpfem.results.folder.create`, or, with ``--overwrite``, a hidden sibling
``.NAME.mpfem-new-*`` of the earlier run that is exchanged with it (one
``renameat2(RENAME_EXCHANGE)`` where Linux offers it, :func:`exchange`) only once the new run has
written its first checkpoint or its summary. An invalid scene, a crash or Ctrl-C before that
leaves the earlier run as it was; after it, the new run can be resumed. The folder rules
(marker, lock, what may be removed) are those of :mod:`mpfem.results.folder`.
"""

from __future__ import annotations

import ctypes
import errno
import glob
import os
import shutil
import tempfile
from pathlib import Path

from mpfem.results.files import FileRecorder
from mpfem.results.folder import (
    LOCK,
    FolderInUse,
    FolderLock,
    check_removable,
    create,
    lock,
    read_marker,
    remove_run_files,
    seal,
)
from packings.io import atomic_write_bytes


def exchange(first: Path, second: Path) -> None:
    """Swap two folders: one atomic ``renameat2(RENAME_EXCHANGE)`` on Linux, otherwise two
    renames (between which ``second`` is briefly absent)."""
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None:
        at_cwd, rename_exchange = -100, 2
        if renameat2(at_cwd, os.fsencode(first), at_cwd, os.fsencode(second), rename_exchange) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
            raise OSError(code, f"cannot swap {first} and {second}: {os.strerror(code)}")
    parked = first.with_name(first.name + ".parked")
    os.rename(second, parked)
    os.rename(first, second)
    os.rename(parked, first)


class NewRun:
    """The output folder of a new run: created, or an earlier run replaced atomically.

    Use as a context manager around the run, after the inputs have been validated: entering
    checks and locks the target (and for a replacement makes the hidden sibling
    ``.NAME.mpfem-new-*`` the run writes into); :meth:`recorder` gives the run's recorder,
    which swaps the sibling in at its first checkpoint or summary (:attr:`saved`). Leaving on
    an exception before that removes what the new run wrote and keeps the earlier run.

    Parameters
    ----------
    target : path-like
        The output folder (``-o``).
    overwrite : bool
        Replace an earlier run there (:func:`check_removable` decides whether it may go).
    protected : dict of str -> Path, optional
        Paths the replaced folder must not hold, by description (the scene and packing files).
    keep_failed : bool
        On an Exception (not a Ctrl-C) before the first save, keep what the new run wrote, in
        the target (a replacement is swapped in): the folder then documents the failure (a
        sweep adds its error.txt). False: remove it and keep the earlier run (``mpfem run``).
    """

    def __init__(
        self,
        target: str | os.PathLike,
        *,
        overwrite: bool = False,
        protected: dict[str, Path] | None = None,
        keep_failed: bool = False,
    ) -> None:
        self.target = Path(target)
        self.overwrite = overwrite
        self.protected = dict(protected or {})
        self.keep_failed = keep_failed
        self.folder = self.target
        self.saved = False
        self.replaces = False
        self._created = False
        self._locks: list[FolderLock] = []

    def __enter__(self) -> NewRun:
        target = self.target
        if target.is_dir() and any(target.iterdir()) and self.overwrite:
            if (target / LOCK).is_file():  # name a live writer before anything else
                self._locks.append(lock(target))
            staging = None
            try:
                check_removable(target, self.protected)
                if not self._locks:
                    self._locks.append(lock(target))
                check_removable(target, self.protected)  # under the lock: as it stays
                _remove_stale_siblings(target)
                staging = Path(
                    tempfile.mkdtemp(prefix=f".{target.name}.mpfem-new-", dir=target.parent)
                )
                staging.chmod(0o777 & ~_umask())
                self._locks.append(create(staging))
            except BaseException:
                self._release()
                if staging is not None:
                    shutil.rmtree(staging, ignore_errors=True)
                raise
            self.folder, self.replaces = staging, True
        else:
            self._created = not target.exists()
            self._locks.append(create(target))
        return self

    def write_inputs(self, scene_text: str, packing_bytes: bytes) -> None:
        """Write scene.toml and packing.json (the inputs as run) and seal them in the marker."""
        atomic_write_bytes(self.folder / "scene.toml", scene_text.encode())
        atomic_write_bytes(self.folder / "packing.json", packing_bytes)
        seal(self.folder)

    def recorder(self) -> FileRecorder:
        """The recorder of the run (writes into :attr:`folder`, swaps at its first save)."""
        return _SwappingRecorder(self)

    def interrupted(self) -> str:
        """What an interruption of the run leaves, as one line for its user."""
        if self.saved:
            return f"interrupted; continue with: mpfem run --resume {self.target}"
        if self.replaces:
            return f"interrupted before the first checkpoint: {self.target} keeps the earlier run"
        return f"interrupted before the first checkpoint: nothing kept to resume in {self.target}"

    def _on_save(self, recorder: FileRecorder) -> None:
        if self.saved:
            return
        self.saved = True
        self._swap_in()
        recorder.folder = self.folder

    def _swap_in(self) -> None:
        """Exchange the new run's hidden sibling with the target (a replacement only)."""
        if not self.replaces or self.folder == self.target:
            return
        staging = self.folder
        exchange(staging, self.target)
        self.folder = self.target
        shutil.rmtree(staging, ignore_errors=True)  # the earlier run, now under the hidden name
        self._locks.pop(0).release()

    def __exit__(self, exc_type, exc, traceback) -> None:
        try:
            if exc_type is not None and not self.saved:
                if self.keep_failed and issubclass(exc_type, Exception):
                    self._swap_in()
                elif self.replaces:
                    shutil.rmtree(self.folder, ignore_errors=True)
                else:
                    remove_run_files(self.target, self._created)
        finally:
            self._release()

    def _release(self) -> None:
        for held in self._locks:
            held.release()
        self._locks.clear()


class _SwappingRecorder(FileRecorder):
    """A FileRecorder that tells its :class:`NewRun` when it has saved a checkpoint or summary."""

    def __init__(self, run: NewRun) -> None:
        super().__init__(run.folder)
        self._run = run

    def checkpoint(self, state: dict) -> None:
        """Store the state (see :meth:`FileRecorder.checkpoint`), then swap the folder in."""
        super().checkpoint(state)
        self._run._on_save(self)

    def finish(self, summary: dict) -> None:
        """Write history and summary (see :meth:`FileRecorder.finish`), then swap the folder in."""
        super().finish(summary)
        self._run._on_save(self)


def _remove_stale_siblings(target: Path) -> None:
    """Delete the hidden siblings of ``target`` that a killed replacement left (no live lock)."""
    pattern = glob.escape(str(target.parent / f".{target.name}.mpfem-new-")) + "*"
    for path in map(Path, glob.glob(pattern)):
        if not path.is_dir() or read_marker(path) is None:
            continue
        try:
            with lock(path):
                shutil.rmtree(path)
        except FolderInUse:
            continue


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
