"""Opening a run folder: the one sequence of ``mpfem run``, the sweeps and the studies.

:func:`open_run_folder` is a context manager around one run. A new run: the folder is checked
and made (or, replacing an earlier run, a hidden sibling is made and swapped in at the new
run's first checkpoint or summary, :class:`mpfem.results.replace.NewRun`), locked and marked;
the caller writes the inputs (:meth:`RunFolder.write_inputs`, or its own files and
:meth:`RunFolder.seal`) and runs into :attr:`RunFolder.recorder`. A resume: the folder's
marker, lock and inputs are checked (:func:`mpfem.results.folder.lock_for_resume`) and the
recorder and state continue from its checkpoint
(:func:`mpfem.results.files.open_for_resume`). Either way the lock is held until the block
ends, and a Ctrl-C after the first checkpoint flushes the history for a later resume. The
folder rules themselves (marker, lock, what may be removed) are those of
:mod:`mpfem.results.folder`.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from mpfem.results.files import FileRecorder, open_for_resume
from mpfem.results.folder import INPUTS, FolderError, adopt, lock_for_resume, read_marker, seal
from mpfem.results.replace import NewRun
from packings.io import atomic_write_bytes

SCENE_FILE, PACKING_FILE = INPUTS


class RunFolder:
    """The run folder that :func:`open_run_folder` opened (use only inside its block).

    Attributes
    ----------
    target : Path
        The folder the run belongs in (``-o``, a sweep's ``runs/<id>``, a study's case).
    state : dict or None
        The checkpointed state a resumed run continues from; None for a new run.
    """

    def __init__(
        self,
        target: Path,
        *,
        new: NewRun | None = None,
        recorder: FileRecorder | None = None,
        state: dict | None = None,
    ) -> None:
        self.target = target
        self.state = state
        self._new = new
        self._recorder = recorder
        self._sealed = new is None

    @property
    def resumed(self) -> bool:
        """True for a resume, False for a new run."""
        return self._new is None

    @property
    def folder(self) -> Path:
        """Where the run writes now: the target, or a replacement's hidden sibling until the
        first save (write the inputs here, and load the scene from here)."""
        return self.target if self._new is None else self._new.folder

    @property
    def replaces(self) -> bool:
        """True if a new run replaces an earlier one (it writes beside it until its first save)."""
        return self._new is not None and self._new.replaces

    @property
    def saved(self) -> bool:
        """True once the folder holds a checkpoint or summary of this run (always on a resume)."""
        return self._new is None or self._new.saved

    def write_inputs(self, scene_text: str, packing_bytes: bytes) -> None:
        """Write scene.toml and packing.json (the inputs as run) and seal them in the marker."""
        atomic_write_bytes(self.folder / SCENE_FILE, scene_text.encode())
        atomic_write_bytes(self.folder / PACKING_FILE, packing_bytes)
        self.seal()

    def seal(self) -> None:
        """Record the sha256 of the scene.toml and packing.json now in :attr:`folder` (a new
        run that writes them itself calls this once both are there)."""
        missing = [name for name in INPUTS if not (self.folder / name).is_file()]
        if missing:
            raise FolderError(f"{self.folder} holds no {' or '.join(missing)} to seal")
        seal(self.folder)
        self._sealed = True

    @property
    def recorder(self) -> FileRecorder:
        """The run's recorder (one per run folder); a new run needs its inputs sealed first."""
        if self._recorder is None:
            if not self._sealed:
                raise FolderError(
                    f"{self.folder}: write the inputs (write_inputs or seal) before the run"
                )
            self._recorder = self._new.recorder()
        return self._recorder

    def interrupted(self) -> str:
        """What an interruption of the run leaves, as one line for its user."""
        if self._new is not None:
            return self._new.interrupted()
        return f"interrupted; continue with: mpfem run --resume {self.target}"


@contextmanager
def open_run_folder(
    folder: str | os.PathLike,
    *,
    resume: bool = False,
    overwrite: bool = False,
    protected: dict[str, Path] | None = None,
    keep_failed: bool = False,
    adopt_unmarked: bool = False,
) -> Iterator[RunFolder]:
    """Open ``folder`` for one run: a new run (made or replacing one) or a resume.

    Parameters
    ----------
    folder : path-like
        The run folder.
    resume : bool
        Continue the run there from its checkpoint instead of starting one.
    overwrite : bool
        A new run may replace an earlier run there (only a folder mpfem made, holding only
        its files; :func:`mpfem.results.folder.check_removable`). False: the folder must be
        absent or empty.
    protected : dict of str -> Path, optional
        Paths a replaced folder must not hold, by description (the scene and packing files).
    keep_failed : bool
        A new run that fails (an Exception) before its first save leaves what it wrote, in
        the target, to document the failure (sweeps, studies); False: it is removed and an
        earlier run stays as it was (``mpfem run``).
    adopt_unmarked : bool
        For a resume: the caller has checked that the folder's scene.toml and packing.json
        are the run's, so a folder without the marker (made by an mpfem before markers) is
        marked with their sha256 and resumed.

    Yields
    ------
    RunFolder
        Its :attr:`~RunFolder.folder`, :attr:`~RunFolder.recorder` and, resumed,
        :attr:`~RunFolder.state`.

    Raises
    ------
    FolderError
        A folder mpfem refuses to make, replace or resume (:class:`~mpfem.results.FolderInUse`
        while another process writes into it); :class:`~mpfem.results.ResumeError` for a
        resume whose folder, marker, inputs or checkpoint do not allow it.
    """
    folder = Path(folder)
    if resume:
        if adopt_unmarked and folder.is_dir() and read_marker(folder) is None:
            adopt(folder)
        with lock_for_resume(folder):
            recorder, state = open_for_resume(folder)
            opened = RunFolder(folder, recorder=recorder, state=state)
            yield from _flushing_on_interrupt(opened)
        return
    with NewRun(folder, overwrite=overwrite, protected=protected, keep_failed=keep_failed) as new:
        opened = RunFolder(folder, new=new)
        yield from _flushing_on_interrupt(opened)


def _flushing_on_interrupt(opened: RunFolder) -> Iterator[RunFolder]:
    """Yield ``opened``; on Ctrl-C after its first save, write out the history rows recorded
    since (a later resume drops those past its checkpoint)."""
    try:
        yield opened
    except KeyboardInterrupt:
        if opened.saved and opened._recorder is not None:
            opened._recorder.flush()
        raise
