"""What the loading driver keeps around the steps: history rows, snapshots, checkpoints, statistics.

A :class:`RunLog` holds the counters and peak values of one run (restored exactly on resume),
builds the history row of a step, decides when a snapshot or checkpoint is due and reports each
recorded row to the run's progress sink (:mod:`mpfem.progress`: a status bar or a status line
every few seconds with the stage's percentage and the time left, not a line per step).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from mpfem.compaction.die_contact import ContactEvaluation
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.measures import EnergyLedger, mesh_area, relative_density
from mpfem.compaction.model import CompactionModel
from mpfem.progress import ProgressSink, as_sink, stage_fraction
from mpfem.results.recorder import FieldSnapshot, Recorder


class CompactionError(RuntimeError):
    """A run that cannot go on: non-convergence, inversion, energy blow-up (message says what to
    change); a checkpoint of the last good state was written before it was raised."""


@dataclass
class Statistics:
    """Counters and extremes of a run (restored on resume)."""

    steps: int = 0
    iterations: int = 0
    cutbacks: int = 0
    records: int = 0
    max_penetration: float = 0.0
    peak_pressure: float = 0.0
    peak_density: float = 0.0
    peak_step: int = 0
    peak_compact_height: float = math.nan
    max_kinetic_ratio: float = 0.0
    wall_time_before: float = 0.0


@dataclass
class RunLog:
    """History, snapshot and checkpoint logic of one run.

    ``progress`` is a progress sink, a callable taking one line (wrapped in
    :class:`mpfem.progress.LineProgress`) or None; ``program`` gives the stage fractions it
    shows (none without it).
    """

    model: CompactionModel
    recorder: Recorder
    progress: ProgressSink | Callable[[str], None] | None
    record_every: int
    fields_every: int
    checkpoint_every: float
    stats: Statistics = field(default_factory=Statistics)
    warnings: list[str] = field(default_factory=list)
    started: float = field(default_factory=time.perf_counter)
    last_checkpoint: float = field(default_factory=time.perf_counter)
    program: LoadingProgram | None = None

    def __post_init__(self) -> None:
        self.sink = as_sink(self.progress)

    @property
    def wall_time(self) -> float:
        """Wall time of the run so far, s (earlier runs before a resume included)."""
        return self.stats.wall_time_before + time.perf_counter() - self.started

    @property
    def punch_area(self) -> float:
        """Area of the punch face, mm^2: per mm thickness in 2D, the die width W (mm); in 3D
        the model's punch area (width x depth); pressure = force / punch_area (MPa)."""
        return self.model.punch_area

    def warn(self, message: str, kind: str | None = None) -> None:
        """Keep a warning and print it, once per ``kind`` (default: per message text)."""
        key = f"[{kind}] " if kind else ""
        if any(w == message or (key and w.startswith(key)) for w in self.warnings):
            return
        self.warnings.append(key + message)
        self.sink.message(f"warning: {key}{message}")

    def row(
        self,
        step: int,
        time_s: float,
        stage: str,
        travel: float,
        nodes: np.ndarray,
        contacts: ContactEvaluation,
        energy: EnergyLedger,
        iterations: int,
        time_step: float,
        extra: dict | None = None,
    ) -> dict:
        """The history row of a step (HISTORY_COLUMNS and extra columns)."""
        model = self.model
        height = model.initial_height - travel
        area = self.punch_area
        internal = energy.internal
        row = {
            "step": step,
            "time_s": time_s,
            "stage": stage,
            "punch_displacement_mm": travel,
            "cavity_height_mm": height,
            "relative_density": relative_density(model.solid_area, area, height),
            "punch_pressure_MPa": contacts.top_force / self.punch_area,
            "bottom_pressure_MPa": contacts.bottom_force / self.punch_area,
            "wall_force_N_per_mm": contacts.wall_force,
            "true_strain": math.log(model.initial_height / height),
            "kinetic_energy": energy.kinetic,
            "internal_energy": internal,
            "external_work": energy.external,
            "friction_dissipation": energy.friction,
            "max_penetration": contacts.max_penetration_fraction,
            "iterations": iterations,
            "time_step_s": time_step,
            "wall_time_s": self.wall_time,
            "relative_density_mesh": (
                mesh_area(nodes, model.mesh.elements, model.element) / (area * height)
            ),
            "relative_density_disc": model.disc_area / (area * height),
            "penalty_energy": energy.penalty,
            "numerical_dissipation": energy.numerical,
            "energy_balance_error": energy.balance_error,
            "kinetic_to_internal": energy.kinetic / internal if internal > 0.0 else 0.0,
            "wall_friction_force_N_per_mm": contacts.wall_friction_force,
            "compact_height_mm": float(nodes[:, -1].max() - nodes[:, -1].min()),
        }
        row.update(extra or {})
        return row

    def record(self, row: dict) -> bool:
        """Hand a row to the recorder, track peaks, print progress; True if a snapshot is due."""
        stats = self.stats
        stats.max_penetration = max(stats.max_penetration, row["max_penetration"])
        if row["punch_pressure_MPa"] > stats.peak_pressure:
            stats.peak_pressure = row["punch_pressure_MPa"]
            stats.peak_step = row["step"]
        stats.peak_density = max(stats.peak_density, row["relative_density"])
        self.recorder.record(row)
        stats.records += 1
        fraction = stage_fraction(self.program, row) if self.program is not None else None
        self.sink.update(row, fraction)
        return stats.records % self.fields_every == 0

    def snapshot(
        self,
        step: int,
        time_s: float,
        nodes: np.ndarray,
        cell_fields: dict[str, np.ndarray],
        label: str,
        contact_force: np.ndarray | None = None,
    ) -> None:
        """Write a field snapshot of the current configuration.

        ``contact_force`` (n_nodes, d) N/mm (3D: N), the contact force on each node, is written
        as the point field of the same name (the analysis reads force chains from it).
        """
        mesh = self.model.mesh
        cell_data = dict(cell_fields)
        cell_data["body_id"] = mesh.element_body.copy()
        cell_data["material_id"] = mesh.element_material.copy()
        point_data = {"displacement": nodes - mesh.nodes}
        if contact_force is not None:
            point_data["contact_force"] = np.array(contact_force, dtype=float)
        self.recorder.snapshot(
            FieldSnapshot(
                step=step,
                time_s=time_s,
                nodes=nodes.copy(),
                elements=mesh.elements.copy(),
                point_data=point_data,
                cell_data=cell_data,
            )
        )

    def checkpoint_due(self) -> bool:
        """True when checkpoint_every wall-clock seconds have passed since the last one."""
        return time.perf_counter() - self.last_checkpoint >= self.checkpoint_every

    def checkpoint(self, state: dict) -> None:
        """Hand a state (solver arrays) plus the log's counters to the recorder."""
        full = dict(state)
        stats = asdict(self.stats)
        stats["wall_time_before"] = self.wall_time
        full.update({f"stats.{k}": v for k, v in stats.items()})
        full["warnings"] = "\n".join(self.warnings)
        self.recorder.checkpoint(full)
        self.last_checkpoint = time.perf_counter()

    def restore(self, state: dict) -> None:
        """Counters and warnings from a checkpoint."""
        for f in fields(Statistics):
            value = np.asarray(state[f"stats.{f.name}"]).item()
            setattr(self.stats, f.name, type(f.default)(value))
        text = str(np.asarray(state["warnings"]))
        self.warnings = [w for w in text.split("\n") if w]
        self.started = time.perf_counter()

    def statistics(self) -> dict:
        """Solver statistics for the summary."""
        stats = self.stats
        return {
            "wall_time_s": self.wall_time,
            "steps": stats.steps,
            "iterations": stats.iterations,
            "cutbacks": stats.cutbacks,
            "max_penetration": stats.max_penetration,
            "max_kinetic_to_internal": stats.max_kinetic_ratio,
        }
