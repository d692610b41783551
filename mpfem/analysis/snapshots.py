"""A run's field snapshots read back as arrays: nodes, quads, bodies, fields, body boundaries.

A :class:`Snapshot` is the deformed 2D multi-body quad mesh at one instant, with the die it sits
in (width, current cavity height) when known. :func:`read_run` opens an output folder (see
:mod:`mpfem.results.files`) and pairs each VTU of ``fields/series.pvd`` with the history row
of the same time, so a snapshot knows its punch pressure and cavity height.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4, QUAD9
from mpfem.results.files import HISTORY, read_history
from mpfem.results.recorder import FieldSnapshot


class AnalysisError(ValueError):
    """Input the analysis cannot work on (named in the message)."""


@dataclass(frozen=True, eq=False)
class Boundary:
    """Boundary segments of every body, grouped body by body.

    Attributes
    ----------
    segments : ndarray of int, shape (n_segments, 2)
        Node pairs, oriented with the body on the left (counter-clockwise quads).
    segment_body : ndarray of int, shape (n_segments,)
        Body of each segment, non-decreasing.
    body_start : ndarray of int, shape (n_bodies + 1,)
        Body ``b`` owns ``segments[body_start[b]:body_start[b + 1]]``.
    """

    segments: np.ndarray
    segment_body: np.ndarray
    body_start: np.ndarray

    def of_body(self, body: int) -> np.ndarray:
        """Segments (node pairs) of one body, shape (k, 2)."""
        return self.segments[self.body_start[body] : self.body_start[body + 1]]


@dataclass(frozen=True, eq=False)
class Snapshot:
    """The deformed multi-body mesh at one instant (2D, quads).

    Parameters
    ----------
    time_s : float
        Physical time, s.
    nodes : ndarray, shape (n_nodes, 2)
        Current node coordinates, mm.
    quads : ndarray of int, shape (n_elements, 4)
        Connectivity, counter-clockwise (Quad9 runs: the four bilinear quads of every
        element, :func:`linear_cells`).
    element_body : ndarray of int, shape (n_elements,)
        Body (particle) of each element, 0 .. n_bodies - 1.
    element_material : ndarray of int, shape (n_elements,)
        Material index of each element.
    cell_data, point_data : dict of str -> ndarray
        Element fields (n_elements,) and nodal fields (n_nodes, ...) as written by the solver
        (``von_mises`` MPa, ``equivalent_plastic_strain``, ``pressure`` MPa, ``displacement`` mm,
        optionally ``contact_force`` N/mm).
    die_width : float or None
        Die cavity width, mm (walls at x = 0 and x = die_width).
    cavity_height : float or None
        Current top punch height above the bottom punch (y = 0), mm.
    body_material : tuple of str or None
        Material label of each body (from the packing), when known.
    punch_pressure : float or None
        Punch pressure at this instant, MPa (from the history), when known.
    stage : str or None
        Stage of the run (``"load"``, ``"hold"``, ``"release"``), when known.
    """

    time_s: float
    nodes: np.ndarray
    quads: np.ndarray
    element_body: np.ndarray
    element_material: np.ndarray
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    point_data: dict[str, np.ndarray] = field(default_factory=dict)
    die_width: float | None = None
    cavity_height: float | None = None
    body_material: tuple[str, ...] | None = None
    punch_pressure: float | None = None
    stage: str | None = None

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes, dtype=float)
        quads = np.asarray(self.quads, dtype=np.int64)
        if nodes.ndim != 2 or nodes.shape[1] != 2:
            raise AnalysisError(f"snapshot nodes must have shape (n, 2), got {nodes.shape}")
        if quads.ndim != 2 or quads.shape[1] != 4:
            raise AnalysisError(f"snapshot cells must be quads (m, 4), got {quads.shape}")
        if quads.size and (quads.min() < 0 or quads.max() >= len(nodes)):
            raise AnalysisError("quad connectivity refers to nodes that do not exist")
        body = np.asarray(self.element_body, dtype=np.int64)
        material = np.asarray(self.element_material, dtype=np.int64)
        if body.shape != (len(quads),) or material.shape != (len(quads),):
            raise AnalysisError("element_body and element_material need one entry per quad")
        if body.size and (body.min() < 0):
            raise AnalysisError("body ids must be >= 0")
        for name, value in (("nodes", nodes), ("quads", quads)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "element_body", body)
        object.__setattr__(self, "element_material", material)
        if self.body_material is not None:
            labels = tuple(str(m) for m in self.body_material)
            if len(labels) != self.n_bodies:
                raise AnalysisError(
                    f"{len(labels)} body materials given for {self.n_bodies} bodies"
                )
            object.__setattr__(self, "body_material", labels)

    # ---- sizes -------------------------------------------------------------------------------
    @property
    def n_bodies(self) -> int:
        """Number of bodies (highest body id + 1)."""
        return int(self.element_body.max()) + 1 if self.element_body.size else 0

    @property
    def n_elements(self) -> int:
        """Number of quads."""
        return len(self.quads)

    # ---- fields ------------------------------------------------------------------------------
    def cell_field(self, name: str) -> np.ndarray:
        """Element field ``name``, shape (n_elements,); AnalysisError if absent."""
        if name not in self.cell_data:
            raise AnalysisError(
                f"the snapshot has no cell field {name!r} ({sorted(self.cell_data)})"
            )
        value = np.asarray(self.cell_data[name], dtype=float)
        if value.shape != (self.n_elements,):
            raise AnalysisError(f"cell field {name!r} has shape {value.shape}, not one per quad")
        return value

    def materials_of_bodies(self) -> tuple[str, ...]:
        """Material label of each body: from the packing, else ``"material <id>"``."""
        if self.body_material is not None:
            return self.body_material
        first = np.full(self.n_bodies, -1, dtype=np.int64)
        first[self.element_body[::-1]] = self.element_material[::-1]
        return tuple(f"material {m}" for m in first)

    def die(self) -> tuple[float, float]:
        """(width, cavity height), mm; AnalysisError when either is unknown."""
        if self.die_width is None or self.cavity_height is None:
            raise AnalysisError(
                "the die width and cavity height of this snapshot are unknown "
                "(read it with read_run from a folder with packing.json and history.csv, "
                "or pass die_width and cavity_height)"
            )
        return float(self.die_width), float(self.cavity_height)

    # ---- geometry ----------------------------------------------------------------------------
    @cached_property
    def element_areas(self) -> np.ndarray:
        """Signed quad areas, mm^2, shape (n_elements,) (:func:`element_measures` of Quad4)."""
        return element_measures(QUAD4, self.nodes, self.quads)

    @cached_property
    def element_centroids(self) -> np.ndarray:
        """Area centroids of the quads (exact, two triangles), mm, shape (n_elements, 2)."""
        x = self.nodes[self.quads]
        centroids = np.zeros((self.n_elements, 2))
        weights = np.zeros(self.n_elements)
        for a, b, c in ((0, 1, 2), (0, 2, 3)):
            d1, d2 = x[:, b] - x[:, a], x[:, c] - x[:, a]
            area = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
            centroids += area[:, None] * (x[:, a] + x[:, b] + x[:, c]) / 3.0
            weights += area
        safe = np.where(weights != 0.0, weights, 1.0)
        return centroids / safe[:, None]

    @cached_property
    def body_areas(self) -> np.ndarray:
        """Current area of each body, mm^2, shape (n_bodies,)."""
        return np.bincount(self.element_body, self.element_areas, minlength=self.n_bodies)

    @cached_property
    def body_centroids(self) -> np.ndarray:
        """Current area centroid of each body, mm, shape (n_bodies, 2)."""
        weighted = self.element_centroids * self.element_areas[:, None]
        sums = np.column_stack(
            [
                np.bincount(self.element_body, weighted[:, k], minlength=self.n_bodies)
                for k in (0, 1)
            ]
        )
        return sums / self.body_areas[:, None]

    @cached_property
    def boundary(self) -> Boundary:
        """Boundary segments of every body (edges used by exactly one quad)."""
        return boundary_of_quads(self.quads, self.element_body)


# the four bilinear quads of a Quad9 (its node order: corners, mid-edge nodes, centre), each
# counter-clockwise: the analysis reads Quad9 snapshots on this linear refinement
QUAD9_SUBQUADS = np.array([[0, 4, 8, 7], [4, 1, 5, 8], [8, 5, 2, 6], [7, 8, 6, 3]])


def linear_cells(
    elements: np.ndarray, cell_data: dict[str, np.ndarray]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Quad4 cells (m', 4) and their cell data for a snapshot's elements: Quad4 as they are,
    Quad9 split into their four bilinear quads (:data:`QUAD9_SUBQUADS`, each taking its
    element's cell values: the body boundary becomes the polygon through all boundary nodes,
    mid-edge nodes included)."""
    elements = np.asarray(elements, dtype=np.int64)
    if elements.ndim != 2 or elements.shape[1] != QUAD9.nodes_per_element:
        return elements, cell_data
    quads = elements[:, QUAD9_SUBQUADS].reshape(-1, 4)
    return quads, {name: np.repeat(np.asarray(v), 4, axis=0) for name, v in cell_data.items()}


