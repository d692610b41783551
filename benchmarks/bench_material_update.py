"""Throughput of the material kernel ``update_points`` on 1e6 points, one core, tangent off / on.

Laws (the papers' parameters, as listed in studies/cu_release_2d/README.md and
studies/ti64_hvc_2d/README.md): Cu power law of paper cu-release-2d (E 128 GPa, nu 0.33,
C 575.3 MPa, n 0.237, D = 0), the same with an illustrative rate term D = 20 MPa s^k, k = 0.2
(not a paper's value; it exercises the rate-dependent return), and the Johnson-Cook Ti-6Al-4V
of paper ti64-hvc-2d3d.

Point sets (ebar_n uniform in [0, 0.5], one point in ten virgin with ebar_n = 0; random
principal directions, deviatoric directions and pressures |p| <= sigma_y / 3):

- ``elastic``: q_n <= 0.8 of the yield stress, random increments of 1e-4 strain: all elastic;
- ``plastic``: on the yield surface of the previous step (strain rate 0.2 to 1 times the present
  one), increments of 1e-4 strain pushing outward, dt = 1e-7 s (strain rate ~1e3 /s, an explicit
  high-velocity-compaction step): all plastic;
- ``mixed``: half of each, interleaved at random (branches the loop cannot predict);
- ``large``: on the rate-independent yield surface, 1e-2 strain increments, dt = 1e-3 s (an
  implicit step).

Prints, per law, set and tangent flag, the fraction of points that yielded, the best of five
wall times for the 1e6 points and the cost per point. Run:
``NUMBA_NUM_THREADS=1 python benchmarks/bench_material_update.py``.
"""

import time
from dataclasses import replace

import numpy as np

from mpfem.material import update_points
from mpfem.scene import paper_material

N_POINTS = 1_000_000
REPEATS = 5
CU = paper_material("cu-release-2d", "Cu").law  # mpfem/data/materials.toml
LAWS = {
    "Cu power law": CU,
    "Cu power law + D": replace(CU, rate_coefficient=20.0, rate_exponent=0.2),
    "Ti64 Johnson-Cook": paper_material("ti64-hvc-2d3d", "Ti64").law,
}
# (yield ratio range, increment size, dt in s, outward loading?, rate at t_n / (increment / dt))
POINT_SETS = {
    "elastic": ((0.0, 0.8), 1e-4, 1e-7, False, 0.0),
    "plastic": ((1.0, 1.0), 1e-4, 1e-7, True, 1.0),
    "large": ((1.0, 1.0), 1e-2, 1e-3, True, 0.0),
}


def points(law, n, ratio_range, increment, dt, outward, rate_n, rng):
    """Random (f (n, 2, 2), be_n (n, 4), ebar_n (n,)) with q_n = ratio J sigma_y(ebar_n, rate):
    rate uniform in [0.2, 1] rate_n increment / dt (the previous step's plastic strain rate)."""
    shear, bulk = law.shear_modulus, law.bulk_modulus
    ebar_n = rng.uniform(0.0, 0.5, n)
    ebar_n[rng.random(n) < 0.1] = 0.0
    yield_n = law.flow_stress(ebar_n, rng.uniform(0.2, 1.0, n) * rate_n * increment / dt)
    # Unit deviatoric direction in principal space (a1, a2 in plane, a3 out of plane).
    direction = rng.standard_normal((n, 3))
    direction -= direction.mean(axis=1, keepdims=True)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    volumetric = rng.uniform(-1.0, 1.0, n) * yield_n / (3.0 * bulk)
    jacobian = np.exp(volumetric)
    q = rng.uniform(*ratio_range, n) * jacobian * yield_n
    strain = direction * (q / (np.sqrt(1.5) * 2.0 * shear))[:, None] + volumetric[:, None] / 3.0
    stretch2 = np.exp(2.0 * strain)
    angle = rng.uniform(-np.pi, np.pi, n)
    c, s = np.cos(angle), np.sin(angle)
    be_n = np.empty((n, 4))
    be_n[:, 0] = stretch2[:, 0] * c * c + stretch2[:, 1] * s * s
    be_n[:, 1] = stretch2[:, 0] * s * s + stretch2[:, 1] * c * c
    be_n[:, 2] = stretch2[:, 2]
    be_n[:, 3] = (stretch2[:, 0] - stretch2[:, 1]) * c * s
    if outward:
        in_plane = direction[:, :2] / np.linalg.norm(direction[:, :2], axis=1, keepdims=True)
        log_stretch = increment * in_plane
    else:
        log_stretch = increment * rng.standard_normal((n, 2))
    principal = np.exp(log_stretch)
    # f = Q diag(principal) Q^T (Q the principal frame of be_n), then a small rigid spin.
    f = np.empty((n, 2, 2))
    f[:, 0, 0] = principal[:, 0] * c * c + principal[:, 1] * s * s
    f[:, 1, 1] = principal[:, 0] * s * s + principal[:, 1] * c * c
    f[:, 0, 1] = f[:, 1, 0] = (principal[:, 0] - principal[:, 1]) * c * s
    spin = rng.uniform(-increment, increment, n)
    cos_spin, sin_spin = np.cos(spin), np.sin(spin)
    rotated = f.copy()
    rotated[:, 0, :] = cos_spin[:, None] * f[:, 0, :] - sin_spin[:, None] * f[:, 1, :]
    rotated[:, 1, :] = sin_spin[:, None] * f[:, 0, :] + cos_spin[:, None] * f[:, 1, :]
    return rotated, be_n, ebar_n


def point_set(law, name, rng):
    """Points and dt of one named set ('mixed' interleaves 'elastic' and 'plastic')."""
    if name == "mixed":
        elastic = point_set(law, "elastic", rng)[:3]
        plastic, dt = point_set(law, "plastic", rng)[:3], POINT_SETS["plastic"][2]
        pick = rng.random(N_POINTS) < 0.5
        mixed = tuple(
            np.where(pick.reshape((-1,) + (1,) * (e.ndim - 1)), e, p)
            for e, p in zip(elastic, plastic, strict=True)
        )
        return (*mixed, dt)
    ratio_range, increment, dt, outward, rate_n = POINT_SETS[name]
    return (*points(law, N_POINTS, ratio_range, increment, dt, outward, rate_n, rng), dt)


def best_time(params, f, be_n, ebar_n, dt, tangent, outputs):
    """Smallest wall time (s) of REPEATS calls of update_points on all points."""
    sigma, be, ebar, a = outputs
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        update_points(
            params, f, be_n, ebar_n, dt, tangent, sigma, be, ebar, a if tangent else a[:0]
        )
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    """Print the throughput table."""
    rng = np.random.default_rng(1)
    outputs = (
        np.empty((N_POINTS, 4)),
        np.empty((N_POINTS, 4)),
        np.empty(N_POINTS),
        np.empty((N_POINTS, 4, 4)),
    )
    print(f"{'law':18s} {'set':8s} {'plastic':>8s} {'tangent':>7s} {'ns/point':>9s}")
    for law_name, law in LAWS.items():
        params = law.pack()
        for set_name in ("elastic", "plastic", "mixed", "large"):
            f, be_n, ebar_n, dt = point_set(law, set_name, rng)
            for tangent in (False, True):
                best = best_time(params, f, be_n, ebar_n, dt, tangent, outputs)
                plastic = np.mean(outputs[2] > ebar_n)
                print(
                    f"{law_name:18s} {set_name:8s} {plastic:8.1%} {tangent!s:>7s} "
                    f"{best / N_POINTS * 1e9:9.1f}"
                )


if __name__ == "__main__":
    main()
