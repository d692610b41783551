"""``mpfem pack KIND``: generate a packing file (and optionally its picture).

The command is argparse in front of the packing recipes (:mod:`packings.recipes`): its options
are the recipe's keyword options (``--d-min`` is ``d_min``), its argument types parse the text
and check it with the recipes' own value checks, and the recipe checks the combination and
builds the packing. ``mpfem pack random`` is registered by :mod:`mpfem.cli_random`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import packings
from packings import lattice, recipes

LATTICES = recipes.LATTICES


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1, also in exponent notation (``1e5``)."""
    try:
        value: float = int(text)
    except ValueError:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    return _checked(recipes.count, value)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    return _checked(recipes.positive, _float(text))


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    return _checked(recipes.non_negative, _float(text))


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def _checked(check: Callable[[float], float], value: float):
    """``check(value)``, its ValueError as the argparse type error (argparse adds the option)."""
    try:
        return check(value)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def label_values(text: str) -> dict[str, float]:
    """argparse type: ``a=0.25,b=0.75`` -> {"a": 0.25, "b": 0.75}."""
    out: dict[str, float] = {}
    for item in text.split(","):
        label, sep, number = item.partition("=")
        if not sep or not label.strip():
            raise argparse.ArgumentTypeError(f"expected LABEL=VALUE[,LABEL=VALUE...], got {text!r}")
        if label.strip() in out:
            raise argparse.ArgumentTypeError(f"label {label.strip()!r} given twice")
        out[label.strip()] = _checked(recipes.finite, _float(number))
    return out


def numbers(text: str) -> list[float]:
    """argparse type: ``1.0,2.0,0.3`` -> [1.0, 2.0, 0.3]."""
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be comma-separated numbers, got {text!r}") from None


def add_pack_parser(sub: argparse._SubParsersAction) -> argparse._SubParsersAction:
    """Register ``mpfem pack`` with its lattices and ``cell``; return its KIND subparsers (for
    :func:`mpfem.cli_random.add_random_parser`)."""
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
        add_common(p)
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
    cell.add_argument(
        "--cell", choices=recipes.CELLS, default=recipes.CellRecipe.cell, help="which cell"
    )
    add_common(cell, material=False)
    return kinds


def add_common(p: argparse.ArgumentParser, material: bool = True) -> None:
    """Add ``-o/--output``, ``--material`` (unless ``material`` is False) and ``--plot``."""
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
    """Build the packing of the recipe ``args.kind`` from the options, write and report it."""
    options = {name: getattr(args, name) for name in recipes.option_names(args.kind)}
    if args.kind == "cell":
        options["packing"] = packings.load(args.packing)
    try:
        packing = recipes.make_packing(args.kind, **options)
    except recipes.RecipeError as error:
        raise ValueError(error.spelled(option_spelling)) from None
    packings.save(packing, args.output)
    print(recipes.report(packing))
    print(f"packing written to {args.output}")
    if args.plot:
        from mpfem import plots

        plots.plot_packing(packing, args.plot)
        print(f"picture written to {args.plot}")


def option_spelling(name: str) -> str:
    """A recipe option as the command line writes it: ``d_min`` -> ``--d-min``."""
    return "--" + name.replace("_", "-")
