"""The sweep file: parsed and checked into a :class:`SweepSpec`, expanded into planned runs.

See :mod:`mpfem.sweep` for the file format. Structural problems (unknown tables or keys, a vary
key outside the scene tables and ``generate``, empty lists, unequal zip lengths, an invalid base
scene) raise :class:`SweepError` before anything runs; a bad value of one run does not.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w

from mpfem.scene import (
    LAWS,
    ContactSpec,
    LoadingSpec,
    MeshSpec,
    OutputSpec,
    SceneError,
    parse_scene,
)
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions
from mpfem.sweep.errors import SweepError
from mpfem.sweep.generate import GENERATORS, RESERVED_OPTIONS, check_generate_options, option_name

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


MODES = ("grid", "zip")
SWEEP_KEYS = ("scene", "mode", "workers", "scheduler", "retry_failed")
PACKING_FILE = "packing.json"


def _names(cls: type) -> frozenset[str]:
    return frozenset(f.name for f in fields(cls))


# the keys of each scene table, as the scene (and solver options) parsers know them
SCENE_KEYS: dict[str, frozenset[str]] = {
    "packing": frozenset({"file"}),
    "materials": frozenset({"law", "density"}.union(*(names for _, names in LAWS.values()))),
    "contact": _names(ContactSpec),
    "mesh": _names(MeshSpec),
    "loading": _names(LoadingSpec),
    "solver": frozenset({"kind"}) | _names(ImplicitOptions) | _names(ExplicitOptions),
    "output": _names(OutputSpec),
}


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep: base scene data, optional packing generation, varied values.

    Parameters
    ----------
    scene : dict
        The base scene's TOML data (tables as in :mod:`mpfem.scene`); must be a valid scene.
    base : path-like
        The folder the base scene's packing file is relative to (the scene file's folder).
    generate : dict or None
        A packing recipe (:mod:`packings.recipes`): ``kind`` plus its options (those of
        ``mpfem pack KIND``), building each run's packing instead of the base scene's packing
        file.
    vary : dict of str to list
        Dotted keys ``"<scene table>.<key>"`` (``"materials.<label>.<key>"``) or
        ``"generate.<option>"`` to their values, each a non-empty list.
    mode : str
        ``"grid"`` (every combination) or ``"zip"`` (the i-th values together).
    workers : int
        Local worker processes (0: one per CPU core).
    scheduler : str
        A ``dask.distributed`` scheduler address; ``""`` runs local processes.
    retry_failed : bool
        Rerun runs recorded as failed.
    """

    scene: dict[str, Any]
    base: str | os.PathLike = "."
    generate: dict[str, Any] | None = None
    vary: dict[str, list] = field(default_factory=dict)
    mode: str = "grid"
    workers: int = 2
    scheduler: str = ""
    retry_failed: bool = False

    def __post_init__(self) -> None:
        _check_settings(self)
        if not isinstance(self.scene, dict):
            raise SweepError("the base scene must be a dict of scene tables")
        scene = self.scene
        if self.generate is not None:
            _check_generate(self.generate, "generate.kind" in self.vary)
            scene = _with_packing(scene, PACKING_FILE)  # each run writes its own
        try:
            parse_scene(_toml(scene), self.base)
        except SceneError as error:
            raise SweepError(f"the base scene is not valid: {error}") from None
        _check_vary(self)


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep, ready to execute.

    ``scene`` is the run's scene data with ``[packing] file = "packing.json"``; ``packing`` the
    bytes of the base packing file (None when ``generate``, the run's packing recipe options,
    builds it).
    """

    id: str
    parameters: dict[str, Any]
    scene: dict[str, Any]
    packing: bytes | None
    generate: dict[str, Any] | None


def parse_sweep(text: str, base: str | os.PathLike = ".") -> SweepSpec:
    """Parse sweep TOML text; the ``scene`` path is relative to ``base`` (a folder)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SweepError(f"not valid TOML: {error}") from None
    _known(data, ("sweep", "generate", "vary"), "the sweep file")
    settings = data.get("sweep")
    if not isinstance(settings, dict) or not isinstance(settings.get("scene"), str):
        raise SweepError('the sweep file needs [sweep] with scene = "BASE_SCENE.toml"')
    _known(settings, SWEEP_KEYS, "[sweep]")
    scene_path = Path(base) / settings["scene"]
    try:
        scene = tomllib.loads(scene_path.read_text())
    except OSError as error:
        raise SweepError(f"cannot read the base scene {scene_path}: {error.strerror}") from None
    except tomllib.TOMLDecodeError as error:
        raise SweepError(f"the base scene {scene_path} is not valid TOML: {error}") from None
    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise SweepError("[vary] must be a table")
    options = {k: v for k, v in settings.items() if k != "scene"}
    return SweepSpec(
        scene=scene,
        base=scene_path.parent,
        vary=_flatten(vary, ""),
        generate=data.get("generate"),
        **options,
    )


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read and check a sweep file; its scene path is taken from the file's folder."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise SweepError(f"cannot read sweep file {path}: {error.strerror}") from None
    try:
        return parse_sweep(text, base=path.parent)
    except SweepError as error:
        raise SweepError(f"{path}: {error}") from None


