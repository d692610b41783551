"""Peak memory of compaction runs against the planner's estimate (mpfem.plan.memory_bytes).

    python benchmarks/bench_memory.py [--write-data] [N ...]     # default: 1 64 256 1024 discs

One process per solver and size (the peak resident set, ``ru_maxrss``, is per process): the
tetragonal Cu packing of N discs at fineness 12, unturned (108 elements, 121 nodes a disc), run
with a recorder that keeps nothing; explicit 200 steps at 2000 mm/s, implicit 3 increments with
max_iterations 3 and no cutbacks (the first factorisations are the implicit peak). Prints the
elements, the measured peak (MB), the estimate (MB) and their ratio. The constants of
:mod:`mpfem.plan` (MEMORY_BASE_BYTES, EXPLICIT_ELEMENT_BYTES, IMPLICIT_ELEMENT_BYTES, in
mpfem/data/memory_costs.json) are the largest per-element figures of this benchmark rounded
up, so the ratio estimate / peak should stay >= 1; rerun it on a new machine or after a solver
change with ``--write-data``, which writes them (atomically, with this command line, the date
and the machine): the base is the largest 1-disc peak rounded up to 10 MB, the bytes per
element the largest (peak - 1-disc peak) / (elements - 1-disc elements) of each solver rounded
up to two significant digits (the sizes must include 1 and one more).
"""

from __future__ import annotations

import math
import resource
import subprocess
import sys

from mpfem.plan import memory_bytes


def _peak(kind: str, n: int) -> tuple[int, float]:
    """(elements, peak resident MB) of one run in this process."""
    import packings
    from mpfem.compaction import CompactionError, run_compaction
    from mpfem.results.recorder import MemoryRecorder

    sys.path.insert(0, "benchmarks")
    from cu_scene import cu_scene

    solver = {"kind": kind} | (
        {"max_steps": 3, "max_iterations": 3, "max_cutbacks": 0}
        if kind == "implicit"
        else {"max_steps": 200}
    )
    scene = cu_scene(
        12,
        {"target_density": 0.95, "punch_speed": 2000.0, "unload": False},
        solver,
        output={"record_every": 1000000, "fields_every": 1000000, "checkpoint_every": 1e9},
    )

    class Keeper(MemoryRecorder):
        def record(self, row: dict) -> None:
            pass

        def snapshot(self, fields) -> None:
            pass

    recorder = Keeper()
    packing = packings.tetragonal(n=n, diameter=2.0, material="Cu")
    try:
        summary = run_compaction(scene, packing, recorder, progress=None)
    except CompactionError:
        summary = recorder.summary
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return int(summary["model"]["elements"]), peak


def main(sizes: list[int], write_data: bool = False) -> None:
    """Print measured peak and estimate for each solver and size (one subprocess each);
    ``write_data``: write the constants into mpfem/data/memory_costs.json."""
    header = ("solver", "discs", "elements", "peak MB", "estimate MB", "ratio")
    print(" ".join(f"{h:>{w}}" for h, w in zip(header, (8, 6, 9, 9, 12, 6), strict=True)))
    peaks = {}
    for kind in ("explicit", "implicit"):
        for n in sizes:
            out = subprocess.run(
                [sys.executable, __file__, "--one", kind, str(n)],
                capture_output=True,
                text=True,
                check=True,
            ).stdout.split()
            elements, peak = int(out[0]), float(out[1])
            peaks[kind, n] = (elements, peak)
            estimate = memory_bytes(kind, elements) / 1e6
            print(
                f"{kind:>8} {n:6d} {elements:9d} {peak:9.1f} {estimate:12.1f} "
                f"{estimate / peak:6.2f}"
            )
    if write_data:
        write_memory_costs(peaks, sizes)


def _round_up(value: float, digits: int = 2) -> float:
    """``value`` > 0 rounded up to ``digits`` significant digits."""
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return float(f"{math.ceil(value / scale) * scale:.{digits}g}")


def write_memory_costs(peaks: dict[tuple[str, int], tuple[int, float]], sizes: list[int]) -> None:
    """Write the memory constants of mpfem.plan from the measured ``peaks`` ({(solver, discs):
    (elements, peak MB)}) into mpfem/data/memory_costs.json."""
    import measured_data

    if 1 not in sizes or len(sizes) < 2:
        raise SystemExit("--write-data needs the sizes 1 and at least one more")
    values = {
        "memory_base_bytes": {
            "value": _round_up(max(peaks[k, 1][1] for k in ("explicit", "implicit")) * 1e6, 2),
            "unit": "B",
            "how": "largest 1-disc peak resident set, rounded up",
        }
    }
    for kind in ("explicit", "implicit"):
        e1, p1 = peaks[kind, 1]
        per = max(
            (peaks[kind, n][1] - p1) * 1e6 / (peaks[kind, n][0] - e1) for n in sizes if n != 1
        )
        listing = ", ".join(f"{n}: {peaks[kind, n][1]:.1f} MB" for n in sizes)
        values[f"{kind}_element_bytes"] = {
            "value": _round_up(per, 2),
            "unit": "B",
            "how": f"largest bytes per element above the 1-disc run, rounded up ({listing})",
        }
    measured_data.write_measured_values(
        measured_data.DATA_DIR / measured_data.MEMORY_COSTS_FILE,
        "memory_costs",
        "peak memory of a run, bytes: memory_base_bytes + bytes per element x elements "
        "(mpfem.plan.memory_bytes), tetragonal Cu packings at fineness 12",
        values,
        measured_data.measured_block("benchmarks/bench_memory.py"),
    )
    print("memory constants written to mpfem/data/memory_costs.json")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--one"]:
        elements, peak = _peak(sys.argv[2], int(sys.argv[3]))
        print(elements, peak)
    else:
        write = "--write-data" in sys.argv[1:]
        counts = [int(a) for a in sys.argv[1:] if a != "--write-data"]
        main(counts or [1, 64, 256, 1024], write)
