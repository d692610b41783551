"""Packings generated per run with the options of ``mpfem pack KIND`` (a sweep's [generate]).

The options are turned into command-line arguments and parsed by the command's own parser
(:func:`mpfem.cli.build_parser`), and the packing is built by the command's own function
(:func:`mpfem.cli_pack.run_pack`): checks and results are exactly those of ``mpfem pack``.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mpfem.cli import CommandError, build_parser
from mpfem.cli_pack import LATTICES, run_pack
from mpfem.sweep.errors import SweepError

# the generators of `mpfem pack KIND`: the lattices of cli_pack and cli_random's "random"
GENERATORS = (*LATTICES, "random")
# options of `mpfem pack` that the sweep sets itself (the run's packing.json) or that print help
RESERVED_OPTIONS = ("output", "o", "plot", "help", "h")


def option_name(key: str) -> str:
    """A ``mpfem pack`` option name as the sweep stores it: ``d_min`` -> ``d-min``."""
    return key.replace("_", "-")


def pack_arguments(generate: dict[str, Any]) -> list[str]:
    """``mpfem pack KIND`` arguments (without ``-o``) from a run's generate dict.

    ``true`` gives the flag alone (``vibrate = true`` -> ``--vibrate``), ``false`` leaves it
    out; tables become ``LABEL=VALUE,...`` (``mix``, ``density``), lists ``V1,V2,...``.
    """
    arguments = ["pack", str(generate["kind"])]
    for key, value in generate.items():
        if key == "kind" or value is False:
            continue
        arguments.append(f"--{key}")
        if value is not True:
            arguments.append(_argument_text(value))
    return arguments


def _argument_text(value: Any) -> str:
    if isinstance(value, dict):
        return ",".join(f"{k}={_argument_text(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ",".join(_argument_text(v) for v in value)
    return repr(value) if isinstance(value, float) else str(value)


def check_generate_options(generate: dict[str, Any]) -> None:
    """Refuse (SweepError) a generator or option that ``mpfem pack`` does not know.

    Bad values are left to the run, which records the command's message as its failure.
    """
    if generate["kind"] not in GENERATORS:
        raise SweepError(
            f"[generate] kind must be one of {', '.join(GENERATORS)}, got {generate['kind']!r}"
        )
    try:
        _, extra = build_parser().parse_known_args([*pack_arguments(generate), "-o", "x.json"])
    except CommandError:
        return
    if extra:
        raise SweepError(
            f"[generate] options not understood by `mpfem pack {generate['kind']}`: "
            f"{' '.join(extra)}"
        )


def generate_packing(generate: dict[str, Any], target: Path, say: Callable[[str], None]) -> None:
    """Write the packing ``mpfem pack KIND`` builds from ``generate`` to ``target`` (JSON).

    The command's printed summary goes to ``say`` line by line; bad option values raise the
    command's :class:`mpfem.cli.CommandError` or ``ValueError``.
    """
    args = build_parser().parse_args([*pack_arguments(generate), "-o", str(target)])
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        run_pack(args)
    for line in text.getvalue().splitlines():
        say(line)