def _flatten(table: dict, prefix: str) -> dict[str, Any]:
    """Unquoted dotted TOML keys ``{"contact": {"friction": [...]}}`` as ``"contact.friction"``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def _known(table: dict, allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise SweepError(
            f"unknown key(s) {', '.join(map(repr, unknown))} in {where}; "
            f"known: {', '.join(sorted(allowed))}"
        )


def _check_settings(spec: SweepSpec) -> None:
    if spec.mode not in MODES:
        raise SweepError(f"[sweep] mode must be 'grid' or 'zip', got {spec.mode!r}")
    if isinstance(spec.workers, bool) or not isinstance(spec.workers, int) or spec.workers < 0:
        raise SweepError(f"[sweep] workers must be an integer >= 0, got {spec.workers!r}")
    if not isinstance(spec.scheduler, str):
        raise SweepError(f"[sweep] scheduler must be an address string, got {spec.scheduler!r}")
    if not isinstance(spec.retry_failed, bool):
        raise SweepError(f"[sweep] retry_failed must be true or false, got {spec.retry_failed!r}")


def _check_generate(generate: Any, kind_varied: bool) -> None:
    if not isinstance(generate, dict):
        raise SweepError("[generate] must be a table of packing recipe (`mpfem pack KIND`) options")
    if "kind" not in generate and not kind_varied:
        raise SweepError(f"[generate] needs kind, one of {', '.join(GENERATORS)}")
    reserved = sorted(k for k in generate if option_name(k) in RESERVED_OPTIONS)
    if reserved:
        raise SweepError(
            f"[generate] cannot set {', '.join(reserved)}: each run writes its own packing.json"
        )


def _check_vary(spec: SweepSpec) -> None:
    if not isinstance(spec.vary, dict):
        raise SweepError("[vary] must map dotted keys to lists of values")
    for key, values in spec.vary.items():
        _check_vary_key(key, spec)
        if not isinstance(values, (list, tuple)) or not values:
            raise SweepError(f"[vary] {key!r} must be a non-empty list of values, got {values!r}")
    lengths = {key: len(values) for key, values in spec.vary.items()}
    if spec.mode == "zip" and len(set(lengths.values())) > 1:
        raise SweepError(
            "mode 'zip' needs lists of equal length; got "
            + ", ".join(f"{key}: {n}" for key, n in lengths.items())
        )


def _check_vary_key(key: str, spec: SweepSpec) -> None:
    parts = key.split(".")
    table = parts[0]
    if table == "generate":
        if spec.generate is None:
            raise SweepError(f"[vary] {key!r} needs a [generate] table")
        if len(parts) != 2 or option_name(parts[1]) in RESERVED_OPTIONS:
            raise SweepError(f"[vary] {key!r} must be generate.OPTION of the packing recipe")
        return
    if table not in SCENE_KEYS:
        raise SweepError(
            f"[vary] {key!r}: {table!r} is not a scene table ({', '.join(SCENE_KEYS)}) or generate"
        )
    if table == "materials":
        label = ".".join(parts[1:-1])
        if len(parts) < 3 or label not in spec.scene.get("materials", {}):
            raise SweepError(
                f"[vary] {key!r} must be materials.LABEL.KEY with a LABEL of the base scene "
                f"({', '.join(spec.scene.get('materials', {}))})"
            )
    elif len(parts) != 2:
        raise SweepError(f"[vary] {key!r} must be {table}.KEY")
    if parts[-1] not in SCENE_KEYS[table]:
        raise SweepError(
            f"[vary] {key!r}: unknown key {parts[-1]!r} of [{table}]; "
            f"known: {', '.join(sorted(SCENE_KEYS[table]))}"
        )
    if table == "packing" and spec.generate is not None:
        raise SweepError("[vary] packing.file cannot vary together with [generate]")


def _toml(data: dict) -> str:
    try:
        return tomli_w.dumps(data)
    except (TypeError, ValueError) as error:
        raise SweepError(f"a scene value cannot be written as TOML: {error}") from None


def _with_packing(scene: dict, packing: Any) -> dict:
    out = copy.deepcopy(scene)
    out["packing"] = {"file": packing}
    return out


def combinations(spec: SweepSpec) -> list[dict[str, Any]]:
    """The runs' parameters, ``{vary key: value}``, in grid or zip order."""
    keys = list(spec.vary)
    lists = [spec.vary[key] for key in keys]
    rows = itertools.product(*lists) if spec.mode == "grid" else zip(*lists, strict=True)
    return [dict(zip(keys, row, strict=True)) for row in rows]