def boundary_of_quads(quads: np.ndarray, element_body: np.ndarray) -> Boundary:
    """The edges used by one quad only, oriented as in their quad, grouped by body.

    Parameters
    ----------
    quads : ndarray of int, shape (n_elements, 4)
        Counter-clockwise connectivity.
    element_body : ndarray of int, shape (n_elements,)
        Body of each quad.
    """
    edges = quads[:, QUAD4.facets].reshape(-1, 2)
    owner = np.repeat(element_body, 4)
    _, inverse, counts = np.unique(
        np.sort(edges, axis=1), axis=0, return_inverse=True, return_counts=True
    )
    once = counts[inverse.ravel()] == 1
    segments, segment_body = edges[once], owner[once]
    order = np.argsort(segment_body, kind="stable")
    segments, segment_body = segments[order], segment_body[order]
    n_bodies = int(element_body.max()) + 1 if element_body.size else 0
    start = np.searchsorted(segment_body, np.arange(n_bodies + 1))
    return Boundary(segments, segment_body, start)


def snapshot_from_fields(fields: FieldSnapshot, **context) -> Snapshot:
    """A :class:`Snapshot` from a solver's in-memory :class:`FieldSnapshot`.

    ``context`` takes the optional :class:`Snapshot` fields (``die_width``, ``cavity_height``,
    ``body_material``, ``punch_pressure``, ``stage``).
    """
    quads, cells = linear_cells(
        fields.elements, {k: np.asarray(v) for k, v in fields.cell_data.items()}
    )
    if "body_id" not in cells:
        raise AnalysisError("the field snapshot has no cell field 'body_id'")
    body = cells["body_id"]
    material = cells.get("material_id", np.zeros_like(body))
    nodes = np.asarray(fields.nodes, dtype=float)
    return Snapshot(
        time_s=float(fields.time_s),
        nodes=nodes[:, :2],
        quads=quads,
        element_body=body,
        element_material=material,
        cell_data=cells,
        point_data={k: np.asarray(v) for k, v in fields.point_data.items()},
        **context,
    )


