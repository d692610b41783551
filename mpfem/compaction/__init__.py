"""Die compaction end to end: scene + packing -> model -> implicit or explicit solver -> history.

:func:`run_scene` is the entry point (the ``mpfem run`` command builds on it).
"""

from mpfem.compaction.bookkeeping import CompactionError
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.model import CompactionModel, build_model
from mpfem.compaction.run import run_compaction, run_scene
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions, parse_options

__all__ = [
    "CompactionError",
    "CompactionModel",
    "ExplicitOptions",
    "ImplicitOptions",
    "LoadingProgram",
    "build_model",
    "parse_options",
    "run_compaction",
    "run_scene",
]
