"""Random 2D packings: gravity deposition of rigid discs into the die (pymunk), optional vibration.

Units: diameters and widths in mm, densities in g/cm^3, frequencies in Hz, times in s. Inside,
pymunk works in scaled units, length L = mean diameter and time sqrt(L / g), so gravity is 1,
speeds are in sqrt(g L) and a disc's mass is (its density / the mean density) x its area / L^2.

Stages of :func:`deposit`:

1. Insertion: discs are placed at random, without touching (clearance 0.02 L), in a column above
   the bottom punch, as wide as the die and tall enough for a solid fraction of 0.35 (random
   sequential addition, largest discs first; the column grows if a disc finds no room).
2. Fall: released from rest, no damping, until at least 1.5 free-fall times of the column have
   passed and every disc moves slower than 1e-2 sqrt(g L) (or 3 free-fall times have passed).
3. Vibration (optional, :class:`packings.vibrate.Vibration`): the die shakes, during the fall or
   after it, with at least 100 time steps per period.
4. Settling: the die is still; a viscous damping (each disc keeps ``settle_damping`` of its
   velocity per time unit sqrt(L/g)) drains the kinetic energy of rolling and rocking discs that
   frictionless rigid contacts would never stop. Settled means: max over discs of
   max(|v|, |omega| r) < 1e-4 sqrt(g L) at 5 consecutive checks, 10 time steps apart. Not settled
   within ``max_settle_steps`` raises :class:`SettlingError`.
5. Tidy: pymunk leaves contact overlaps near its collision slop (1e-4 L); discs are clamped inside
   the die and overlapping pairs pushed apart until no overlap exceeds 0.1% of the smaller radius
   (a tenth of :data:`packings.model.OVERLAP_TOLERANCE`). The die is x in [0, width], y in
   [0, top of the highest disc].

Contacts: pymunk's impulse solver (Coulomb friction, restitution as a velocity ratio) with
separate particle-particle, particle-side-wall and particle-punch friction. Time step
0.01 sqrt(L/g), ``iterations`` solver passes per step, single-threaded baseline solver:
deterministic, so the same inputs and seed give the same packing, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch

from packings.deposit_geometry import insert_column, tidy
from packings.lattice import DEFAULT_MATERIAL
from packings.model import Die, Packing
from packings.sizes import explicit
from packings.vibrate import STANDARD_GRAVITY_MM_S2, Vibration

# All lengths in units of the mean diameter L, times in sqrt(L/g), speeds in sqrt(g L).
TIME_STEP = 0.01
STEPS_PER_PERIOD = 100
COLLISION_SLOP = 1e-4
FALL_SPEED = 1e-2
SETTLED_SPEED = 1e-4
CHECK_INTERVAL = 10
CALM_CHECKS = 5
ASSUMED_DENSITY = 0.75  # for the default width: a packing about as tall as wide
SETTLED_CRITERION = (
    f"max over discs of max(|v|, |omega| r) < {SETTLED_SPEED:g} sqrt(g d_mean) at "
    f"{CALM_CHECKS} consecutive checks {CHECK_INTERVAL} steps apart"
)
_PARTICLE, _WALL, _PUNCH = 1, 2, 3
_SPIN_FIELDS = pymunk.batch.BodyFields.BODY_ID | pymunk.batch.BodyFields.ANGULAR_VELOCITY
_CONTACT_FIELDS = (
    pymunk.batch.ArbiterFields.BODY_A_ID
    | pymunk.batch.ArbiterFields.BODY_B_ID
    | pymunk.batch.ArbiterFields.TOTAL_IMPULSE
    | pymunk.batch.ArbiterFields.NORMAL
)
_FIELDS = (
    pymunk.batch.BodyFields.BODY_ID
    | pymunk.batch.BodyFields.VELOCITY
    | pymunk.batch.BodyFields.ANGULAR_VELOCITY
)


# The most time steps a vibration may take: 10^6 steps are 140 times the default shaking (1 s at
# 60 Hz of 2 mm discs: 7,000 steps) and take minutes for a few hundred discs; a duration beyond
# it is a slip (seconds for milliseconds, say), not a packing anyone waits for.
MAX_VIBRATION_STEPS = 1_000_000
# The most discs deposited: measured here 0.06 s per disc (300 discs 19 s, 1,000 discs 61 s,
# one shared core), so 2 x 10^4 discs take about 20 minutes and more grow past an hour (the
# insertion tests every new disc against all placed ones); far above what a run can mesh.
MAX_DEPOSIT_DISCS = 20_000
DEPOSIT_SECONDS_PER_DISC = 0.06
# The widest die, in mean diameters: pymunk's coordinates (floats in mean diameters) resolve a
# disc's motion to 1e-10 of its size there; a die 1e300 mm wide for 1 mm discs never settled
# (200,000 steps, then SettlingError).
MAX_WIDTH_DIAMETERS = 1e6


class SettlingError(RuntimeError):
    """The discs did not come to rest within the allowed number of steps."""


def default_width(diameters: np.ndarray) -> float:
    """Die width (mm) for a packing about as tall as wide at relative density 0.75."""
    d = explicit(diameters)
    return float(max(np.sqrt(np.pi / 4.0 * np.sum(d**2) / ASSUMED_DENSITY), 2.0 * d.max()))


def deposit(
    diameters: np.ndarray | list[float],
    *,
    width: float | None = None,
    materials: np.ndarray | list[str] | None = None,
    densities: dict[str, float] | None = None,
    seed: int = 0,
    friction: float = 0.5,
    wall_friction: float = 0.0,
    punch_friction: float | None = None,
    restitution: float = 0.3,
    rolling_friction: float = 0.0,
    vibration: Vibration | None = None,
    iterations: int = 20,
    settle_damping: float = 0.01,
    max_settle_steps: int = 200_000,
) -> Packing:
    """Gravity-deposit discs into the die and return the settled, validated packing.

    Parameters
    ----------
    diameters : array_like, shape (N,)
        Disc diameters, mm. Disc ``i`` of the packing has diameter ``diameters[i]``.
    width : float or None
        Die width, mm; None: :func:`default_width`.
    materials : array_like of str, shape (N,), or None
        Material label of each disc; None: all ``"powder"``.
    densities : dict or None
        Density of each material, g/cm^3 (disc mass = density x area); None: all equal.
        When given, the realised mass fractions go into ``meta["mass_fractions"]``.
    seed : int
        Seed of the insertion positions.
    friction, wall_friction, punch_friction : float
        Coulomb coefficients disc-disc, disc-side wall (and lid), disc-bottom punch
        (None: ``friction``).
    restitution : float
        Coefficient of restitution of every contact, in [0, 1].
    rolling_friction : float
        Coefficient of rolling resistance mu_r >= 0 (dimensionless) of every contact: a torque
        of at most mu_r r N opposes a disc's spin (the constant directional torque model; Zhou
        et al. 1999, Ai et al. 2011), standing in for the asperities and shape of real powder
        particles, which roll less than smooth discs. It sets the looseness of the deposit:
        rolling discs slide into the pockets below them, resisting ones stop in arches (65
        discs of 2 mm, seeds 1-16: mean rho0 0.7247 free, 0.6985 at mu_r 0.5;
        studies/cu_packings_2d/README.md); 0: free rolling.
    vibration : Vibration or None
        Shaking of the die (see :mod:`packings.vibrate`); None: plain deposition.
    iterations : int
        Passes of pymunk's contact solver per step.
    settle_damping : float
        Velocity fraction kept per time unit sqrt(L/g) while settling, in (0, 1].
    max_settle_steps : int
        Settling steps allowed before :class:`SettlingError`.

    Returns
    -------
    Packing
        Validated; ``meta`` holds the generator, every setting, the seed, the steps per stage and
        the settled speed.
    """
    d = explicit(diameters)
    n = d.size
    check_deposit_size(n)
    width = default_width(d) if width is None else float(width)
    if not np.isfinite(width) or width <= d.max():
        raise ValueError(f"die width {width} mm must exceed the largest diameter {d.max()} mm")
    if width > MAX_WIDTH_DIAMETERS * d.mean():
        raise ValueError(
            f"die width {width:g} mm is {width / d.mean():.3g} mean diameters; the limit is "
            f"{MAX_WIDTH_DIAMETERS:.0e} (the simulation's floats lose the discs' motion beyond "
            "it): give a narrower die (--width, mm)"
        )
    material = _materials(materials, n)
    rho = _densities(densities, material)
    mu_punch = friction if punch_friction is None else punch_friction
    coefficients = {
        "friction": friction,
        "wall_friction": wall_friction,
        "punch_friction": mu_punch,
    }
    for name, value in coefficients.items():
        if not np.isfinite(value) or value < 0.0:
            raise ValueError(f"{name} must be a non-negative finite number, got {value}")
    if not 0.0 <= restitution <= 1.0:
        raise ValueError(f"restitution must lie in [0, 1], got {restitution}")
    if not (np.isfinite(rolling_friction) and rolling_friction >= 0.0):
        raise ValueError(
            f"rolling_friction must be a non-negative finite number, got {rolling_friction}"
        )
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be an integer >= 1, got {iterations}")
    if not 0.0 < settle_damping <= 1.0:
        raise ValueError(f"settle_damping must lie in (0, 1], got {settle_damping}")
    if int(max_settle_steps) != max_settle_steps or max_settle_steps < CALM_CHECKS * CHECK_INTERVAL:
        raise ValueError(
            f"max_settle_steps must be an integer >= {CALM_CHECKS * CHECK_INTERVAL}, "
            f"got {max_settle_steps}"
        )
    if vibration is not None and not isinstance(vibration, Vibration):
        raise ValueError(f"vibration must be a Vibration or None, got {type(vibration).__name__}")

    length = float(d.mean())
    time_unit = float(np.sqrt(length / STANDARD_GRAVITY_MM_S2))
    if vibration is not None:
        check_vibration_steps(vibration, length)
    radii = 0.5 * d / length
    w = width / length
    start, column = insert_column(radii, w, np.random.default_rng(seed))
    sim = _Simulation(radii, rho / rho.mean() * np.pi * radii**2, start, w, column, iterations)
    sim.set_contacts(friction, wall_friction, mu_punch, restitution)
    sim.rolling_friction = float(rolling_friction)

    steps = {"fall": 0, "vibration": 0, "settle": 0}
    fall_time = float(np.sqrt(2.0 * column))
    if vibration is not None and vibration.during_fill:
        steps["vibration"] = sim.shake(vibration, length, time_unit)
    steps["fall"] = sim.fall(1.5 * fall_time, 3.0 * fall_time)
    if vibration is not None and not vibration.during_fill:
        steps["vibration"] = sim.shake(vibration, length, time_unit)
    steps["settle"], speed = sim.settle(settle_damping, max_settle_steps)

    centres, moved = tidy(sim.relative_positions(), radii, w)
    top = float((centres[:, 1] + radii).max())
    packing = Packing(
        die=Die(width=width, height=top * length),
        centres=centres * length,
        radii=radii * length,
        material=material,
    )
    packing.validate()
    meta = {
        "generator": "packings.deposit",
        "seed": int(seed),
        "n_particles": int(n),
        "settings": {
            "width_mm": width,
            **{k: float(v) for k, v in coefficients.items()},
            "restitution": float(restitution),
            "rolling_friction": float(rolling_friction),
            "iterations": int(iterations),
            "settle_damping": float(settle_damping),
            "time_step_s": TIME_STEP * time_unit,
            "collision_slop_mm": COLLISION_SLOP * length,
            "gravity_mm_s2": STANDARD_GRAVITY_MM_S2,
            "length_unit_mm": length,
        },
        "vibration": None if vibration is None else vibration.to_meta(),
        "steps": {**steps, "total": sum(steps.values())},
        "settled": {
            "criterion": SETTLED_CRITERION,
            "max_speed_over_sqrt_g_d": speed,
            "max_speed_mm_s": speed * length / time_unit,
        },
        "tidy_max_displacement_mm": moved * length,
        "relative_density": packing.relative_density(),
    }
    if densities is not None:
        meta["densities_g_cm3"] = {str(k): float(densities[k]) for k in sorted(set(material))}
        meta["mass_fractions"] = packing.mass_fractions(meta["densities_g_cm3"])
    packing.meta.update(meta)
    return packing


def check_deposit_size(n_discs: int) -> None:
    """Refuse (ValueError) a deposition of more than :data:`MAX_DEPOSIT_DISCS` discs, naming the
    time it would take (:data:`DEPOSIT_SECONDS_PER_DISC` per disc, at least)."""
    if n_discs > MAX_DEPOSIT_DISCS:
        hours = n_discs * DEPOSIT_SECONDS_PER_DISC / 3600.0
        minutes = MAX_DEPOSIT_DISCS * DEPOSIT_SECONDS_PER_DISC / 60.0
        raise ValueError(
            f"depositing {n_discs:.3g} discs would take {hours:.3g} hours or more (about "
            f"{DEPOSIT_SECONDS_PER_DISC:g} s per disc, growing with N); the limit is "
            f"{MAX_DEPOSIT_DISCS} discs (about {minutes:.0f} minutes): give fewer discs, or a "
            "lattice (mpfem pack tetragonal, hcp or honeycomb)"
        )


def vibration_steps(vibration: Vibration, length: float) -> tuple[int, float]:
    """Time steps of a shaking and their size: (steps, dt in units of sqrt(L/g)).

    ``length`` is the length unit L (the mean diameter, mm); dt is the deposition step
    :data:`TIME_STEP` or a hundredth of the shaking period, whichever is shorter, and the steps
    are duration / dt (rounded up).
    """
    time_unit = float(np.sqrt(length / STANDARD_GRAVITY_MM_S2))
    period = 1.0 / (vibration.frequency_hz * time_unit)
    dt = min(TIME_STEP, period / STEPS_PER_PERIOD)
    steps = np.ceil(vibration.duration_s / time_unit / dt)
    return (int(steps) if np.isfinite(steps) else -1), dt


def check_vibration_steps(vibration: Vibration, length: float) -> None:
    """Refuse (ValueError) a shaking of more than :data:`MAX_VIBRATION_STEPS` time steps,
    naming the estimate; ``length`` is the mean diameter, mm."""
    steps, dt = vibration_steps(vibration, length)
    time_unit = float(np.sqrt(length / STANDARD_GRAVITY_MM_S2))
    if steps < 0 or steps > MAX_VIBRATION_STEPS:
        estimate = f"{vibration.duration_s / time_unit / dt:.3g}"
        raise ValueError(
            f"a vibration of {vibration.duration_s:g} s at {vibration.frequency_hz:g} Hz needs "
            f"{estimate} pymunk time steps (duration / dt, dt = {dt * time_unit:.3g} s, the "
            f"shorter of {TIME_STEP:g} sqrt(d/g) and 1/{STEPS_PER_PERIOD} of the period); the "
            f"limit is {MAX_VIBRATION_STEPS:.0e} steps "
            f"({MAX_VIBRATION_STEPS * dt * time_unit:.3g} s of shaking here): shorten the duration"
        )


def _materials(materials: np.ndarray | list[str] | None, n: int) -> np.ndarray:
    if materials is None:
        return np.full(n, DEFAULT_MATERIAL)
    material = np.asarray(materials, dtype=str)
    if material.shape != (n,):
        raise ValueError(f"{material.size} material labels for {n} diameters")
    if np.any(material == ""):
        raise ValueError("material labels must be non-empty strings")
    return material


def _densities(densities: dict[str, float] | None, material: np.ndarray) -> np.ndarray:
    if densities is None:
        return np.ones(material.size)
    missing = sorted(set(material) - set(densities))
    if missing:
        raise ValueError(f"no density given for material(s) {', '.join(missing)}")
    rho = np.array([float(densities[m]) for m in material])
    if np.any(~np.isfinite(rho) | (rho <= 0.0)):
        raise ValueError(f"densities must be positive and finite, got {densities}")
    return rho


class _Simulation:
    """The pymunk space: discs plus one kinematic die body (walls, bottom punch, lid)."""

    def __init__(
        self,
        radii: np.ndarray,
        masses: np.ndarray,
        positions: np.ndarray,
        width: float,
        column: float,
        iterations: int,
    ) -> None:
        space = pymunk.Space(threaded=False)
        space.solver_mode = pymunk.SolverMode.BASELINE
        space.gravity = (0.0, -1.0)
        space.iterations = int(iterations)
        space.collision_slop = COLLISION_SLOP
        self.die = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        space.add(self.die)
        # Thick segments (radius t) whose inner surfaces are the die faces: nothing tunnels.
        t, lid = 2.0 * float(radii.max()), column + 4.0 * float(radii.max())
        faces = [
            ((-t, -t), (width + t, -t), _PUNCH),
            ((-t, -t), (-t, lid + t), _WALL),
            ((width + t, -t), (width + t, lid + t), _WALL),
            ((-t, lid + t), (width + t, lid + t), _WALL),
        ]
        for a, b, kind in faces:
            segment = pymunk.Segment(self.die, a, b, t)
            segment.collision_type = kind
            space.add(segment)
        self.bodies, self.circles = [], []
        for r, m, p in zip(radii, masses, positions, strict=True):
            body = pymunk.Body(float(m), pymunk.moment_for_circle(float(m), 0.0, float(r)))
            body.position = (float(p[0]), float(p[1]))
            circle = pymunk.Circle(body, float(r))
            circle.collision_type = _PARTICLE
            space.add(body, circle)
            self.bodies.append(body)
            self.circles.append(circle)
        self.space, self.radii, self.time_step = space, radii, TIME_STEP
        self.rolling_friction = 0.0
        self._native: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._buffer = pymunk.batch.Buffer()
        self._ids = np.array([b.id for b in self.bodies], dtype=np.uintp)

    def set_contacts(self, friction: float, wall: float, punch: float, restitution: float) -> None:
        """Disc-disc values via the shapes (pymunk multiplies them), die contacts via callbacks."""
        for circle in self.circles:
            circle.friction = float(np.sqrt(friction))
            circle.elasticity = float(np.sqrt(restitution))

        def override(coefficient: float):
            def pre_solve(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
                arbiter.friction = coefficient
                arbiter.elasticity = restitution

            return pre_solve

        self.space.on_collision(_PARTICLE, _WALL, pre_solve=override(float(wall)))
        self.space.on_collision(_PARTICLE, _PUNCH, pre_solve=override(float(punch)))

    def max_speed(self) -> float:
        """max over discs of max(|v|, |omega| r), sqrt(g L)."""
        self._buffer.clear()
        pymunk.batch.get_space_bodies(self.space, _FIELDS, self._buffer)
        ids = np.frombuffer(self._buffer.int_buf(), dtype=np.uintp)
        values = np.frombuffer(self._buffer.float_buf(), dtype=float).reshape(-1, 3)
        order = np.argsort(ids)
        v = values[order[np.searchsorted(ids, self._ids, sorter=order)]]
        return float(max(np.hypot(v[:, 0], v[:, 1]).max(), (np.abs(v[:, 2]) * self.radii).max()))

    def run(self, n_steps: int, dt: float) -> None:
        """Advance ``n_steps`` steps of size ``dt``."""
        for _ in range(n_steps):
            self.step(dt)

    def step(self, dt: float) -> None:
        """One pymunk step, then the rolling resistance of the step's contacts."""
        self.space.step(dt)
        if self.rolling_friction > 0.0:
            self._resist_rolling()

    def _resist_rolling(self) -> None:
        """Take from each disc's spin at most the angular impulse mu_r r sum(J_n) of its
        contacts' normal impulses J_n of the last step, never reversing it: a rolling
        resistance that dissipates only (the impulse form of a torque mu_r r N)."""
        self._buffer.clear()
        pymunk.batch.get_space_arbiters(self.space, _CONTACT_FIELDS, self._buffer)
        # copies: the next read reuses the buffer's storage
        pair = np.frombuffer(self._buffer.int_buf(), dtype=np.uintp).reshape(-1, 2).copy()
        values = np.frombuffer(self._buffer.float_buf(), dtype=float).reshape(-1, 4).copy()
        if not len(pair):
            return
        impulse = np.abs(values[:, 0] * values[:, 2] + values[:, 1] * values[:, 3])
        self._buffer.clear()
        pymunk.batch.get_space_bodies(self.space, _SPIN_FIELDS, self._buffer)
        native = np.frombuffer(self._buffer.int_buf(), dtype=np.uintp)
        spin = np.frombuffer(self._buffer.float_buf(), dtype=float).copy()
        order = np.argsort(native)
        normal = np.zeros(native.size)
        for side in (0, 1):  # bodies not in native (the die's side of a contact) are skipped
            slot = np.minimum(np.searchsorted(native, pair[:, side], sorter=order), native.size - 1)
            known = native[order[slot]] == pair[:, side]
            np.add.at(normal, order[slot[known]], impulse[known])
        radius, moment = self._native_radii_moments(native)
        brake = self.rolling_friction * radius * normal / moment
        spin = np.sign(spin) * np.maximum(np.abs(spin) - brake, 0.0)
        setter = pymunk.batch.Buffer()  # holds spin's storage: not the reading buffer's
        setter.set_float_buf(spin)
        pymunk.batch.set_space_bodies(self.space, pymunk.batch.BodyFields.ANGULAR_VELOCITY, setter)

    def _native_radii_moments(self, native: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Radius and moment of inertia of the bodies in pymunk's native order (the die: 0 and
        infinity, so that nothing brakes it)."""
        if self._native is None or not np.array_equal(self._native[0], native):
            index = {int(i): k for k, i in enumerate(self._ids)}
            radius, moment = np.zeros(native.size), np.full(native.size, np.inf)
            for slot, body_id in enumerate(native):
                k = index.get(int(body_id))
                if k is not None:
                    radius[slot], moment[slot] = self.radii[k], self.bodies[k].moment
            self._native = (native.copy(), radius, moment)
        return self._native[1], self._native[2]

    def fall(self, min_time: float, max_time: float) -> int:
        """Step until ``min_time`` has passed and discs are slow, or ``max_time``; return steps."""
        steps = 0
        while steps * self.time_step < max_time:
            self.run(CHECK_INTERVAL, self.time_step)
            steps += CHECK_INTERVAL
            if steps * self.time_step >= min_time and self.max_speed() < FALL_SPEED:
                break
        return steps

    def shake(self, vibration: Vibration, length: float, time_unit: float) -> int:
        """Move the die along ``vibration`` (mm, s) for its duration; return steps."""
        n_steps, dt = vibration_steps(vibration, length)
        u = vibration.displacement(np.arange(n_steps + 1) * dt * time_unit) / length
        velocity = np.diff(u, axis=0) / dt
        for vx, vy in velocity:
            self.die.velocity = (float(vx), float(vy))
            self.step(dt)
        self.die.velocity = (0.0, 0.0)
        return n_steps

    def settle(self, damping: float, max_steps: int) -> tuple[int, float]:
        """Damped steps until settled (module docstring); return steps and final max speed."""
        self.space.damping = float(damping)
        steps, calm, speed = 0, 0, float("inf")
        while calm < CALM_CHECKS:
            if steps >= max_steps:
                raise SettlingError(
                    f"discs still move at {speed:.3g} sqrt(g d) after {steps} settling steps "
                    f"(settled: {SETTLED_CRITERION}); raise max_settle_steps or settle_damping"
                )
            self.run(CHECK_INTERVAL, self.time_step)
            steps += CHECK_INTERVAL
            speed = self.max_speed()
            calm = calm + 1 if speed < SETTLED_SPEED else 0
        return steps, speed

    def relative_positions(self) -> np.ndarray:
        """Disc centres relative to the die body, L, shape (N, 2)."""
        origin = np.array(self.die.position)
        return np.array([tuple(b.position) for b in self.bodies]) - origin
