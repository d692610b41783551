"""What a compaction run hands to its outputs: history rows, field snapshots, checkpoints.

A solver calls, in this order of frequency:

- ``recorder.record(row)`` once per recorded step, ``row`` a dict holding at least
  :data:`HISTORY_COLUMNS` (further keys are kept as extra columns);
- ``recorder.snapshot(fields)`` now and then, with a :class:`FieldSnapshot`;
- ``recorder.checkpoint(state)`` at the checkpoint interval, ``state`` a flat dict of NumPy arrays
  and numbers that is enough to continue the run exactly (no objects: it is stored as NPZ
  without pickle);
- ``recorder.finish(summary)`` once at the end, ``summary`` a JSON-ready dict.

``stage`` is ``"load"``, ``"hold"`` or ``"release"``. Units of the history: lengths mm, pressures
MPa, time s; energies per unit thickness in 2D,
N mm / mm (= mJ/mm); ``max_penetration`` as a fraction of the local element size.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

HISTORY_COLUMNS = (
    "step",
    "time_s",
    "stage",
    "punch_displacement_mm",
    "cavity_height_mm",
    "relative_density",
    "punch_pressure_MPa",
    "bottom_pressure_MPa",
    "wall_force_N_per_mm",
    "true_strain",
    "kinetic_energy",
    "internal_energy",
    "external_work",
    "friction_dissipation",
    "max_penetration",
    "iterations",
    "time_step_s",
    "wall_time_s",
)


@dataclass(frozen=True)
class FieldSnapshot:
    """Fields on the deformed multi-body mesh at one instant.

    Parameters
    ----------
    step : int
        Solver step number.
    time_s : float
        Physical time, s.
    nodes : ndarray, shape (n_nodes, dim)
        Current node coordinates, mm.
    elements : ndarray of int, shape (n_elements, 4)
        Quad connectivity.
    point_data : dict of str -> ndarray
        Nodal fields, at least ``displacement`` (n_nodes, dim) mm.
    cell_data : dict of str -> ndarray
        Element fields, at least ``von_mises`` MPa, ``equivalent_plastic_strain``, ``pressure``
        MPa (= -trace(sigma)/3), ``body_id``, ``material_id``; each shape (n_elements,).
    """

    step: int
    time_s: float
    nodes: np.ndarray
    elements: np.ndarray
    point_data: dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)


class Recorder(Protocol):
    """The output side of a run (see the module docstring for when each is called)."""

    def record(self, row: dict[str, float | int | str]) -> None:
        """Append one history row."""

    def snapshot(self, fields: FieldSnapshot) -> None:
        """Write one field snapshot."""

    def checkpoint(self, state: dict[str, np.ndarray | float | int | str]) -> None:
        """Store everything needed to resume."""

    def finish(self, summary: dict) -> None:
        """Write the run summary."""


class MemoryRecorder:
    """A recorder that keeps everything in memory (tests, notebooks, sweeps)."""

    def __init__(self) -> None:
        self.rows: list[dict] = []
        self.snapshots: list[FieldSnapshot] = []
        self.checkpoints: list[dict] = []
        self.summary: dict | None = None

    def record(self, row: dict[str, float | int | str]) -> None:
        """Append one history row (copied)."""
        self.rows.append(dict(row))

    def snapshot(self, fields: FieldSnapshot) -> None:
        """Keep one field snapshot."""
        self.snapshots.append(fields)

    def checkpoint(self, state: dict[str, np.ndarray | float | int | str]) -> None:
        """Keep a deep copy of the state."""
        self.checkpoints.append({k: np.array(v, copy=True) for k, v in state.items()})

    def finish(self, summary: dict) -> None:
        """Keep the summary."""
        self.summary = summary

    def column(self, name: str) -> np.ndarray:
        """One history column as an array."""
        return np.array([row[name] for row in self.rows])
