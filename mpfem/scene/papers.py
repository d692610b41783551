"""The papers' material constants (``mpfem/data/materials.toml``) as scene materials.

The one copy of the constants the studies, benchmarks and tests use: table
``[<paper>.<material>]`` of the data file, keys with their unit (``E_MPa``, ``density_g_cm3``,
...), turned into the scene file's keys (MPa, g/cm^3, 1/s) and a :class:`MaterialSpec`.
"""

from __future__ import annotations

import sys
from functools import cache
from importlib import resources
from typing import Any

from mpfem.scene.errors import SceneError
from mpfem.scene.specs import MaterialSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

# unit suffixes of the data file's keys (the scene file's unit each time)
_UNITS = ("_MPa", "_per_s", "_g_cm3")


@cache
def _data() -> dict[str, Any]:
    text = resources.files("mpfem").joinpath("data", "materials.toml").read_text()
    return tomllib.loads(text)


def paper_materials() -> dict[str, tuple[str, ...]]:
    """Paper short name -> the names of its materials in the data file."""
    return {paper: tuple(table) for paper, table in _data().items()}


def paper_material_table(paper: str, material: str) -> dict[str, Any]:
    """The [materials.LABEL] scene table of ``material`` of ``paper``: ``law``, its
    parameters (MPa, 1/s) and ``density`` (g/cm^3)."""
    data = _data()
    if paper not in data:
        raise SceneError(
            f"no paper {paper!r} in mpfem/data/materials.toml; known: {', '.join(data)}"
        )
    if material not in data[paper]:
        raise SceneError(
            f"no material {material!r} of paper {paper!r} in mpfem/data/materials.toml; "
            f"known: {', '.join(data[paper])}"
        )
    table = {}
    for key, value in data[paper][material].items():
        for unit in _UNITS:
            key = key.removesuffix(unit)
        table[key] = value
    return table


def paper_material(paper: str, material: str, label: str | None = None) -> MaterialSpec:
    """``material`` of ``paper`` (short names as in mpfem/data/materials.toml, e.g.
    ``paper_material("cu-packings-2d", "Cu")``) as the scene material ``label`` (default: the
    material's name)."""
    from mpfem.scene.parse import material_from_table

    return material_from_table(label or material, paper_material_table(paper, material))
