"""Run outputs: history table, field snapshots (VTU), checkpoints, summary."""

from mpfem.results.recorder import HISTORY_COLUMNS, FieldSnapshot, MemoryRecorder, Recorder

__all__ = ["HISTORY_COLUMNS", "FieldSnapshot", "MemoryRecorder", "Recorder"]
