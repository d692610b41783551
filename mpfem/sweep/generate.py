"""Packings generated per run by the packing recipes (a sweep's [generate]).

A run's generate dict is a kind of :mod:`packings.recipes` and its keyword options (the options
of ``mpfem pack KIND``; ``d-min`` or ``d_min`` alike): :func:`check_generate_options` refuses an
unknown kind or option before anything runs, :func:`generate_packing` builds the packing with
the recipe, whose checks and results are exactly those of ``mpfem pack KIND``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from mpfem.sweep.errors import SweepError
from packings import recipes
from packings.io import save

# the recipes a sweep can generate (not "cell", which cuts an existing packing)
GENERATORS = recipes.GENERATORS
# options of `mpfem pack` that the sweep sets itself (the run's packing.json) or that print help
RESERVED_OPTIONS = ("output", "o", "plot", "help", "h")


def option_name(key: str) -> str:
    """A recipe option name as the sweep stores it: ``d_min`` -> ``d-min``."""
    return key.replace("_", "-")


def recipe_options(generate: dict[str, Any]) -> dict[str, Any]:
    """The recipe's keyword options of a generate dict: every key but ``kind``, ``d-min`` as
    ``d_min``."""
    return {key.replace("-", "_"): value for key, value in generate.items() if key != "kind"}


def check_generate_options(generate: dict[str, Any]) -> None:
    """Refuse (SweepError) a kind or an option that the packing recipes do not know.

    Bad values are left to the run, which records the recipe's message as its failure.
    """
    kind = generate.get("kind")
    if not isinstance(kind, str) or kind not in GENERATORS:
        raise SweepError(f"[generate] kind must be one of {', '.join(GENERATORS)}, got {kind!r}")
    known = recipes.option_names(kind)
    unknown = [option_name(key) for key in recipe_options(generate) if key not in known]
    if unknown:
        raise SweepError(
            f"[generate] option(s) {', '.join(unknown)} not understood by the {kind} recipe "
            f"(`mpfem pack {kind}`); its options: {', '.join(map(option_name, known))}"
        )


def generate_packing(generate: dict[str, Any], target: Path, say: Callable[[str], None]) -> None:
    """Write the packing the recipe of ``generate`` builds to ``target`` (JSON).

    The report of ``mpfem pack`` (mixture, summary, file written) goes to ``say`` line by line;
    bad option values raise :class:`packings.recipes.RecipeError` (a ValueError naming the
    option) or the generators' ValueError.
    """
    packing = recipes.make_packing(generate["kind"], **recipe_options(generate))
    save(packing, target)
    for line in recipes.report(packing).splitlines():
        say(line)
    say(f"packing written to {target}")
