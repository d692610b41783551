"""Wall time of the lattice generators for large n (the search counts each shape's discs before
building it; it used to build every candidate shape, quadratic in n).

    python benchmarks/bench_lattice.py [N ...]      # default 10^4 10^5

Prints seconds per generator and n (in-process, no command start-up). Measured 2026-12-17 on the
2-core shared machine: 10^5 square discs 0.23 s; the quadratic search took 22 s for 10^4 square
discs, 91 s for 2 x 10^4 and over 13 minutes for 10^4 HCP discs.
"""

from __future__ import annotations

import sys
import time

from packings import lattice


def main(sizes: list[int]) -> None:
    """Print the wall time (s) of each generator for each n."""
    print(f"{'generator':>10} {'n':>9} {'wall s':>8}")
    for generator in (lattice.tetragonal, lattice.hcp, lattice.honeycomb):
        for n in sizes:
            start = time.perf_counter()
            packing = generator(n, 1.0)
            wall = time.perf_counter() - start
            assert packing.n_particles == n
            print(f"{generator.__name__:>10} {n:9d} {wall:8.2f}")


if __name__ == "__main__":
    main([int(float(a)) for a in sys.argv[1:]] or [10_000, 100_000])
