"""Packing recipes: what ``mpfem pack KIND`` builds, as frozen, validated sets of options.

One recipe per kind (lengths in mm, frequencies in Hz, times in s, densities in g/cm^3):

- ``tetragonal``, ``hcp``, ``honeycomb`` (:class:`TetragonalRecipe`, :class:`HcpRecipe`,
  :class:`HoneycombRecipe`): an ordered lattice of equal discs fitted to the die
  (:mod:`packings.lattice`), of ``n`` discs or ``rows`` x ``columns``; ``hcp`` also between
  mirror walls (``mirror_walls``, with ``rows`` and ``columns``).
- ``random`` (:class:`RandomRecipe`): gravity deposition (:mod:`packings.deposit`) of discs
  sized by exactly one of ``diameter`` (equal discs), ``d10``/``d50``/``d90`` (truncated
  Gaussian, :mod:`packings.sizes`), ``bimodal`` or ``diameters``; optionally shaken
  (``vibrate``, :mod:`packings.vibrate`) and mixed by mass (``mix`` with ``density``,
  :mod:`packings.mix`).
- ``cell`` (:class:`CellRecipe`): the column or unit cell of a lattice packing
  (:mod:`packings.symmetry`).

:func:`recipe` checks a kind's keyword options into its recipe and :func:`make_packing` builds
the packing; the command line (``mpfem pack KIND``) and a sweep's ``[generate]`` table are both
front ends of these two functions, so equal options and seed give byte-identical packing files
whichever front end asks. Option values are Python values as a TOML file gives them (numbers,
booleans, strings, lists for ``bimodal`` and ``diameters``, tables for ``mix`` and ``density``);
a count may be a float of integral value (``1e5``), a length an integer.

Every problem with the options is a :class:`RecipeError` (a ValueError) naming the option: an
unknown option or kind, a missing one, a contradictory combination, a value of the wrong type or
range, and a size beyond the generators' limits (:data:`packings.lattice.MAX_LATTICE_DISCS`,
:data:`packings.deposit.MAX_DEPOSIT_DISCS`), all before anything is allocated. What only the
generators can tell (a mixture's fractions, a die too narrow for its discs, a vibration of too
many time steps) they refuse with a ValueError of their own while building.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import MISSING, dataclass, fields
from typing import Any, ClassVar

import numpy as np

from packings import lattice, mix, sizes
from packings.deposit import check_deposit_size, deposit
from packings.lattice import DEFAULT_MATERIAL, check_lattice_size
from packings.model import Packing
from packings.symmetry import column_cell, unit_cell
from packings.vibrate import DIRECTIONS, Vibration

CELLS = ("column", "unit")


class RecipeError(ValueError):
    """A recipe option that is unknown, missing, contradictory or of a bad value.

    The message is a template whose ``{0}``, ``{1}``, ... are the option names involved
    (``options``); ``str(error)`` spells them as the keyword names (``d_min``), and
    :meth:`spelled` as a front end writes them (``--d-min`` on the command line).
    """

    def __init__(self, template: str, *options: str) -> None:
        self.template = template
        self.options = options
        super().__init__(self.spelled(str))

    def __reduce__(self) -> tuple:
        return (type(self), (self.template, *self.options))

    def spelled(self, spell: Callable[[str], str]) -> str:
        """The message with each option name written as ``spell(name)``."""
        return self.template.format(*(spell(name) for name in self.options))


# ---- value checks (shared with the command line's argument types) ----------------------------
# Each returns the value in its canonical type or raises ValueError with a message that does
# not name the option (the caller adds the name): "must be a positive integer, got 0".


def count(value: object) -> int:
    """A count >= 1: an integer, or a float of integral value (``1e5``)."""
    if _is_integer(value):
        if value >= 1:
            return int(value)
    elif _is_real(value):
        number = _as_float(value)
        if np.isfinite(number) and number == int(number) and number >= 1:
            return int(number)
    raise ValueError(f"must be a positive integer, got {value!r}")


def finite(value: object) -> float:
    """A finite real number (not a boolean), as a float."""
    if not _is_real(value):
        raise ValueError(f"must be a number, got {value!r}")
    number = _as_float(value)
    if not np.isfinite(number):
        raise ValueError(f"must be a finite number, got {value!r}")
    return number


def positive(value: object) -> float:
    """A finite number > 0, as a float."""
    number = finite(value)
    if not number > 0.0:
        raise ValueError(f"must be a positive number, got {value!r}")
    return number


def non_negative(value: object) -> float:
    """A finite number >= 0, as a float."""
    number = finite(value)
    if number < 0.0:
        raise ValueError(f"must not be negative, got {value!r}")
    return number


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_integer(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _as_float(value: numbers.Real) -> float:
    """``float(value)``, infinite for an integer beyond the float range."""
    try:
        return float(value)
    except OverflowError:
        return float("inf") if value > 0 else float("-inf")


def _seed(value: object) -> int:
    if _is_integer(value) and value >= 0:
        return int(value)
    raise ValueError(f"must be an integer >= 0, got {value!r}")


def _flag(value: object) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"must be true or false, got {value!r}")


def _label(value: object) -> str:
    if isinstance(value, str) and value:
        return value
    raise ValueError(f"must be a non-empty label, got {value!r}")


def _numbers(value: object) -> tuple[float, ...]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
        raise ValueError(f"must be a list of numbers, got {value!r}")
    try:
        return tuple(finite(v) for v in value)
    except ValueError:
        raise ValueError(f"must be a list of finite numbers, got {value!r}") from None


def _label_values(value: object) -> dict[str, float]:
    if not isinstance(value, Mapping) or not value:
        raise ValueError(f"must be a non-empty table LABEL = NUMBER, got {value!r}")
    out = {}
    for label, number in value.items():
        try:
            out[_label(label)] = finite(number)
        except ValueError as error:
            raise ValueError(f"entry {label!r} {error}") from None
    return out


def _choice(options: tuple[str, ...]) -> Callable[[object], str]:
    def check(value: object) -> str:
        if isinstance(value, str) and value in options:
            return value
        raise ValueError(f"must be one of {', '.join(options)}, got {value!r}")

    return check


def _check(recipe: object, name: str, check: Callable[[object], Any]) -> None:
    """Replace the field ``name`` of a frozen recipe by its checked value (None stays None)."""
    value = getattr(recipe, name)
    if value is None:
        return
    try:
        checked = check(value)
    except ValueError as error:
        raise RecipeError("{0} " + _braces(str(error)), name) from None
    object.__setattr__(recipe, name, checked)


def _within_limit(check: Callable[[int], None], n_discs: int) -> None:
    """``check(n_discs)`` (a generator's size limit), its ValueError as a RecipeError."""
    try:
        check(n_discs)
    except ValueError as error:
        raise RecipeError(_braces(str(error))) from None


def _braces(text: str) -> str:
    """``text`` safe as a format template (its own braces doubled)."""
    return text.replace("{", "{{").replace("}", "}}")


# ---- the recipes -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _LatticeRecipe:
    """Equal discs on a lattice fitted to the die (:mod:`packings.lattice`).

    Parameters
    ----------
    diameter : float
        Disc diameter, mm.
    n : int, optional
        Number of discs; the arrangement is chosen as :mod:`packings.lattice` describes.
    rows, columns : int, optional
        Explicit lattice size (rows, discs or lattice sites per row), instead of ``n``.
    material : str
        Material label of every disc (a scene matches it to its materials).
    """

    kind: ClassVar[str]
    generator: ClassVar[Callable[..., Packing]]

    diameter: float
    n: int | None = None
    rows: int | None = None
    columns: int | None = None
    material: str = DEFAULT_MATERIAL

    def __post_init__(self) -> None:
        for name in ("n", "rows", "columns"):
            _check(self, name, count)
        _check(self, "diameter", positive)
        _check(self, "material", _label)
        if self.n is None and (self.rows is None or self.columns is None):
            raise RecipeError("give {0}, or both {1} and {2}", "n", "rows", "columns")
        if self.n is not None and (self.rows is not None or self.columns is not None):
            raise RecipeError("give {0} or {1}/{2}, not both", "n", "rows", "columns")
        _within_limit(
            check_lattice_size, self.n if self.n is not None else self.rows * self.columns
        )

    def build(self) -> Packing:
        """The lattice packing (validated; ``meta`` names the generator and the arrangement)."""
        generator = type(self).generator
        return generator(
            n=self.n,
            diameter=self.diameter,
            rows=self.rows,
            columns=self.columns,
            material=self.material,
        )


@dataclass(frozen=True)
class TetragonalRecipe(_LatticeRecipe):
    """Square lattice (:func:`packings.lattice.tetragonal`); options as :class:`_LatticeRecipe`."""

    kind: ClassVar[str] = "tetragonal"
    generator: ClassVar[Callable[..., Packing]] = staticmethod(lattice.tetragonal)


@dataclass(frozen=True)
class HoneycombRecipe(_LatticeRecipe):
    """Honeycomb lattice (:func:`packings.lattice.honeycomb`); options as
    :class:`_LatticeRecipe`."""

    kind: ClassVar[str] = "honeycomb"
    generator: ClassVar[Callable[..., Packing]] = staticmethod(lattice.honeycomb)


@dataclass(frozen=True)
class HcpRecipe(_LatticeRecipe):
    """Hexagonal close packing (:func:`packings.lattice.hcp`), or with ``mirror_walls`` the HCP
    between mirror walls (:func:`packings.lattice.hcp_mirror`: odd rows end in half discs on the
    walls; needs ``rows`` and ``columns``, ``columns`` counting the whole discs of an even row).
    Other options as :class:`_LatticeRecipe`."""

    kind: ClassVar[str] = "hcp"
    generator: ClassVar[Callable[..., Packing]] = staticmethod(lattice.hcp)

    mirror_walls: bool = False

    def __post_init__(self) -> None:
        _check(self, "mirror_walls", _flag)
        if self.mirror_walls and self.n is not None:
            raise RecipeError(
                "{0} needs {1} and {2}, not {3}", "mirror_walls", "rows", "columns", "n"
            )
        super().__post_init__()

    def build(self) -> Packing:
        """The HCP packing, box-fitted or between mirror walls."""
        if self.mirror_walls:
            return lattice.hcp_mirror(self.rows, self.columns, self.diameter, self.material)
        return super().build()


@dataclass(frozen=True)
class RandomRecipe:
    """Gravity deposition of discs into the die (pymunk DEM, :func:`packings.deposit.deposit`).

    Parameters
    ----------
    n : int, optional
        Number of discs (not with ``diameters``, which implies it).
    diameter : float, optional
        Sizes, exactly one of: equal discs of this diameter, mm;
    d10, d50, d90 : float, optional
        or number-based quantiles, mm, of a Gaussian fitted to them
        (:meth:`packings.sizes.GaussianSizes.from_quantiles`), cut off at ``d_min`` and
        ``d_max`` (mm; default max(2 D10 - D50, D10/2) and 2 D90 - D50);
    bimodal : sequence of 3 floats, optional
        or two diameters (mm) and the number fraction of large discs, e.g. (1.0, 2.0, 0.3);
    diameters : sequence of float, optional
        or the explicit diameters, mm.
    width : float, optional
        Die width, mm (default :func:`packings.deposit.default_width`, a packing about as tall
        as wide).
    seed : int
        Random seed of the sizes, the mixture and the insertion positions.
    friction, wall_friction : float
        Coulomb coefficients disc-disc and disc-side wall.
    restitution : float
        Coefficient of restitution of every contact, in [0, 1].
    rolling_friction : float
        Coefficient of rolling resistance of every contact, >= 0: the knob of the deposit's
        looseness (:func:`packings.deposit.deposit`).
    vibrate : bool
        Shake the die sinusoidally (:class:`packings.vibrate.Vibration`) with
    frequency, amplitude, duration : float
        Hz, mm and s,
    direction : {"vertical", "horizontal", "circular"}
        along this axis,
    during_fill : bool
        while the discs fall in (False: after they have landed).
    mix : dict of str to float, optional
        Materials by mass fraction (replaces ``material``; needs ``density``).
    density : dict of str to float, optional
        Material densities, g/cm^3 (with ``mix`` only).
    material : str
        Material label of all discs (without ``mix``).
    """

    kind: ClassVar[str] = "random"

    n: int | None = None
    diameter: float | None = None
    d10: float | None = None
    d50: float | None = None
    d90: float | None = None
    d_min: float | None = None
    d_max: float | None = None
    bimodal: tuple[float, float, float] | None = None
    diameters: tuple[float, ...] | None = None
    width: float | None = None
    seed: int = 0
    friction: float = 0.5
    wall_friction: float = 0.0
    restitution: float = 0.3
    rolling_friction: float = 0.0
    vibrate: bool = False
    frequency: float = 60.0
    amplitude: float = 0.5
    duration: float = 1.0
    direction: str = "vertical"
    during_fill: bool = False
    mix: dict[str, float] | None = None
    density: dict[str, float] | None = None
    material: str = DEFAULT_MATERIAL

    def __post_init__(self) -> None:
        _check(self, "n", count)
        for name in ("diameter", "d10", "d50", "d90", "d_min", "d_max", "width"):
            _check(self, name, positive)
        for name in ("bimodal", "diameters"):
            _check(self, name, _numbers)
        _check(self, "seed", _seed)
        for name in ("friction", "wall_friction", "restitution", "rolling_friction"):
            _check(self, name, non_negative)
        if self.restitution > 1.0:
            raise RecipeError(f"{{0}} must lie in [0, 1], got {self.restitution!r}", "restitution")
        for name in ("vibrate", "during_fill"):
            _check(self, name, _flag)
        for name in ("frequency", "amplitude", "duration"):
            _check(self, name, positive)
        _check(self, "direction", _choice(DIRECTIONS))
        for name in ("mix", "density"):
            _check(self, name, _label_values)
        _check(self, "material", _label)
        self._check_sizes()
        if self.mix is not None and self.density is None:
            raise RecipeError("{0} needs {1} for every material (g/cm^3)", "mix", "density")
        if self.mix is None and self.density is not None:
            raise RecipeError("{0} is used with {1} only", "density", "mix")

    def _check_sizes(self) -> None:
        gaussian = ("d10", "d50", "d90")
        given = {
            "diameter": self.diameter is not None,
            "gaussian": any(getattr(self, k) is not None for k in gaussian),
            "bimodal": self.bimodal is not None,
            "diameters": self.diameters is not None,
        }
        names = {"diameter": "{0}", "gaussian": "{1}/{2}/{3}", "bimodal": "{4}", "diameters": "{5}"}
        chosen = [names[k] for k, yes in given.items() if yes]
        if len(chosen) != 1:
            raise RecipeError(
                "give exactly one size option: {0}, {1}/{2}/{3}, {4} or {5} "
                f"(got {', '.join(chosen) or 'none'})",
                "diameter",
                *gaussian,
                "bimodal",
                "diameters",
            )
        if self.diameters is not None:
            if self.n is not None:
                raise RecipeError("{0} is implied by {1}; give one of them", "n", "diameters")
            _within_limit(check_deposit_size, len(self.diameters))
            return
        if self.n is None:
            raise RecipeError("give {0}, the number of discs", "n")
        _within_limit(check_deposit_size, self.n)
        if self.bimodal is not None and len(self.bimodal) != 3:
            raise RecipeError(
                "{0} takes SMALL,LARGE,FRACTION (two diameters, mm, and the number fraction of "
                f"large discs), got {len(self.bimodal)} numbers",
                "bimodal",
            )
        if given["gaussian"] and any(getattr(self, k) is None for k in gaussian):
            raise RecipeError("a Gaussian size distribution needs all of {0}, {1}, {2}", *gaussian)

    def vibration(self) -> Vibration | None:
        """The die's shaking (None without ``vibrate``)."""
        if not self.vibrate:
            return None
        return Vibration(
            self.frequency, self.amplitude, self.duration, self.direction, self.during_fill
        )

    def build(self) -> Packing:
        """The settled packing; with ``mix``, ``meta["mixture"]`` holds the target and realised
        mass fractions, counts and densities."""
        rng = np.random.default_rng(self.seed)
        d = self._diameters(rng)
        assignment = None
        if self.mix is not None:
            assignment = mix.assign_by_mass(d, self.mix, self.density, rng)
            materials, densities = assignment.material, assignment.densities
        else:
            materials, densities = np.full(d.size, self.material), None
        packing = deposit(
            d,
            width=self.width,
            materials=materials,
            densities=densities,
            seed=self.seed,
            friction=self.friction,
            wall_friction=self.wall_friction,
            restitution=self.restitution,
            rolling_friction=self.rolling_friction,
            vibration=self.vibration(),
        )
        if assignment is not None:
            packing.meta["mixture"] = assignment.to_meta()
        return packing

    def _diameters(self, rng: np.random.Generator) -> np.ndarray:
        """The disc diameters (mm) the size options ask for, drawn from ``rng``."""
        if self.diameters is not None:
            return sizes.explicit(list(self.diameters))
        if self.diameter is not None:
            return sizes.monodisperse(self.n, self.diameter)
        if self.bimodal is not None:
            small, large, fraction = self.bimodal
            return sizes.bimodal(self.n, small, large, fraction, rng)
        d, _ = sizes.gaussian(
            self.n, self.d10, self.d50, self.d90, rng, minimum=self.d_min, maximum=self.d_max
        )
        return d


@dataclass(frozen=True)
class CellRecipe:
    """The symmetry cell of a lattice packing (:mod:`packings.symmetry`).

    Parameters
    ----------
    packing : Packing
        A square lattice or a mirror-walled HCP.
    cell : {"column", "unit"}
        ``"column"``: one column from punch to punch (keeps particle and punch friction; the
        die walls must be smooth); ``"unit"``: the one-disc cell of a square lattice, for
        frictionless punches and particles.
    """

    kind: ClassVar[str] = "cell"

    packing: Packing
    cell: str = "column"

    def __post_init__(self) -> None:
        if not isinstance(self.packing, Packing):
            raise RecipeError(
                f"{{0}} must be a Packing, got {type(self.packing).__name__}", "packing"
            )
        _check(self, "cell", _choice(CELLS))

    def build(self) -> Packing:
        """The cell packing (validated)."""
        return (column_cell if self.cell == "column" else unit_cell)(self.packing)


Recipe = TetragonalRecipe | HcpRecipe | HoneycombRecipe | RandomRecipe | CellRecipe

RECIPES: dict[str, type] = {
    "tetragonal": TetragonalRecipe,
    "hcp": HcpRecipe,
    "honeycomb": HoneycombRecipe,
    "random": RandomRecipe,
    "cell": CellRecipe,
}
# the lattice generators by kind (their docstrings describe the lattices)
LATTICES: dict[str, Callable[..., Packing]] = {
    "tetragonal": lattice.tetragonal,
    "hcp": lattice.hcp,
    "honeycomb": lattice.honeycomb,
}
# the kinds built from option values alone (a cell needs a packing to cut)
GENERATORS = ("tetragonal", "hcp", "honeycomb", "random")


def _recipe_class(kind: object) -> type:
    if not isinstance(kind, str) or kind not in RECIPES:
        choices = ", ".join(RECIPES)
        raise RecipeError(f"{{0}} must be one of {choices}, got {_braces(repr(kind))}", "kind")
    return RECIPES[kind]


def option_names(kind: str) -> tuple[str, ...]:
    """The keyword options of ``kind``'s recipe, in the order of its fields."""
    return tuple(f.name for f in fields(_recipe_class(kind)))


def recipe(kind: str, **options: Any) -> Recipe:
    """The checked recipe of ``kind`` (one of :data:`RECIPES`) with these keyword options.

    Raises RecipeError naming an unknown kind, unknown options (with the known ones), a missing
    required option, a contradictory combination or a bad value; options left out take their
    defaults (the recipe classes' fields, None: not given).
    """
    cls = _recipe_class(kind)
    known = option_names(kind)
    unknown = [name for name in options if name not in known]
    if unknown:
        listed = ", ".join(f"{{{i}}}" for i in range(len(unknown)))
        raise RecipeError(
            f"unknown option(s) {listed} of the {kind} recipe; its options: {', '.join(known)}",
            *unknown,
        )
    for f in fields(cls):
        if f.default is MISSING and f.default_factory is MISSING and f.name not in options:
            raise RecipeError(f"the {kind} recipe needs {{0}}", f.name)
    return cls(**options)


def make_packing(kind: str, **options: Any) -> Packing:
    """Build the packing of ``kind`` with these keyword options (:func:`recipe`, then its
    ``build``): validated, ``meta`` naming the generator and its settings. Equal options (and
    seed) give byte-identical packing files."""
    return recipe(kind, **options).build()


def summary(packing: Packing) -> str:
    """A few lines describing a packing: particles per material, die (mm), relative density,
    diameter statistics (mm), coordination numbers."""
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


def report(packing: Packing) -> str:
    """What a front end prints about a packing it made: the realised mass fractions of a
    mixture (``meta["mixture"]``), then :func:`summary`."""
    lines = []
    mixture = packing.meta.get("mixture")
    if isinstance(mixture, dict) and "realised_mass_fractions" in mixture:
        realised = mixture["realised_mass_fractions"]
        lines.append(
            "realised mass fractions: " + ", ".join(f"{m} {f:.4f}" for m, f in realised.items())
        )
    lines.append(summary(packing))
    return "\n".join(lines)
