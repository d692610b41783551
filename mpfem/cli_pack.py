"""``mpfem pack KIND``: generate a packing file (and optionally its picture)."""

from __future__ import annotations

import argparse
import math

import numpy as np

import packings
from packings import lattice

LATTICES = {
    "tetragonal": lattice.tetragonal,
    "hcp": lattice.hcp,
    "honeycomb": lattice.honeycomb,
}


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1, also in exponent notation (``1e5``)."""
    try:
        value = int(text)
    except ValueError:
        value = _integral_float(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def _integral_float(text: str) -> int:
    """``1e5`` -> 100000; ArgumentTypeError for text that is not a whole finite number."""
    try:
        number = float(text)
    except ValueError:
        number = float("nan")
    if not (math.isfinite(number) and number == int(number)):
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return int(number)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = _float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = _float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must not be negative, got {text}")
    return value


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def label_values(text: str) -> dict[str, float]:
    """argparse type: ``a=0.25,b=0.75`` -> {"a": 0.25, "b": 0.75}."""
    out: dict[str, float] = {}
    for item in text.split(","):
        label, sep, number = item.partition("=")
        if not sep or not label.strip():
            raise argparse.ArgumentTypeError(f"expected LABEL=VALUE[,LABEL=VALUE...], got {text!r}")
        if label.strip() in out:
            raise argparse.ArgumentTypeError(f"label {label.strip()!r} given twice")
        out[label.strip()] = _float(number)
    return out


def add_pack_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem pack`` and its generators."""
    pack = sub.add_parser(
        "pack",
        help="generate a packing (lattice or DEM deposition) and write it as JSON",
        description="Generate a 2D packing of discs in a rigid die and write it as a JSON file "
        "(schema mpfem.packing/1, lengths in mm).",
    )
    kinds = pack.add_subparsers(dest="kind", metavar="KIND", parser_class=type(pack))
    kinds.required = True
    for name, function in LATTICES.items():
        p = kinds.add_parser(
            name,
            help=(function.__doc__ or "").splitlines()[0],
            description=(function.__doc__ or "").split("\n\n")[0],
        )
        size = p.add_argument_group("lattice size (give --n, or --rows and --columns)")
        size.add_argument("--n", type=positive_int, help="number of discs")
        size.add_argument("--rows", type=positive_int, help="number of rows")
        size.add_argument("--columns", type=positive_int, help="discs (lattice sites) per row")
        p.add_argument("--diameter", type=positive_float, required=True, help="disc diameter, mm")
        if name == "hcp":
            p.add_argument(
                "--mirror-walls",
                action="store_true",
                help="side walls as mirror planes: odd rows end in half discs on the walls (give "
                "--rows and --columns; --columns counts the whole discs of an even row); "
                "reducible with 'mpfem pack cell'",
            )
        _add_common(p)
    cell = kinds.add_parser(
        "cell",
        help="the column or unit cell of a lattice packing file",
        description="Write the symmetry cell of a square lattice or a mirror-walled HCP "
        "(packings.symmetry): 'column' (default) is one column from punch to punch, which keeps "
        "the compact's particle and punch friction (the die walls must be smooth); 'unit' is the "
        "one-disc cell of a square lattice, for frictionless punches and particles. Mesh cells "
        "unturned ([mesh] rotation = 0).",
    )
    cell.add_argument("packing", help="lattice packing file (JSON)")
    cell.add_argument("--cell", choices=("column", "unit"), default="column", help="which cell")
    _add_common(cell, material=False)
    from mpfem.cli_random import add_random_parser

    add_random_parser(kinds, _add_common)


def _add_common(p: argparse.ArgumentParser, material: bool = True) -> None:
    p.add_argument("-o", "--output", required=True, help="packing file to write (JSON)")
    if material:
        p.add_argument(
            "--material",
            default=lattice.DEFAULT_MATERIAL,
            help=f"material label of all particles (default: {lattice.DEFAULT_MATERIAL}); "
            "a scene matches it to its materials",
        )
    p.add_argument("--plot", metavar="FILE.png", help="also draw the packing to this picture")


def run_pack(args: argparse.Namespace) -> None:
    """Generate, validate, write and report a packing."""
    if args.kind == "cell":
        source = packings.load(args.packing)
        build = packings.column_cell if args.cell == "column" else packings.unit_cell
        packing = build(source)
    elif args.kind in LATTICES:
        if args.n is None and (args.rows is None or args.columns is None):
            raise ValueError("give --n, or both --rows and --columns")
        if args.n is not None and (args.rows is not None or args.columns is not None):
            raise ValueError("give --n or --rows/--columns, not both")
        if getattr(args, "mirror_walls", False):
            if args.n is not None:
                raise ValueError("--mirror-walls needs --rows and --columns, not --n")
            packing = lattice.hcp_mirror(args.rows, args.columns, args.diameter, args.material)
        else:
            packing = LATTICES[args.kind](
                n=args.n,
                diameter=args.diameter,
                rows=args.rows,
                columns=args.columns,
                material=args.material,
            )
    else:
        from mpfem.cli_random import random_packing

        packing = random_packing(args)
    packings.save(packing, args.output)
    print(summary(packing))
    print(f"packing written to {args.output}")
    if args.plot:
        from mpfem import plots

        plots.plot_packing(packing, args.plot)
        print(f"picture written to {args.plot}")


def summary(packing: packings.Packing) -> str:
    """A few lines describing a packing (units in the text)."""
    stats = packing.size_statistics()
    die = packing.die
    extent = " x ".join(f"{v:.6g}" for v in die.extent)
    cn = packing.coordination_numbers()
    counts = {m: int((packing.material == m).sum()) for m in sorted(set(packing.material))}
    lines = [
        f"particles        {packing.n_particles} ({packing.dim}D; "
        + ", ".join(f"{m}: {c}" for m, c in counts.items())
        + ")",
        f"die              {extent} mm"
        + (
            f", mirror walls ({np.count_nonzero(packing.cut_sides())} half discs)"
            if die.mirror_walls
            else ""
        ),
        f"relative density {packing.relative_density():.4f}",
        f"diameter (mm)    mean {stats['mean']:.4g}, std {stats['std']:.3g}, "
        f"D10 {stats['D10']:.4g}, D50 {stats['D50']:.4g}, D90 {stats['D90']:.4g}",
        f"coordination     mean {cn.mean():.3f} (walls counted), min {cn.min()}, max {cn.max()}",
    ]
    return "\n".join(lines)
