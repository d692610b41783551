"""Die compaction end to end: scene + packing -> model -> stepper (implicit or explicit) run by
the loading driver -> history.

:func:`run_scene` is the entry point (the ``mpfem run`` command builds on it); :func:`run_model`
runs a model built without a scene (:func:`solid_model`: one 3D body between the punches)
through the same driver;
:mod:`mpfem.compaction.driver` holds the loop over the loading stages and the Stepper protocol a
new time integrator implements.
"""

from mpfem.compaction.bookkeeping import CompactionError
from mpfem.compaction.driver import Stage, Step, StepFailure, Stepper, drive
from mpfem.compaction.explicit import ExplicitStepper
from mpfem.compaction.implicit import ImplicitStepper
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.model import CompactionModel, build_model, solid_model
from mpfem.compaction.run import run_compaction, run_model, run_scene
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions, parse_options

__all__ = [
    "CompactionError",
    "CompactionModel",
    "ExplicitOptions",
    "ExplicitStepper",
    "ImplicitOptions",
    "ImplicitStepper",
    "LoadingProgram",
    "Stage",
    "Step",
    "StepFailure",
    "Stepper",
    "build_model",
    "drive",
    "parse_options",
    "run_compaction",
    "run_model",
    "run_scene",
    "solid_model",
]
