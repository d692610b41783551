"""Packing files: the documented JSON schema ``mpfem.packing/1`` (lengths in mm).

    {"schema": "mpfem.packing/1", "dim": 2, "units": "mm",
     "die": {"width": W, "height": H},                 # 3D adds "depth"
                                                       # optional "mirror_walls": true (2D)
     "particles": {"x": [...], "y": [...], "radius": [...], "material": [...]},  # 3D adds "z"
     "meta": {...}}

In 3D the vertical axis is z; in 2D it is y. Files are written atomically (a temporary file in
the same folder, then renamed), so a crash never leaves a half-written packing.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from packings.model import Die, Packing, PackingError

SCHEMA = "mpfem.packing/1"
# The most particles a file may hold: as many as the largest lattice mpfem builds
# (packings.lattice.MAX_LATTICE_DISCS), far beyond any run; a longer file is refused unread.
MAX_PARTICLES = 10_000_000
_AXES = {2: ("x", "y"), 3: ("x", "y", "z")}


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give what open() would
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    """The process's file-creation mask (read by setting it and setting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def to_dict(packing: Packing) -> dict[str, Any]:
    """The packing as a JSON-ready dict following ``mpfem.packing/1``."""
    die: dict[str, float] = {"width": float(packing.die.width), "height": float(packing.die.height)}
    if packing.dim == 3:
        die["depth"] = float(packing.die.depth)
    if packing.die.mirror_walls:
        die["mirror_walls"] = True
    particles: dict[str, list] = {
        axis: packing.centres[:, k].tolist() for k, axis in enumerate(_AXES[packing.dim])
    }
    particles["radius"] = packing.radii.tolist()
    particles["material"] = packing.material.tolist()
    return {
        "schema": SCHEMA,
        "dim": packing.dim,
        "units": "mm",
        "die": die,
        "particles": particles,
        "meta": packing.meta,
    }


def dumps(packing: Packing) -> str:
    """Serialise deterministically: same packing, same bytes."""
    return json.dumps(to_dict(packing), indent=1, sort_keys=True, allow_nan=False) + "\n"


def save(packing: Packing, path: str | os.PathLike) -> None:
    """Validate and write a packing file atomically."""
    packing.validate()
    atomic_write_bytes(path, dumps(packing).encode())


def from_dict(data: Any) -> Packing:
    """Build and validate a packing from a parsed ``mpfem.packing/1`` document.

    Raises :class:`PackingError` naming the problem for any document that is not a valid
    packing: wrong types (strings for numbers, nested lists, scalars for lists), missing or
    unknown keys, non-finite or huge numbers, more than :data:`MAX_PARTICLES` particles.
    """
    if not isinstance(data, dict):
        raise PackingError("a packing file must hold a JSON object")
    schema = data.get("schema")
    if schema != SCHEMA:
        raise PackingError(f"unknown packing schema {schema!r}; expected {SCHEMA!r}")
    for key in ("dim", "die", "particles"):
        if key not in data:
            raise PackingError(f"packing file misses the key {key!r}")
    dim = data["dim"]
    if isinstance(dim, bool) or not isinstance(dim, int) or dim not in _AXES:
        raise PackingError(f"'dim' must be 2 or 3, got {dim!r}")
    if data.get("units", "mm") != "mm":
        raise PackingError(f"packing units must be 'mm', got {data['units']!r}")
    if not isinstance(data["die"], dict):
        raise PackingError(f"'die' must be an object of lengths, got {data['die']!r:.60}")
    die_keys = ("width", "height") + (("depth",) if dim == 3 else ())
    die_values = [_number(data["die"], k, "die") for k in die_keys]
    particles = data["particles"]
    if not isinstance(particles, dict):
        raise PackingError("'particles' must be an object of arrays")
    names = _AXES[dim] + ("radius", "material")
    for name in names:
        if name not in particles:
            raise PackingError(f"packing file misses the key 'particles.{name}'")
        if not isinstance(particles[name], list):
            kind = "non-empty strings" if name == "material" else "numbers"
            raise PackingError(f"'particles.{name}' must be a list of {kind}")
    n = len(particles["radius"])
    for name in names:
        if len(particles[name]) != n:
            raise PackingError(
                f"'particles.{name}' has {len(particles[name])} entries, 'radius' has {n}"
            )
    if n > MAX_PARTICLES:
        raise PackingError(f"the packing holds {n} particles; at most {MAX_PARTICLES} are read")
    columns = [_numbers(particles, k) for k in _AXES[dim] + ("radius",)]
    material = particles["material"]
    if not all(isinstance(m, str) and m for m in material):
        raise PackingError("'particles.material' must hold non-empty strings")
    mirror = data["die"].get("mirror_walls", False)
    if not isinstance(mirror, bool):
        raise PackingError(f"'die.mirror_walls' must be true or false, got {mirror!r}")
    unknown = sorted(set(data["die"]) - set(die_keys) - {"mirror_walls"})
    if unknown:
        raise PackingError(f"unknown key(s) in 'die': {', '.join(unknown)}")
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise PackingError(f"'meta' must be an object, got {type(meta).__name__}")
    die = Die(*die_values[:2], die_values[2] if dim == 3 else None, mirror_walls=mirror)
    packing = Packing(
        die=die,
        centres=np.column_stack(columns[:-1]),
        radii=columns[-1],
        material=np.array(material, dtype=str),
        meta=dict(meta),
    )
    return packing.validate()


def load(path: str | os.PathLike) -> Packing:
    """Read and validate a packing file; :class:`PackingError` names any problem."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise PackingError(f"cannot read packing file {path}: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise PackingError(f"{path} is not UTF-8 text (byte {e.start}): not a packing") from None
    return loads(text, source=str(path))


def loads(text: str, source: str = "the packing text") -> Packing:
    """Parse and validate packing JSON text; :class:`PackingError` names any problem, prefixed
    by ``source`` (the file name)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise PackingError(f"{source} is not valid JSON: {e}") from None
    except (ValueError, RecursionError) as e:  # an integer of > 4300 digits, nesting too deep
        raise PackingError(f"{source} is not a readable packing: {e!s:.100}") from None
    try:
        return from_dict(data)
    except PackingError as e:
        raise PackingError(f"{source}: {e}") from None


def _number(obj: dict, key: str, where: str) -> float:
    if key not in obj:
        raise PackingError(f"packing file misses the key '{where}.{key}'")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
        raise PackingError(f"'{where}.{key}' must be a finite number, got {value!r:.60}")
    return float(value)


def _finite(value: int | float) -> bool:
    """Whether a JSON number is finite as a float (an integer beyond 1.8e308 is not)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _numbers(particles: dict, key: str) -> np.ndarray:
    values = particles[key]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise PackingError(f"'particles.{key}' must be a list of numbers")
    finite = [_finite(v) for v in values]
    if not all(finite):
        raise PackingError(f"'particles.{key}' of particle {finite.index(False)} is not finite")
    return np.array(values, dtype=float)
