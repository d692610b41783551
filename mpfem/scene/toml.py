"""A scene as scene-file text: :func:`scene_toml`, the writer behind :meth:`Scene.to_toml`.

Every table and key is written, defaults included, so the text reads back (through
:func:`mpfem.scene.parse_scene`) to an equal scene whatever the defaults of a later version.
Floats are written as Python's shortest repr, which reads back to the same double.
"""

from __future__ import annotations

import os
from dataclasses import asdict, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import tomli_w

if TYPE_CHECKING:
    from mpfem.scene.specs import Scene


def scene_tables(scene: Scene, base: str | os.PathLike | None = None) -> dict[str, Any]:
    """The scene's TOML data: one dict per table, as the scene file holds them; the packing
    path relative to ``base`` where given (and below it)."""
    packing = Path(scene.packing_file)
    if base is not None:
        try:
            packing = packing.relative_to(Path(base))
        except ValueError:
            pass
    mesh = {f.name: getattr(scene.mesh, f.name) for f in fields(scene.mesh)}
    if mesh["accuracy"] is None:
        del mesh["accuracy"]
    loading = {k: v for k, v in asdict(scene.loading).items() if v is not None}
    loading["displacement_curve"] = [list(point) for point in scene.loading.displacement_curve]
    if not loading["displacement_curve"]:
        del loading["displacement_curve"]
    return {
        "packing": {"file": packing.as_posix()},
        "materials": {label: spec.table() for label, spec in scene.materials.items()},
        "contact": asdict(scene.contact),
        "mesh": mesh,
        "loading": loading,
        "solver": {"kind": scene.solver.kind, **asdict(scene.solver.options)},
        "output": asdict(scene.output),
    }


def scene_toml(scene: Scene, base: str | os.PathLike | None = None) -> str:
    """Scene-file text of ``scene`` (see the module docstring)."""
    return tomli_w.dumps(scene_tables(scene, base))