def read_snapshot(path: str | os.PathLike, **context) -> Snapshot:
    """Read one VTU snapshot (meshio) written by :class:`mpfem.results.files.FileRecorder`.

    ``context`` as in :func:`snapshot_from_fields`; ``time_s`` may be given too (default 0).
    """
    import meshio

    mesh = meshio.read(path)
    points = np.asarray(mesh.points, dtype=float)
    if points.shape[1] == 3 and np.any(points[:, 2] != 0.0):
        raise AnalysisError(f"{path}: 3D snapshots are not analysed yet (points have z != 0)")
    kinds = [block.type for block in mesh.cells]
    if kinds not in ([QUAD4.meshio_cell], [QUAD9.meshio_cell]):
        raise AnalysisError(
            f"{path}: the particle analysis reads one block of {QUAD4.meshio_cell!r} or "
            f"{QUAD9.meshio_cell!r} cells (2D snapshots), got {kinds}"
        )
    quads, cells = linear_cells(
        mesh.cells[0].data, {name: np.asarray(values[0]) for name, values in mesh.cell_data.items()}
    )
    if "body_id" not in cells:
        raise AnalysisError(f"{path}: no cell field 'body_id'")
    body = cells["body_id"]
    points_2d = {
        k: (np.asarray(v)[:, :2] if np.ndim(v) == 2 and np.shape(v)[1] == 3 else np.asarray(v))
        for k, v in mesh.point_data.items()
    }
    time_s = context.pop("time_s", 0.0)
    return Snapshot(
        time_s=float(time_s),
        nodes=points[:, :2],
        quads=quads,
        element_body=body,
        element_material=cells.get("material_id", np.zeros_like(body)),
        cell_data=cells,
        point_data=points_2d,
        **context,
    )


