"""``mpfem pack random``: gravity deposition (optionally vibrated, sized, mixed).

The options of :class:`packings.recipes.RandomRecipe` (defaults from it), which checks and
builds the packing (:func:`mpfem.cli_pack.run_pack`).
"""

from __future__ import annotations

import argparse

from mpfem.cli_pack import (
    add_common,
    label_values,
    non_negative_float,
    numbers,
    positive_float,
    positive_int,
)
from packings.recipes import RandomRecipe
from packings.vibrate import DIRECTIONS

DEFAULTS = RandomRecipe


def add_random_parser(kinds: argparse._SubParsersAction) -> None:
    """Register ``mpfem pack random`` (in ``mpfem pack``'s KIND subparsers) with its size,
    contact, vibration and mixture options."""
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
        type=numbers,
        metavar="SMALL,LARGE,FRACTION",
        help="two diameters (mm) and the number fraction of large discs, e.g. 1.0,2.0,0.3",
    )
    size.add_argument(
        "--diameters", type=numbers, metavar="D1,D2,...", help="explicit diameters, mm"
    )
    die = p.add_argument_group("die and contacts")
    die.add_argument(
        "--width",
        type=positive_float,
        help="die width, mm (default: a packing about as tall as wide, sqrt(solid area / 0.75))",
    )
    die.add_argument(
        "--seed", type=int, default=DEFAULTS.seed, help=f"random seed (default {DEFAULTS.seed})"
    )
    die.add_argument(
        "--friction",
        type=non_negative_float,
        default=DEFAULTS.friction,
        help=f"disc-disc Coulomb coefficient (default {DEFAULTS.friction:g})",
    )
    die.add_argument(
        "--wall-friction",
        type=non_negative_float,
        default=DEFAULTS.wall_friction,
        help=f"disc-side wall Coulomb coefficient (default {DEFAULTS.wall_friction:g}, a smooth "
        "die)",
    )
    die.add_argument(
        "--restitution",
        type=non_negative_float,
        default=DEFAULTS.restitution,
        help=f"coefficient of restitution of every contact, 0..1 (default "
        f"{DEFAULTS.restitution:g})",
    )
    die.add_argument(
        "--rolling-friction",
        type=non_negative_float,
        default=DEFAULTS.rolling_friction,
        help="rolling resistance of every contact (a torque of at most mu_r r N against the "
        f"spin): looser packings as it grows (default {DEFAULTS.rolling_friction:g}, free "
        "rolling)",
    )
    vib = p.add_argument_group("vibration (with --vibrate)")
    vib.add_argument("--vibrate", action="store_true", help="shake the die sinusoidally")
    for option, unit in (("frequency", "Hz"), ("amplitude", "mm"), ("duration", "s")):
        default = getattr(DEFAULTS, option)
        vib.add_argument(
            f"--{option}",
            type=positive_float,
            default=default,
            help=f"{unit} (default {default:g})",
        )
    vib.add_argument(
        "--direction",
        choices=DIRECTIONS,
        default=DEFAULTS.direction,
        help=f"default {DEFAULTS.direction}",
    )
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
