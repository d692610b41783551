"""Scene TOML text to a validated :class:`mpfem.scene.specs.Scene`, table by table; every
unknown key or bad value raises SceneError naming it."""

from __future__ import annotations

import itertools
import math
import os
import sys
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from mpfem.material.laws import MaterialParameterError
from mpfem.mesh.accuracy import (
    DEFAULT_FINENESS,
    best_charted,
    cheapest_fineness,
    default_rotation,
)
from mpfem.mesh.disc import (
    MeshParameterError,
    check_area_loss,
    divisions_for_fineness,
    structured_area_loss,
)
from mpfem.scene.specs import (
    LAWS,
    ContactSpec,
    LoadingSpec,
    MaterialSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    SceneError,
    SolverSpec,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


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
    """Parse scene TOML text (see the module docstring for the keys)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"not valid TOML: {e}") from None
    _known(data, {"packing", "materials", "contact", "mesh", "loading", "solver", "output"}, "")
    for required in ("packing", "materials"):
        if required not in data:
            raise SceneError(f"the scene needs a [{required}] table")
    packing = _table(data, "packing")
    _known(packing, {"file"}, "packing")
    if not isinstance(packing.get("file"), str):
        raise SceneError('[packing] needs file = "PATH" (a packing JSON file)')
    return Scene(
        packing_file=Path(base) / packing["file"],
        materials=_materials(_table(data, "materials")),
        contact=_contact(_optional_table(data, "contact")),
        mesh=_mesh(_optional_table(data, "mesh")),
        loading=_loading(_optional_table(data, "loading")),
        solver=_solver(_optional_table(data, "solver")),
        output=_output(_optional_table(data, "output")),
        source=text,
    )


def _table(data: dict, key: str) -> dict:
    value = data[key]
    if not isinstance(value, dict):
        raise SceneError(f"[{key}] must be a table")
    return value


def _optional_table(data: dict, key: str) -> dict:
    """The table ``key`` of the scene, empty where absent; a value that is no table is refused."""
    return _table(data, key) if key in data else {}


def _known(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        place = f"[{where}]" if where else "the scene"
        raise SceneError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in {place}; "
            f"known: {', '.join(sorted(allowed))}"
        )


def _number(table: dict, key: str, where: str, *, low=None, high=None, low_open=False) -> float:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"[{where}] {key} must be a finite number, got {value!r}")
    value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise SceneError(f"[{where}] {key} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise SceneError(f"[{where}] {key} must be <= {high}, got {value}")
    return value


def _flag(table: dict, key: str, where: str) -> bool:
    if not isinstance(table[key], bool):
        raise SceneError(f"[{where}] {key} must be true or false, got {table[key]!r}")
    return table[key]


def _choice(table: dict, key: str, where: str, choices: tuple[str, ...]) -> str:
    if table[key] not in choices:
        raise SceneError(
            f"[{where}] {key} must be one of {', '.join(map(repr, choices))}, got {table[key]!r}"
        )
    return table[key]


def _materials(table: dict) -> dict[str, MaterialSpec]:
    if not table:
        raise SceneError("[materials] is empty; give one [materials.LABEL] table per material")
    out = {}
    for label, spec in table.items():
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
                kwargs[argument] = _number(spec, key, where)
            elif argument not in optional:
                raise SceneError(f"[{where}] law {spec['law']!r} needs {key}")
        try:
            law = cls(**kwargs)
        except MaterialParameterError as e:
            raise SceneError(f"[{where}] {e}") from None
        density = (
            _number(spec, "density", where, low=0.0, low_open=True) if "density" in spec else None
        )
        out[label] = MaterialSpec(label=label, law=law, density=density)
    return out


def _contact(table: dict) -> ContactSpec:
    where = "contact"
    _known(table, {f.name for f in fields(ContactSpec)}, where)
    kwargs: dict[str, Any] = {}
    for key in ("friction", "wall_friction", "punch_friction", "slip_velocity"):
        if key in table:
            kwargs[key] = _number(table, key, where, low=0.0)
    if "penalty_factor" in table:
        kwargs["penalty_factor"] = _number(table, "penalty_factor", where, low=0.0, low_open=True)
    if "friction_law" in table:
        kwargs["friction_law"] = _choice(table, "friction_law", where, ("arctan", "stick_slip"))
    if "augmented_lagrangian" in table:
        kwargs["augmented_lagrangian"] = _flag(table, "augmented_lagrangian", where)
    return ContactSpec(**kwargs)


def _mesh(table: dict) -> MeshSpec:
    where = "mesh"
    _known(table, {"fineness", "kind", "rotation", "accuracy"}, where)
    kwargs: dict[str, Any] = {}
    if "fineness" in table:
        kwargs["fineness"] = _number(table, "fineness", where, low=2.0, high=200.0)
    if "kind" in table:
        kwargs["kind"] = _choice(table, "kind", where, ("structured", "gmsh"))
    if "rotation" in table:
        kwargs["rotation"] = _number(table, "rotation", where, low=0.0)
        if kwargs["rotation"] >= 1.0:
            raise SceneError(
                f"[mesh] rotation is a fraction of the node spacing in [0, 1), got "
                f"{table['rotation']}"
            )
    if "accuracy" in table:
        kwargs["accuracy"] = _number(table, "accuracy", where, low=0.0, low_open=True, high=1.0)
        kwargs["rotation"], kwargs["fineness"] = _setting_for(
            table, kwargs["accuracy"], kwargs.get("rotation")
        )
    elif "rotation" not in kwargs:
        kwargs["rotation"] = default_rotation(kwargs.get("fineness", DEFAULT_FINENESS))
    if kwargs.get("kind", "structured") == "structured" and "fineness" in kwargs:
        _check_structured_area(kwargs["fineness"])
    return MeshSpec(**kwargs)


def _check_structured_area(fineness: float) -> None:
    """Refuse a structured fineness whose polygon loses too much of the disc area (arithmetic:
    the 4 m-gon of mpfem.mesh.disc; gmsh meshes are checked where they are built, gmsh
    fineness 2 already gives an octagon)."""
    try:
        check_area_loss(
            structured_area_loss(fineness),
            4 * divisions_for_fineness(fineness)[0],
            f"[mesh] fineness {fineness:g} (structured)",
        )
    except MeshParameterError as error:
        raise SceneError(str(error)) from None


def _setting_for(table: dict, accuracy: float, rotation: float | None) -> tuple[float, float]:
    """(rotation, fineness) of [mesh] accuracy: the cheapest charted fineness within it at
    ``rotation``, or over every charted rotation when None."""
    if "fineness" in table:
        raise SceneError("[mesh] give fineness or accuracy, not both")
    if table.get("kind", "structured") != "structured":
        raise SceneError("[mesh] accuracy is charted for structured meshes only; give fineness")
    best = best_charted(accuracy)
    if rotation is None:
        if best is None:
            raise SceneError(
                f"[mesh] no charted mesh is within accuracy {accuracy:g}; give fineness"
            )
        return best[0], best[1]
    fineness = cheapest_fineness(accuracy, rotation)
    if fineness is None:
        hint = (
            f"; rotation = {best[0]:g} reaches it at fineness {best[1]:g} ({best[2]:.1%})"
            if best is not None
            else "; none of the charted settings does, give fineness"
        )
        raise SceneError(
            f"[mesh] no charted fineness at rotation {rotation:g} is within accuracy "
            f"{accuracy:g}{hint}"
        )
    return rotation, fineness


def _loading(table: dict) -> LoadingSpec:
    where = "loading"
    _known(table, {f.name for f in fields(LoadingSpec)}, where)
    kwargs: dict[str, Any] = {}
    stops = [k for k in ("target_density", "target_pressure", "punch_displacement") if k in table]
    if len(stops) != 1:
        raise SceneError(
            "[loading] needs exactly one of target_density, target_pressure (MPa), "
            f"punch_displacement (mm); got {', '.join(stops) or 'none'}"
        )
    if "target_density" in table:
        kwargs["target_density"] = _number(table, "target_density", where, low=0.0, low_open=True)
        if kwargs["target_density"] >= 1.0:
            raise SceneError(f"[loading] target_density must be < 1, got {table['target_density']}")
    for key in ("target_pressure", "punch_displacement", "punch_speed"):
        if key in table:
            kwargs[key] = _number(table, key, where, low=0.0, low_open=True)
    if "hold_time" in table:
        kwargs["hold_time"] = _number(table, "hold_time", where, low=0.0)
    if "unload" in table:
        kwargs["unload"] = _flag(table, "unload", where)
    if "displacement_curve" in table:
        kwargs["displacement_curve"] = _curve(table["displacement_curve"])
    return LoadingSpec(**kwargs)


def _curve(value: Any) -> tuple[tuple[float, float], ...]:
    message = "[loading] displacement_curve must be [[t_s, d_mm], ...] with t increasing from 0"
    if not isinstance(value, list) or len(value) < 2:
        raise SceneError(message)
    points = []
    for point in value:
        if not (isinstance(point, list) and len(point) == 2):
            raise SceneError(message)
        t, d = (_number({"v": v}, "v", "loading") for v in point)
        points.append((t, d))
    times = [t for t, _ in points]
    if times[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(times)):
        raise SceneError(message)
    return tuple(points)


def _solver(table: dict) -> SolverSpec:
    if "kind" in table:
        kind = _choice(table, "kind", "solver", ("implicit", "explicit"))
    else:
        kind = "implicit"
    options = {k: v for k, v in table.items() if k != "kind"}
    return SolverSpec(kind=kind, options=options)


def _output(table: dict) -> OutputSpec:
    where = "output"
    _known(table, {f.name for f in fields(OutputSpec)}, where)
    kwargs: dict[str, Any] = {}
    for key in ("record_every", "fields_every"):
        if key in table:
            value = table[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SceneError(f"[output] {key} must be a positive integer, got {value!r}")
            kwargs[key] = value
    if "checkpoint_every" in table:
        kwargs["checkpoint_every"] = _number(
            table, "checkpoint_every", where, low=0.0, low_open=True
        )
    return OutputSpec(**kwargs)
