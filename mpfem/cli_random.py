"""``mpfem pack random``: gravity deposition (optionally vibrated, sized, mixed)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from mpfem.cli_pack import label_values, non_negative_float, positive_float, positive_int
from packings import mix, sizes
from packings.deposit import check_deposit_size, deposit
from packings.model import Packing
from packings.vibrate import DIRECTIONS, Vibration


def add_random_parser(kinds: argparse._SubParsersAction, add_common: Callable) -> None:
    """Register ``mpfem pack random`` with its size, contact, vibration and mixture options."""
    p = kinds.add_parser(
        "random",
        help="gravity deposition of discs into the die (pymunk DEM)",
        description="Drop discs into the die under gravity and let them settle (pymunk rigid "
        "discs with Coulomb friction); optionally shake the die. Sizes: give --diameter, "
        "--d10/--d50/--d90 (Gaussian fitted to the number quantiles), --bimodal or --diameters.",
    )
    p.add_argument("--n", type=positive_int, help="number of discs (not with --diameters)")
    size = p.add_argument_group("sizes (mm; exactly one of)")
    size.add_argument("--diameter", type=positive_float, help="equal discs of this diameter, mm")
    size.add_argument("--d10", type=positive_float, help="number-based D10, mm")
    size.add_argument("--d50", type=positive_float, help="number-based D50, mm")
    size.add_argument("--d90", type=positive_float, help="number-based D90, mm")
    size.add_argument(
        "--d-min",
        type=positive_float,
        help="Gaussian lower cut-off, mm (default max(2 D10 - D50, D10/2))",
    )
    size.add_argument(
        "--d-max", type=positive_float, help="Gaussian upper cut-off, mm (default 2 D90 - D50)"
    )
    size.add_argument(
        "--bimodal",
        metavar="SMALL,LARGE,FRACTION",
        help="two diameters (mm) and the number fraction of large discs, e.g. 1.0,2.0,0.3",
    )
    size.add_argument("--diameters", metavar="D1,D2,...", help="explicit diameters, mm")
    die = p.add_argument_group("die and contacts")
    die.add_argument(
        "--width",
        type=positive_float,
        help="die width, mm (default: a packing about as tall as wide, sqrt(solid area / 0.75))",
    )
    die.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    die.add_argument(
        "--friction",
        type=non_negative_float,
        default=0.5,
        help="disc-disc Coulomb coefficient (default 0.5)",
    )
    die.add_argument(
        "--wall-friction",
        type=non_negative_float,
        default=0.0,
        help="disc-side wall Coulomb coefficient (default 0, a smooth die)",
    )
    die.add_argument(
        "--restitution",
        type=non_negative_float,
        default=0.3,
        help="coefficient of restitution of every contact, 0..1 (default 0.3)",
    )
    vib = p.add_argument_group("vibration (with --vibrate)")
    vib.add_argument("--vibrate", action="store_true", help="shake the die sinusoidally")
    vib.add_argument("--frequency", type=positive_float, default=60.0, help="Hz (default 60)")
    vib.add_argument("--amplitude", type=positive_float, default=0.5, help="mm (default 0.5)")
    vib.add_argument("--duration", type=positive_float, default=1.0, help="s (default 1)")
    vib.add_argument("--direction", choices=DIRECTIONS, default="vertical", help="default vertical")
    vib.add_argument(
        "--during-fill",
        action="store_true",
        help="shake while the discs fall in (default: after they have landed)",
    )
    mixture = p.add_argument_group("mixtures")
    mixture.add_argument(
        "--mix",
        type=label_values,
        metavar="A=F,B=F",
        help="materials by mass fraction, e.g. soft=0.25,hard=0.75 (replaces --material)",
    )
    mixture.add_argument(
        "--density",
        type=label_values,
        metavar="A=RHO,B=RHO",
        help="material densities, g/cm^3, e.g. soft=2.70,hard=7.87 (needed with --mix)",
    )
    add_common(p)


def _diameters(args: argparse.Namespace, rng: np.random.Generator) -> np.ndarray:
    """The disc diameters (mm) the size options ask for."""
    gaussian = [args.d10, args.d50, args.d90]
    chosen = [
        name
        for name, given in (
            ("--diameter", args.diameter is not None),
            ("--d10/--d50/--d90", any(v is not None for v in gaussian)),
            ("--bimodal", args.bimodal is not None),
            ("--diameters", args.diameters is not None),
        )
        if given
    ]
    if len(chosen) != 1:
        raise ValueError(
            "give exactly one size option: --diameter, --d10/--d50/--d90, --bimodal or "
            f"--diameters (got {', '.join(chosen) or 'none'})"
        )
    if args.diameters is not None:
        if args.n is not None:
            raise ValueError("--n is implied by --diameters; give one of them")
        return sizes.explicit(_numbers(args.diameters, "--diameters"))
    if args.n is None:
        raise ValueError("give --n, the number of discs")
    check_deposit_size(args.n)  # before the diameters are drawn
    if args.diameter is not None:
        return sizes.monodisperse(args.n, args.diameter)
    if args.bimodal is not None:
        values = _numbers(args.bimodal, "--bimodal")
        if len(values) != 3:
            raise ValueError("--bimodal takes SMALL,LARGE,FRACTION")
        return sizes.bimodal(args.n, values[0], values[1], values[2], rng)
    if any(v is None for v in gaussian):
        raise ValueError("a Gaussian size distribution needs all of --d10, --d50, --d90")
    d, _ = sizes.gaussian(args.n, *gaussian, rng, minimum=args.d_min, maximum=args.d_max)
    return d


def _numbers(text: str, option: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{option} takes comma-separated numbers, got {text!r}") from None


def random_packing(args: argparse.Namespace) -> Packing:
    """Build the packing ``mpfem pack random`` describes."""
    rng = np.random.default_rng(args.seed)
    d = _diameters(args, rng)
    materials, densities, assignment = None, None, None
    if args.mix is not None:
        if args.density is None:
            raise ValueError("--mix needs --density for every material (g/cm^3)")
        assignment = mix.assign_by_mass(d, args.mix, args.density, rng)
        materials, densities = assignment.material, assignment.densities
    elif args.density is not None:
        raise ValueError("--density is used with --mix only")
    else:
        materials = np.full(d.size, args.material)
    vibration = (
        Vibration(args.frequency, args.amplitude, args.duration, args.direction, args.during_fill)
        if args.vibrate
        else None
    )
    packing = deposit(
        d,
        width=args.width,
        materials=materials,
        densities=densities,
        seed=args.seed,
        friction=args.friction,
        wall_friction=args.wall_friction,
        restitution=args.restitution,
        vibration=vibration,
    )
    if assignment is not None:
        packing.meta["mixture"] = assignment.to_meta()
        realised = ", ".join(f"{m} {f:.4f}" for m, f in assignment.realised_fractions.items())
        print(f"realised mass fractions: {realised}")
    return packing
