"""Die vibration for gravity deposition: sinusoidal shaking of the die walls and bottom punch.

The die (side walls, bottom punch and a lid above the particle column) moves as one rigid body
along a sinusoid of frequency f and amplitude A:

    u(t) = a(t) A sin(2 pi f t) e,        a(t) = 1 for t <= (1 - r) T, then linear down to 0 at T,

with e the direction (vertical, horizontal, or both axes a quarter period apart: circular), T the
duration and r the ramp-down fraction. The ramp lowers the shaking slowly at the end, so that the
bed settles from a gently shaken state rather than being frozen at full agitation; without it the
final density scatters far more from seed to seed. What the shaking does is set by the peak
acceleration A (2 pi f)^2 against gravity g: A = 0.5 mm at 60 Hz is 7.25 g, which fluidises a bed
of mm-size discs; below 1 g the bed never leaves the punch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

STANDARD_GRAVITY_MM_S2 = 9806.65
DIRECTIONS = ("vertical", "horizontal", "circular")


@dataclass(frozen=True)
class Vibration:
    """Sinusoidal shaking of the die.

    Parameters
    ----------
    frequency_hz : float
        Shaking frequency f, Hz.
    amplitude_mm : float
        Displacement amplitude A, mm.
    duration_s : float
        Shaking time T, s (physical time; it is simulated with at least 100 steps per period).
    direction : {"vertical", "horizontal", "circular"}
        Axis of the motion; "circular" moves x as A (1 - cos) and y as A sin, a circle through
        the rest position (so the die does not jump at the start).
    during_fill : bool
        True: shaking starts when the particles are released (they fall into a shaking die).
        False: the particles first land, then the die is shaken.
    ramp_down_fraction : float
        Fraction r of the duration over which the amplitude falls linearly to zero, in [0, 1].
    """

    frequency_hz: float
    amplitude_mm: float
    duration_s: float
    direction: str = "vertical"
    during_fill: bool = False
    ramp_down_fraction: float = 0.3

    def __post_init__(self) -> None:
        for name in ("frequency_hz", "amplitude_mm", "duration_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"vibration {name} must be positive and finite, got {value!r}")
        if self.direction not in DIRECTIONS:
            raise ValueError(
                f"vibration direction must be one of {', '.join(DIRECTIONS)}, "
                f"got {self.direction!r}"
            )
        if not 0.0 <= self.ramp_down_fraction <= 1.0:
            raise ValueError(
                f"ramp_down_fraction must lie in [0, 1], got {self.ramp_down_fraction}"
            )

    @property
    def peak_acceleration_g(self) -> float:
        """Peak die acceleration A (2 pi f)^2 in units of standard gravity."""
        omega = 2.0 * np.pi * self.frequency_hz
        return self.amplitude_mm * omega**2 / STANDARD_GRAVITY_MM_S2

    def envelope(self, time_s: np.ndarray | float) -> np.ndarray:
        """Amplitude factor a(t) in [0, 1] (0 before t = 0 and after the duration)."""
        t = np.asarray(time_s, dtype=float)
        if self.ramp_down_fraction == 0.0:
            return np.where((t >= 0.0) & (t <= self.duration_s), 1.0, 0.0)
        ramp = self.ramp_down_fraction * self.duration_s
        return np.clip((self.duration_s - t) / ramp, 0.0, 1.0) * (t >= 0.0)

    def displacement(self, time_s: np.ndarray | float) -> np.ndarray:
        """Die displacement u(t), mm, shape (..., 2) (x, y)."""
        t = np.asarray(time_s, dtype=float)
        phase = 2.0 * np.pi * self.frequency_hz * t
        amp = self.amplitude_mm * self.envelope(t)
        zero = np.zeros_like(phase)
        if self.direction == "vertical":
            xy = (zero, np.sin(phase))
        elif self.direction == "horizontal":
            xy = (np.sin(phase), zero)
        else:
            xy = (1.0 - np.cos(phase), np.sin(phase))
        return np.stack([amp * xy[0], amp * xy[1]], axis=-1)

    def to_meta(self) -> dict[str, object]:
        """JSON-ready settings plus the peak acceleration in g."""
        return {**asdict(self), "peak_acceleration_g": self.peak_acceleration_g}
