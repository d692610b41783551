"""The loading program: top punch motion in time, stop criteria, hold and release.

Stages, in order: ``load`` (the punch moves down at the punch speed, or follows the
displacement-time curve, until the target density, pressure or displacement is reached),
``hold`` (punch held at its final position for ``hold_time`` s: a constant-position hold, not a
constant-pressure one), ``release`` (the punch retracts at the loading speed until its force is
zero, i.e. no node touches it, and, in the explicit solver, until the bottom punch carries less
than 1% of the peak load too, so that a punch outrunning the compact's springback does not end
the stage early; the compact stays in the die with its residual stresses).

Relative density is the box measure rho = A_s / (W h), so a target density is a target punch
height h = A_s / (W rho): targets of density and displacement are met exactly by the last
increment; a target pressure is met by the first increment that reaches it. No target may take
the punch beyond full density (rho = 1): plastic flow keeps the solid's volume, so beyond it the
particles make room by passing through one another (their polygon edges cross, which
node-to-segment contact does not see) and the run would go on without complaint.

The loading driver (:mod:`mpfem.compaction.driver`) runs these stages for every solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.scene import Scene, SceneError

LOAD, HOLD, RELEASE, DONE = "load", "hold", "release", "done"
STAGES = (LOAD, HOLD, RELEASE, DONE)


@dataclass(frozen=True)
class LoadingProgram:
    """Punch motion of one run.

    Attributes
    ----------
    initial_height : cavity height h0 at t = 0, mm.
    speed : punch speed of loading and release, mm/s (mean speed of the curve if any).
    curve_times, curve_displacements : the displacement-time curve (s, mm), or empty.
    target_displacement : punch travel at which loading stops, mm (from the density or
        displacement target; inf for a pressure target).
    target_pressure : punch pressure at which loading stops, MPa (inf if none).
    hold_time : s at the final punch position.
    unload : release the punch after the hold.
    """

    initial_height: float
    speed: float
    curve_times: np.ndarray
    curve_displacements: np.ndarray
    target_displacement: float
    target_pressure: float
    hold_time: float
    unload: bool

    @classmethod
    def from_scene(
        cls, scene: Scene, initial_height: float, solid_area: float, width: float, speed: float
    ) -> LoadingProgram:
        """The program of a scene for a cavity h0 x W holding solid area A_s (mm, mm^2)."""
        loading = scene.loading
        target_displacement = np.inf
        if loading.target_density is not None:
            height = solid_area / (width * loading.target_density)
            target_displacement = initial_height - height
            if target_displacement <= 0.0:
                raise SceneError(
                    f"[loading] target_density {loading.target_density} is below the initial "
                    f"relative density {solid_area / (width * initial_height):.4f}"
                )
        full_density = initial_height - solid_area / width  # travel until A_s fills the die
        if loading.punch_displacement is not None:
            target_displacement = loading.punch_displacement
        if not np.isfinite(target_displacement):
            # a pressure target alone: travel at most to full density
            target_displacement = full_density
        if target_displacement > full_density:
            raise SceneError(
                f"[loading] the punch would travel {target_displacement:g} mm, beyond full "
                f"density (rho = 1: the solid fills the cavity) at {full_density:.6g} mm, where "
                "the particles could only overlap; give a smaller punch_displacement"
            )
        curve = np.array(loading.displacement_curve, dtype=float).reshape(-1, 2)
        return cls(
            initial_height=initial_height,
            speed=speed,
            curve_times=curve[:, 0],
            curve_displacements=curve[:, 1],
            target_displacement=float(target_displacement),
            target_pressure=(
                np.inf if loading.target_pressure is None else float(loading.target_pressure)
            ),
            hold_time=loading.hold_time,
            unload=loading.unload,
        )

    def load_displacement(self, time: float) -> float:
        """Punch travel (mm, downwards) at loading time ``time`` (s)."""
        if self.curve_times.size:
            return float(np.interp(time, self.curve_times, self.curve_displacements))
        return self.speed * time

    def load_end_time(self) -> float:
        """Loading time (s) at which the punch reaches the target travel or the curve's end."""
        if not self.curve_times.size:
            return self.target_displacement / self.speed
        reached = np.flatnonzero(self.curve_displacements >= self.target_displacement)
        if reached.size == 0:
            return float(self.curve_times[-1])
        k = reached[0]
        if k == 0:
            return 0.0
        t0, t1 = self.curve_times[k - 1], self.curve_times[k]
        d0, d1 = self.curve_displacements[k - 1], self.curve_displacements[k]
        return float(t0 + (self.target_displacement - d0) / (d1 - d0) * (t1 - t0))

    def punch_displacement(self, stage: str, time: float, stage_start: float, peak: float) -> float:
        """Punch travel (mm) in ``stage`` at time ``time`` (s).

        ``stage_start`` is the time the stage began and ``peak`` the travel at the end of loading.
        """
        if stage == LOAD:
            return self.load_displacement(time)
        if stage == HOLD:
            return peak
        return peak - self.speed * (time - stage_start)

    def next_stage(self, stage: str) -> str:
        """The stage after ``stage`` (skipping a zero hold and a disabled release)."""
        if stage == LOAD and self.hold_time > 0.0:
            return HOLD
        if stage in (LOAD, HOLD) and self.unload:
            return RELEASE
        return DONE
