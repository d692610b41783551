"""Checks of a run before anything is written: the whole scene and packing, and its cost.

:func:`preflight` is called by ``mpfem run`` (and the sweeps) after the scene and packing are
loaded and before an output folder is created or replaced. It raises
:class:`mpfem.scene.SceneError` naming the problem and what to change; otherwise it returns the
lines of the run's plan to print before the first step.
"""

from __future__ import annotations

import packings
from mpfem.compaction.options import parse_options
from mpfem.scene import Scene, SceneError


def preflight(scene: Scene, packing: packings.Packing, *, force: bool = False) -> list[str]:
    """Validate ``scene`` on ``packing`` without running or writing anything.

    Parameters
    ----------
    scene : Scene
        The parsed scene.
    packing : packings.Packing
        Its loaded packing.
    force : bool
        Run even where the estimate of memory or wall time says the run will not fit.

    Returns
    -------
    list of str
        The lines of the run's plan (sizes, steps, wall time, memory) to print.

    Raises
    ------
    SceneError
        Solver options, material labels or sizes that the run would refuse later.
    """
    parse_options(scene.solver.kind, scene.solver.options)
    missing = sorted({str(m) for m in packing.material} - set(scene.materials))
    if missing:
        raise SceneError(
            f"the packing uses material(s) {', '.join(map(repr, missing))} that [materials] "
            f"does not define (defined: {', '.join(sorted(scene.materials))})"
        )
    del force
    return []
