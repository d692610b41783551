"""The state a compaction solver carries from step to step, and its flat checkpoint form.

Everything needed to continue a run exactly: coordinates (and velocities), material state,
contact history, the forces at the last step (for the trapezoidal energy sums), the loading
program's position, the step control and the energy ledger. Checkpoints are flat dicts of
arrays and numbers (stored as NPZ without pickle by the file recorder).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields, replace

import numpy as np

from mpfem.compaction.loading import LOAD
from mpfem.compaction.measures import EnergyLedger
from mpfem.contact import DIE_PLANE_NAMES, ContactState

# the contact history's arrays in a checkpoint ("contacts.<name>"); the planes' columns are the
# die planes in DIE_PLANE_NAMES order
CONTACT_ARRAYS = ("body_multiplier", "body_traction", "plane_multiplier", "plane_traction")
# checkpoints written before the die planes shared one state: walls [left, right] and punches
# [bottom, top] in arrays of their own
LEGACY_PLANE_ARRAYS = {
    "plane_multiplier": ("wall_multiplier", "punch_multiplier"),
    "plane_traction": ("wall_traction", "punch_traction"),
}


@dataclass
class SolverState:
    """Step-to-step state of either solver.

    Attributes
    ----------
    nodes : (n, d) coordinates, mm (d = 2, or 3 for a Hex8 model).
    velocity : (n, d) mm/s (explicit; zeros for implicit).
    previous_increment : (n, d) x_n - x_{n-1} of the last step, mm (implicit predictor).
    elastic_left_cauchy_green, plastic_strain, stress : material state and Cauchy stress
        (per Gauss point (m, g, ...): Q4 F-bar g = 4, 4 stress components; Hex8 g = 8, 6
        components; per element (m, ...) for the one-point Q4).
    hourglass_force, hourglass_work : (m, 2), (m,) explicit hourglass state (zeros implicit).
    internal_force, contact_force : (n, d) at the last step, N/mm (3D: N).
    viscous_force : (n, d) nodal force of the numerical damping at the last step: the explicit
        bulk viscosity, or the implicit stabilisation S u (N/mm; 3D: N).
    top_force : force on the top punch along the punch axis at the last step, N/mm (3D: N).
    contacts : contact history (particle pairs and the model's planes, its ``plane_names``
        order: DIE_PLANE_NAMES for the 2D die).
    time, stage_start, travel, peak_travel : s, s, mm, mm.
    stage : "load", "hold", "release" or "done".
    step : steps done; time_step : current step / increment duration, s;
    previous_time_step : duration of the last step, s; easy : consecutive easy increments.
    energy : the energy ledger.
    """

    nodes: np.ndarray
    velocity: np.ndarray
    previous_increment: np.ndarray
    elastic_left_cauchy_green: np.ndarray
    plastic_strain: np.ndarray
    stress: np.ndarray
    hourglass_force: np.ndarray
    hourglass_work: np.ndarray
    internal_force: np.ndarray
    contact_force: np.ndarray
    viscous_force: np.ndarray
    top_force: float
    contacts: ContactState
    time: float
    stage_start: float
    travel: float
    peak_travel: float
    stage: str
    step: int
    time_step: float
    previous_time_step: float
    energy: EnergyLedger

    @classmethod
    def at_rest(
        cls,
        nodes: np.ndarray,
        n_segments: int,
        material: tuple[np.ndarray, np.ndarray],
        stress: np.ndarray,
        time_step: float,
        n_planes: int = len(DIE_PLANE_NAMES),
    ) -> SolverState:
        """Virgin state at t = 0: undeformed ``nodes`` (n, d) mm at rest, the given virgin
        material state (be, ebar) and stress layout, no hourglass or contact history for
        ``n_segments`` slaves and ``n_planes`` planes, zero forces and energies, loading stage,
        first step duration ``time_step`` s."""
        zeros = np.zeros_like(nodes)
        m = len(stress)
        return cls(
            nodes=nodes.copy(),
            velocity=zeros.copy(),
            previous_increment=zeros.copy(),
            elastic_left_cauchy_green=material[0],
            plastic_strain=material[1],
            stress=stress,
            hourglass_force=np.zeros((m, 2)),
            hourglass_work=np.zeros(m),
            internal_force=zeros.copy(),
            contact_force=zeros.copy(),
            viscous_force=zeros.copy(),
            top_force=0.0,
            contacts=ContactState.initial(n_segments, n_planes),
            time=0.0,
            stage_start=0.0,
            travel=0.0,
            peak_travel=0.0,
            stage=LOAD,
            step=0,
            time_step=time_step,
            previous_time_step=0.0,
            energy=EnergyLedger(),
        )

    def shallow_copy(self) -> SolverState:
        """A copy sharing the arrays, with its own energy ledger: the state before a step, kept
        for a checkpoint should the step fail (the solvers replace the arrays of a state, they
        never write into them)."""
        twin = copy.copy(self)
        twin.energy = replace(self.energy)
        return twin

    def to_checkpoint(self) -> dict:
        """Flat dict of arrays and numbers."""
        out: dict = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "contacts":
                for key in CONTACT_ARRAYS:
                    out[f"contacts.{key}"] = getattr(value, key)
            elif f.name == "energy":
                out.update({f"energy.{k}": v for k, v in value.to_dict().items()})
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_checkpoint(cls, state: dict) -> SolverState:
        """Rebuild from :meth:`to_checkpoint` output (as stored, arrays or 0-d arrays); also
        reads checkpoints with the walls' and punches' contact history in arrays of their own."""

        def array(key):
            return np.array(state[key], dtype=float)

        def number(key):
            return float(np.asarray(state[key]))

        def contact_array(key):
            if f"contacts.{key}" in state or key not in LEGACY_PLANE_ARRAYS:
                return array(f"contacts.{key}")
            walls, punches = LEGACY_PLANE_ARRAYS[key]
            return np.concatenate(
                [array(f"contacts.{walls}"), array(f"contacts.{punches}")], axis=1
            )

        contacts = ContactState(*(contact_array(key) for key in CONTACT_ARRAYS))
        energy = EnergyLedger(**{f.name: number(f"energy.{f.name}") for f in fields(EnergyLedger)})
        scalars = {"top_force", "time", "stage_start", "travel", "peak_travel", "time_step"}
        scalars.add("previous_time_step")
        kwargs: dict = {"contacts": contacts, "energy": energy}
        for f in fields(cls):
            if f.name in kwargs:
                continue
            if f.name == "stage":
                kwargs[f.name] = str(np.asarray(state[f.name]))
            elif f.name == "step":
                kwargs[f.name] = int(np.asarray(state[f.name]))
            elif f.name in scalars:
                kwargs[f.name] = number(f.name)
            else:
                kwargs[f.name] = array(f.name)
        return cls(**kwargs)