@dataclass(frozen=True, eq=False)
class RunOutput:
    """A run's output folder opened for analysis.

    Attributes
    ----------
    folder : Path
        The output folder.
    rows : list of dict
        History rows (empty when there is no history.csv).
    packing : packings.model.Packing or None
        The packing as run (``packing.json``), when present.
    snapshot_files : list of (float, Path)
        (time s, VTU path) of each snapshot, in series order.
    """

    folder: Path
    rows: list[dict]
    packing: object | None
    snapshot_files: list[tuple[float, Path]]

    def history_row_at(self, time_s: float) -> dict | None:
        """The history row whose time is nearest ``time_s`` (None without a history)."""
        if not self.rows:
            return None
        times = np.array([float(row["time_s"]) for row in self.rows])
        return self.rows[int(np.argmin(np.abs(times - time_s)))]

    def snapshot(self, index: int) -> Snapshot:
        """Snapshot ``index`` (negative counts from the end) with its die, pressure and stage."""
        if not self.snapshot_files:
            raise AnalysisError(f"{self.folder} holds no field snapshots")
        time_s, path = self.snapshot_files[index]
        row = self.history_row_at(time_s)
        context: dict = {"time_s": time_s}
        if self.packing is not None:
            context["die_width"] = float(self.packing.die.width)
            context["body_material"] = tuple(str(m) for m in self.packing.material)
        if row is not None:
            context["cavity_height"] = float(row["cavity_height_mm"])
            context["punch_pressure"] = float(row["punch_pressure_MPa"])
            context["stage"] = str(row["stage"])
        elif self.packing is not None:
            context["cavity_height"] = float(self.packing.die.height)
        return read_snapshot(path, **context)

    def snapshot_pressures(self) -> np.ndarray:
        """Punch pressure (MPa) at each snapshot, NaN where the history says nothing."""
        out = np.full(len(self.snapshot_files), np.nan)
        for k, (time_s, _) in enumerate(self.snapshot_files):
            row = self.history_row_at(time_s)
            if row is not None:
                out[k] = float(row["punch_pressure_MPa"])
        return out

    def snapshot_near_pressure(self, pressure: float, stage: str | None = "load") -> int:
        """Index of the snapshot (of ``stage``; None: any) whose punch pressure is nearest."""
        pressures = self.snapshot_pressures()
        stages = [(self.history_row_at(t) or {}).get("stage") for t, _ in self.snapshot_files]
        usable = [
            k
            for k in range(len(pressures))
            if np.isfinite(pressures[k]) and (stage is None or stages[k] == stage)
        ]
        if not usable:
            raise AnalysisError(
                f"{self.folder}: no snapshot with a known punch pressure in stage {stage!r}"
            )
        return min(usable, key=lambda k: abs(pressures[k] - pressure))


def read_run(folder: str | os.PathLike) -> RunOutput:
    """Open a run's output folder: history, packing and the snapshot series (any may be absent).

    Raises
    ------
    AnalysisError
        When ``folder`` is not a directory.
    """
    import packings

    folder = Path(folder)
    if not folder.is_dir():
        raise AnalysisError(f"{folder}: not a run output folder")
    rows = read_history(folder / HISTORY) if (folder / HISTORY).is_file() else []
    packing = (
        packings.load(folder / "packing.json") if (folder / "packing.json").is_file() else None
    )
    return RunOutput(folder, rows, packing, read_series(folder))


def read_series(folder: str | os.PathLike) -> list[tuple[float, Path]]:
    """(time s, VTU path) of every snapshot listed in ``folder/fields/series.pvd``, in order."""
    pvd = Path(folder) / "fields" / "series.pvd"
    if not pvd.is_file():
        return []
    found = re.findall(r'timestep="([^"]+)" file="([^"]+)"', pvd.read_text())
    return [(float(t), pvd.parent / name) for t, name in found]
