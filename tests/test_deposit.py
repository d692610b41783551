"""Gravity deposition and vibration (pymunk): validity, determinism, densification, refusals."""

import numpy as np
import pytest

from packings import deposit as deposition
from packings import io
from packings.deposit import SETTLED_SPEED, SettlingError, deposit
from packings.deposit_geometry import TIDY_OVERLAP
from packings.model import CONTACT_TOLERANCE
from packings.sizes import gaussian, monodisperse
from packings.vibrate import STANDARD_GRAVITY_MM_S2, Vibration

CLI_VIBRATION = Vibration(frequency_hz=60.0, amplitude_mm=0.5, duration_s=1.0)


def _assert_sound(packing, width=None):
    """Valid, overlaps below the tidy target, die fitted to the bottom and top discs."""
    packing.validate()
    pairs, gaps = packing.pair_gaps()
    rmin = np.minimum(packing.radii[pairs[:, 0]], packing.radii[pairs[:, 1]])
    assert np.all(-gaps <= TIDY_OVERLAP * rmin * (1 + 1e-9))
    assert np.all(packing.wall_gaps()[:, :3] >= -1e-12)
    bottom = packing.centres[:, 1] - packing.radii
    assert bottom.min() <= CONTACT_TOLERANCE * packing.radii.min()
    top = packing.centres[:, 1] + packing.radii
    assert top.max() == pytest.approx(packing.die.height, rel=1e-12)
    if width is not None:
        assert packing.die.width == width
    assert packing.meta["settled"]["max_speed_over_sqrt_g_d"] < SETTLED_SPEED


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_packings_are_valid(seed):
    """Monodisperse (40 discs) and Gaussian (60 Ti-6Al-4V discs, 1.4 mm die) depositions pass
    Packing.validate, overlap no pair by more than the tidy target 0.1% of the smaller radius
    (a tenth of the 1% tolerance), cross no wall or punch (1e-12 mm round-off), rest on the
    bottom punch (contact tolerance), have the die top at the highest disc, and are settled."""
    _assert_sound(deposit(monodisperse(40, 1.0), seed=seed))
    d, _ = gaussian(60, 0.102, 0.152, 0.226, np.random.default_rng(seed))
    _assert_sound(deposit(d, width=1.4, seed=seed, friction=0.2), width=1.4)


@pytest.mark.parametrize(
    "vibration",
    [
        Vibration(60.0, 0.5, 0.3, "vertical", during_fill=True),
        Vibration(60.0, 0.5, 0.3, "horizontal"),
        Vibration(40.0, 0.3, 0.3, "circular", ramp_down_fraction=0.0),
    ],
)
def test_vibrated_packings_are_valid(vibration):
    """Shaken packings (each direction, during or after the fill, with and without the ramp,
    two seeds, 30 discs of 2 mm) meet the same checks as plain depositions."""
    for seed in (1, 2):
        _assert_sound(deposit(monodisperse(30, 2.0), seed=seed, vibration=vibration))


def test_same_seed_same_bytes():
    """pymunk's single-threaded solver is deterministic: equal inputs and seed give
    byte-identical JSON (plain and vibrated); another seed gives another packing."""
    d = monodisperse(30, 1.0)
    assert io.dumps(deposit(d, seed=4)) == io.dumps(deposit(d, seed=4))
    assert io.dumps(deposit(d, seed=4)) != io.dumps(deposit(d, seed=5))
    v = Vibration(60.0, 0.25, 0.2)
    assert io.dumps(deposit(d, seed=4, vibration=v)) == io.dumps(deposit(d, seed=4, vibration=v))


def test_vibration_densifies_over_seeds():
    """The CLI case (65 discs, d = 2 mm, 60 Hz, 0.5 mm, 1 s, default contacts): over seeds 1-5
    the paired density gain of the vibrated over the natural packing is positive by more than
    two standard errors of its mean (a one-sided test at ~5% for 4 degrees of freedom), as
    feal-3d reports vibrated packings denser."""
    d = monodisperse(65, 2.0)
    gain = np.array(
        [
            deposit(d, seed=s, vibration=CLI_VIBRATION).relative_density()
            - deposit(d, seed=s).relative_density()
            for s in range(1, 6)
        ]
    )
    standard_error = gain.std(ddof=1) / np.sqrt(gain.size)
    assert gain.mean() > 2.0 * standard_error, gain


def test_ti64_density_near_the_paper():
    """174 Gaussian Ti-6Al-4V discs in a 2.0 mm die: the mean relative density over seeds 1-3
    lies within 0.04 of the ~0.78 of ti64-hvc-2d3d. The paper's packing came from PFC 2D with
    contact parameters it does not report, so only agreement to a few hundredths is expected;
    0.04 is about 2.5 standard deviations of the seed-to-seed scatter seen here (~0.015)."""
    rho = []
    for seed in (1, 2, 3):
        d, _ = gaussian(174, 0.102, 0.152, 0.226, np.random.default_rng(seed))
        rho.append(deposit(d, width=2.0, seed=seed).relative_density())
    assert abs(np.mean(rho) - 0.78) < 0.04, rho