def run_id(scene: dict[str, Any], packing: bytes | None, generate: dict | None) -> str:
    """First 12 hex digits of the sha256 of the run's canonical JSON.

    The canonical JSON (sorted keys, no spaces) is of the run's scene data with the packing
    file replaced by the sha256 of the packing bytes, or by the generate dict when the run
    generates its packing. Equal scenes get equal ids whatever the packing file is called.
    """
    if packing is not None:
        identity = _with_packing(scene, hashlib.sha256(packing).hexdigest())
    else:
        identity = _with_packing(scene, generate)
    try:
        text = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as error:
        raise SweepError(f"a run's values cannot be hashed: {error}") from None
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def plan_runs(spec: SweepSpec) -> list[PlannedRun]:
    """Expand a sweep into its runs: overrides applied, packing bytes read, ids computed."""
    packing_bytes: dict[Path, bytes] = {}
    runs = []
    for parameters in combinations(spec):
        scene = copy.deepcopy(spec.scene)
        generate = None
        if spec.generate is not None:
            generate = {option_name(k): v for k, v in spec.generate.items()}
        for key, value in parameters.items():
            table, *path = key.split(".")
            if table == "generate":
                generate[option_name(path[0])] = value
            elif table == "materials":
                scene["materials"][".".join(path[:-1])][path[-1]] = value
            else:
                scene.setdefault(table, {})[path[0]] = value
        packing = None
        if generate is None:
            packing = _packing_bytes(Path(spec.base) / scene["packing"]["file"], packing_bytes)
        else:
            check_generate_options(generate)
        scene = _with_packing(scene, PACKING_FILE)
        _toml(scene)
        identity = run_id(scene, packing, generate)
        runs.append(PlannedRun(identity, parameters, scene, packing, generate))
    _refuse_duplicates(runs)
    return runs


def _packing_bytes(path: Path, cache: dict[Path, bytes]) -> bytes:
    if path not in cache:
        try:
            cache[path] = path.read_bytes()
        except OSError as error:
            raise SweepError(f"cannot read packing file {path}: {error.strerror}") from None
    return cache[path]


def _refuse_duplicates(runs: list[PlannedRun]) -> None:
    first: dict[str, PlannedRun] = {}
    for run in runs:
        if run.id in first:
            raise SweepError(
                f"runs {first[run.id].parameters} and {run.parameters} are the same scene "
                f"(id {run.id}); give each value once"
            )
        first[run.id] = run
