"""Run outputs: history table, field snapshots (VTU), checkpoints, summary; the run folder."""

from mpfem.results.files import HistoryError, ResumeError
from mpfem.results.folder import FolderError, FolderInUse
from mpfem.results.recorder import HISTORY_COLUMNS, FieldSnapshot, MemoryRecorder, Recorder

__all__ = [
    "HISTORY_COLUMNS",
    "FieldSnapshot",
    "FolderError",
    "FolderInUse",
    "HistoryError",
    "MemoryRecorder",
    "Recorder",
    "ResumeError",
]