@pytest.mark.parametrize("rolling_friction", [0.0, 0.05, 0.2])
def test_rolling_resistance_decelerates_a_rolling_disc_by_two_thirds_mu_r_g(rolling_friction):
    """A disc rolling without slipping on the bottom punch under a resisting torque mu_r r N
    (N = m g) decelerates at a = mu_r g / (1 + I / (m r^2)) = (2/3) mu_r g (energy balance of a
    uniform disc, I = m r^2 / 2), in the deposition's units (g = 1, L = mean diameter). The
    impulse solver resolves steady rolling exactly, so the fitted deceleration matches to
    1e-9 g; free rolling (mu_r = 0) keeps its speed."""
    radius = np.array([0.5])
    sim = deposition._Simulation(radius, np.pi * radius**2, np.array([[2.0, 0.5]]), 20.0, 2.0, 20)
    sim.set_contacts(0.5, 0.0, 0.5, 0.0)
    sim.rolling_friction = rolling_friction
    sim.run(200, deposition.TIME_STEP)  # at rest on the punch
    disc = sim.bodies[0]
    disc.velocity, disc.angular_velocity = (1.0, 0.0), -1.0 / radius[0]  # rolling at speed 1
    speed = []
    for _ in range(100):
        sim.step(deposition.TIME_STEP)
        speed.append(disc.velocity.x)
    time = deposition.TIME_STEP * np.arange(1, 101)
    deceleration = -np.polyfit(time[10:], speed[10:], 1)[0]
    assert deceleration == pytest.approx(2.0 / 3.0 * rolling_friction, abs=1e-9)
    assert disc.angular_velocity * radius[0] == pytest.approx(-disc.velocity.x, rel=1e-2)


def test_rolling_resistance_loosens_the_deposit_over_seeds():
    """65 discs of 2 mm (the cu-packings-2d random packing's recipe), seeds 1-8: rolling
    resistance mu_r = 0.1 lowers the mean relative density below free rolling's by more than
    three standard errors of the paired difference (a one-sided test far beyond 1% for 7
    degrees of freedom): discs that cannot roll stop in arches instead of sliding into the
    pockets below them."""
    d = monodisperse(65, 2.0)
    loss = np.array(
        [
            deposit(d, seed=s).relative_density()
            - deposit(d, seed=s, rolling_friction=0.1).relative_density()
            for s in range(1, 9)
        ]
    )
    assert loss.mean() > 3.0 * loss.std(ddof=1) / np.sqrt(loss.size), loss


def test_vibration_kinematics():
    """The die displacement starts and ends at rest position (ramp to 0), and its peak second
    finite difference (h = period / 2000, error O(h^2) ~ 1e-6 relative) equals the analytic
    acceleration A (2 pi f)^2 = 7.246 g for 0.5 mm at 60 Hz within 1e-3."""
    v = CLI_VIBRATION
    assert np.allclose(v.displacement(np.array([0.0, v.duration_s])), 0.0, atol=1e-12)
    h = 1.0 / v.frequency_hz / 2000
    t = np.arange(0.0, 2.0 / v.frequency_hz, h)
    y = v.displacement(t)[:, 1]
    acceleration = np.abs(np.diff(y, 2)).max() / h**2 / STANDARD_GRAVITY_MM_S2
    assert acceleration == pytest.approx(v.peak_acceleration_g, rel=1e-3)
    assert v.peak_acceleration_g == pytest.approx(7.246, abs=1e-3)


def test_meta_records_settings_and_steps():
    """meta names the generator, the seed, every contact setting and the steps per stage, and
    is JSON-ready (io.dumps would raise otherwise)."""
    p = deposit(monodisperse(20, 1.0), seed=3, friction=0.3, vibration=Vibration(50, 0.2, 0.1))
    meta = p.meta
    assert meta["generator"] == "packings.deposit" and meta["seed"] == 3
    assert meta["settings"]["friction"] == 0.3 and meta["settings"]["punch_friction"] == 0.3
    steps = meta["steps"]
    assert steps["total"] == steps["fall"] + steps["vibration"] + steps["settle"]
    assert steps["vibration"] >= 100 * 50 * 0.1
    io.dumps(p)


def test_unsettled_run_raises():
    """A settling cap of 50 steps cannot be met (the fall stage ends above 1e-4 sqrt(g d))."""
    with pytest.raises(SettlingError, match="settling steps"):
        deposit(monodisperse(20, 1.0), seed=1, max_settle_steps=50, settle_damping=1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"width": 0.9}, "must exceed the largest diameter"),
        ({"friction": -0.1}, "friction must be a non-negative"),
        ({"wall_friction": np.nan}, "wall_friction must be a non-negative"),
        ({"restitution": 1.5}, r"restitution must lie in \[0, 1\]"),
        ({"rolling_friction": -0.1}, "rolling_friction must be a non-negative"),
        ({"rolling_friction": np.inf}, "rolling_friction must be a non-negative"),
        ({"iterations": 0}, "iterations must be an integer"),
        ({"settle_damping": 0.0}, "settle_damping must lie"),
        ({"max_settle_steps": 10}, "max_settle_steps must be"),
        ({"materials": ["a"] * 3}, "3 material labels for 4 diameters"),
        ({"materials": ["a", "b", "a", "b"], "densities": {"a": 1.0}}, "no density given"),
        ({"vibration": "shake"}, "vibration must be a Vibration"),
    ],
)
def test_bad_deposit_input_is_refused(kwargs, message):
    """Each invalid setting raises ValueError naming it, before any simulation."""
    with pytest.raises(ValueError, match=message):
        deposit(monodisperse(4, 1.0), **kwargs)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0, 0.5, 1.0), "frequency_hz must be positive"),
        ((60.0, -0.5, 1.0), "amplitude_mm must be positive"),
        ((60.0, 0.5, np.inf), "duration_s must be positive"),
        ((60.0, 0.5, 1.0, "sideways"), "direction must be one of"),
        ((60.0, 0.5, 1.0, "vertical", False, 1.5), r"ramp_down_fraction must lie in \[0, 1\]"),
    ],
)
def test_bad_vibration_is_refused(args, message):
    """Each invalid vibration setting raises ValueError naming it."""
    with pytest.raises(ValueError, match=message):
        Vibration(*args)
