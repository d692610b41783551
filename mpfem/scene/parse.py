"""The scene builder and its TOML front end.

:func:`build_scene` makes a validated :class:`~mpfem.scene.specs.Scene` from Python values:
each table either as its spec (``MeshSpec(fineness=12)``) or as the dict of its scene-file
keys (``{"fineness": 12}``); :func:`parse_scene` reads scene TOML text into the same call. A
dict's unknown key is refused by name here; values are checked by the spec constructors.
"""

from __future__ import annotations

import os
import sys
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from mpfem.material.laws import MaterialParameterError
from mpfem.scene.errors import SceneError
from mpfem.scene.solver import parse_options
from mpfem.scene.specs import (
    LAWS,
    ContactSpec,
    LoadingSpec,
    MaterialSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    SolverSpec,
    number,
    spec_fields,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

TABLES = ("packing", "materials", "contact", "mesh", "loading", "solver", "output")


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and validate a scene file; relative packing paths are taken from its folder."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SceneError(f"cannot read scene file {path}: {e.strerror}") from None
    try:
        return parse_scene(text, base=path.parent)
    except SceneError as e:
        raise SceneError(f"{path}: {e}") from None


def parse_scene(text: str, base: str | os.PathLike = ".") -> Scene:
    """Parse scene TOML text (see :mod:`mpfem.scene` for the keys); the packing path is taken
    relative to the folder ``base``. The scene's ``source`` is ``text``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"not valid TOML: {e}") from None
    _known(data, set(TABLES), "")
    for required in ("packing", "materials"):
        if required not in data:
            raise SceneError(f"the scene needs a [{required}] table")
    tables = {key: _table(data, key) for key in TABLES if key in data}
    packing = tables.pop("packing")
    _known(packing, {"file"}, "packing")
    if not isinstance(packing.get("file"), str):
        raise SceneError('[packing] needs file = "PATH" (a packing JSON file)')
    return build_scene(Path(base) / packing["file"], **tables, source=text)


def build_scene(
    packing_file: str | os.PathLike,
    materials: dict[str, MaterialSpec | dict],
    *,
    contact: ContactSpec | dict | None = None,
    mesh: MeshSpec | dict | None = None,
    loading: LoadingSpec | dict | None = None,
    solver: SolverSpec | dict | None = None,
    output: OutputSpec | dict | None = None,
    source: str = "",
) -> Scene:
    """A validated scene from Python values (the builder behind :func:`parse_scene`).

    Parameters
    ----------
    packing_file
        The packing JSON file (mm), as the run will open it.
    materials
        Material label -> :class:`MaterialSpec`, or the dict of its [materials.LABEL] table
        (``{"law": "power", "E": 120000.0, ...}``, MPa and g/cm^3).
    contact, mesh, loading, solver, output
        Each the table's spec or the dict of its scene-file keys; None: the table's defaults
        (``loading`` has none: its stop criterion is required). ``solver`` as a dict holds
        ``kind`` and the solver's option keys (:mod:`mpfem.scene.solver`).
    source
        The scene text this scene was read from; empty: :meth:`Scene.to_toml`.

    Raises
    ------
    SceneError
        Naming the table and key of an unknown key or a bad value.
    """
    if not isinstance(materials, dict):
        raise SceneError("[materials] must be a table")
    return Scene(
        packing_file=packing_file,
        materials=_materials(materials),
        contact=_spec(ContactSpec, contact, "contact"),
        mesh=_spec(MeshSpec, mesh, "mesh"),
        loading=_spec(LoadingSpec, {} if loading is None else loading, "loading"),
        solver=_solver(solver),
        output=_spec(OutputSpec, output, "output"),
        source=source,
    )


def _table(data: dict, key: str) -> dict:
    value = data[key]
    if not isinstance(value, dict):
        raise SceneError(f"[{key}] must be a table")
    return value


def _known(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        place = f"[{where}]" if where else "the scene"
        raise SceneError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in {place}; "
            f"known: {', '.join(sorted(allowed))}"
        )


def _spec(cls: type, value: Any, where: str) -> Any:
    """``value`` if a ``cls`` already, else ``cls`` of the table's keys (None: defaults)."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise SceneError(f"[{where}] must be a table")
    _known(value, spec_fields(cls), where)
    return cls(**value)


def _solver(value: SolverSpec | dict | None) -> SolverSpec:
    if value is None or isinstance(value, SolverSpec):
        return value or SolverSpec()
    if not isinstance(value, dict):
        raise SceneError("[solver] must be a table")
    kind = value.get("kind", "implicit")
    SolverSpec(kind=kind)  # the kind checked before its options
    return SolverSpec(kind=kind, options=parse_options(kind, _without(value, "kind")))


def _without(table: dict, key: str) -> dict:
    return {k: v for k, v in table.items() if k != key}


def _materials(table: dict) -> dict[str, MaterialSpec]:
    if not table:
        raise SceneError("[materials] is empty; give one [materials.LABEL] table per material")
    out = {}
    for label, spec in table.items():
        out[label] = spec if isinstance(spec, MaterialSpec) else material_from_table(label, spec)
    return out


def material_from_table(label: str, spec: Any) -> MaterialSpec:
    """The :class:`MaterialSpec` of a [materials.LABEL] table (``law`` and its keys, MPa;
    ``density`` g/cm^3)."""
    where = f"materials.{label}"
    if not isinstance(spec, dict):
        raise SceneError(f"[{where}] must be a table")
    if not isinstance(spec.get("law"), str) or spec["law"] not in LAWS:
        raise SceneError(f"[{where}] law must be one of {', '.join(map(repr, LAWS))}")
    cls, names = LAWS[spec["law"]]
    _known(spec, {"law", "density", *names}, where)
    optional = {f.name for f in fields(cls) if f.default is not MISSING}
    kwargs = {}
    for key, argument in names.items():
        if key in spec:
            kwargs[argument] = number(spec[key], key, where)
        elif argument not in optional:
            raise SceneError(f"[{where}] law {spec['law']!r} needs {key}")
    try:
        law = cls(**kwargs)
    except MaterialParameterError as e:
        raise SceneError(f"[{where}] {e}") from None
    return MaterialSpec(label=label, law=law, density=spec.get("density"))
