"""Wall time of gravity deposition and settling (pymunk), with the resulting densities.

Cases: the 2D Ti-6Al-4V packing of ti64-hvc-2d3d (174 Gaussian discs, D10/D50/D90 =
0.102/0.152/0.226 mm, die 2.0 mm wide, seed 1); 1000 discs of the same law (default width);
the cu-packings-2d random packing (65 discs, d = 2 mm) natural and vibrated at 60 Hz, 0.5 mm,
1 s; 64 discs of d = 1 mm with 25 wt% soft (feal-3d, Al/Fe densities 2.70/7.87 g/cm^3).

Run: ``python benchmarks/bench_deposition.py``
"""

import time

import numpy as np

from packings.deposit import deposit
from packings.mix import assign_by_mass
from packings.sizes import gaussian, monodisperse
from packings.vibrate import Vibration

TI64 = (0.102, 0.152, 0.226)


def _report(name: str, make) -> None:
    start = time.perf_counter()
    packing = make()
    wall = time.perf_counter() - start
    steps = packing.meta["steps"]
    print(
        f"{name:<42} N={packing.n_particles:5d}  wall {wall:7.2f} s  "
        f"rho {packing.relative_density():.4f}  die {packing.die.width:.4f} x "
        f"{packing.die.height:.4f} mm  steps fall/vib/settle/total "
        f"{steps['fall']}/{steps['vibration']}/{steps['settle']}/{steps['total']}"
    )


def main() -> None:
    d174, law = gaussian(174, *TI64, np.random.default_rng(1))
    print(
        f"Ti-6Al-4V fit: mean {law.mean:.6f} mm, std {law.std:.6f} mm, cut-offs "
        f"[{law.minimum:.3f}, {law.maximum:.3f}] mm"
    )
    _report("Ti-6Al-4V 174 discs, width 2.0 mm, seed 1", lambda: deposit(d174, width=2.0, seed=1))
    d1000, _ = gaussian(1000, *TI64, np.random.default_rng(1))
    _report("Ti-6Al-4V law, 1000 discs, seed 1", lambda: deposit(d1000, seed=1))
    _report("1000 equal discs d=1 mm, seed 1", lambda: deposit(monodisperse(1000, 1.0), seed=1))
    d65 = monodisperse(65, 2.0)
    _report("Cu 65 discs d=2 mm, seed 1, natural", lambda: deposit(d65, seed=1))
    vibration = Vibration(frequency_hz=60.0, amplitude_mm=0.5, duration_s=1.0)
    _report(
        "Cu 65 discs d=2 mm, seed 1, 60 Hz 0.5 mm 1 s",
        lambda: deposit(d65, seed=1, vibration=vibration),
    )
    d64 = monodisperse(64, 1.0)
    mixture = assign_by_mass(
        d64, {"soft": 0.25, "hard": 0.75}, {"soft": 2.70, "hard": 7.87}, np.random.default_rng(1)
    )
    print(f"mixture counts {mixture.counts}, realised mass fractions {mixture.realised_fractions}")
    _report(
        "64 discs d=1 mm, 25 wt% soft, seed 1",
        lambda: deposit(d64, materials=mixture.material, densities=mixture.densities, seed=1),
    )


if __name__ == "__main__":
    main()
