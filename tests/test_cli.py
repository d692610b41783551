"""The ``mpfem`` command: the issue's command contract, help texts and one-line errors."""

import subprocess
import sys

import numpy as np
import pytest

import packings
from mpfem.cli import main

CONTRACT = {
    "t.json": "tetragonal --n 16 --diameter 2",
    "h.json": "hcp --n 20 --diameter 2",
    "c.json": "honeycomb --n 80 --diameter 2",
    "r.json": "random --n 65 --diameter 2 --seed 1",
    "v.json": "random --n 65 --diameter 2 --seed 1 --vibrate --frequency 60 --amplitude 0.5 "
    "--duration 1",
    "ti.json": "random --n 174 --d10 0.102 --d50 0.152 --d90 0.226 --width 2.0 --seed 1",
    "m.json": "random --n 64 --diameter 1 --mix soft=0.25,hard=0.75 --density soft=2.70,hard=7.87 "
    "--seed 1",
}


@pytest.fixture(scope="module")
def contract_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("contract")
    for name, command in CONTRACT.items():
        assert main(["pack", *command.split(), "-o", str(folder / name)]) == 0
    return folder


@pytest.mark.parametrize("name", sorted(CONTRACT))
def test_contract_commands_write_valid_packings(contract_files, name):
    """Each contract command exits 0 and writes a file that loads and validates."""
    p = packings.load(contract_files / name)
    assert p.n_particles == int(CONTRACT[name].split("--n ")[1].split()[0])


def test_contract_contents(contract_files):
    """Spot checks: Ti width 2.0 mm as asked; the mixture holds both labels; lattice rho."""
    assert packings.load(contract_files / "ti.json").die.width == 2.0
    assert set(packings.load(contract_files / "m.json").material) == {"soft", "hard"}
    t = packings.load(contract_files / "t.json")
    assert t.relative_density() == pytest.approx(0.785398163, rel=1e-8)


def test_same_command_same_bytes(contract_files, tmp_path):
    """Determinism: rerunning a contract command reproduces the file byte for byte."""
    for name in ("r.json", "v.json", "m.json"):
        out = tmp_path / name
        assert main(["pack", *CONTRACT[name].split(), "-o", str(out)]) == 0
        assert out.read_bytes() == (contract_files / name).read_bytes()


def test_material_and_plot_options(tmp_path, capsys):
    """--material labels every particle; --plot and show -o write non-empty PNG pictures."""
    out, pic = tmp_path / "p.json", tmp_path / "p.png"
    argv = ["pack", "hcp", "--n", "20", "--diameter", "2", "--material", "Cu", "--plot", str(pic)]
    assert main([*argv, "-o", str(out)]) == 0
    assert set(packings.load(out).material) == {"Cu"}
    assert pic.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    shown = tmp_path / "s.png"
    assert main(["show", str(out), "-o", str(shown), "--histogram", str(tmp_path / "h.png")]) == 0
    assert "relative density 0.7938" in capsys.readouterr().out
    assert shown.stat().st_size > 1000 and (tmp_path / "h.png").stat().st_size > 1000


@pytest.mark.parametrize(
    "argv", [["--help"], ["pack", "--help"], ["pack", "random", "--help"], ["show", "--help"]]
)
def test_help_documents_units(argv, capsys):
    """Help texts exist and state units (mm) for the options that carry them."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "usage: mpfem" in text
    if argv[:2] == ["pack", "random"]:
        for option in ("--diameter", "--d10", "--width", "--amplitude", "--frequency", "--density"):
            assert option in text
        assert "mm" in text and "Hz" in text and "g/cm^3" in text


@pytest.mark.parametrize(
    "argv,message",
    [
        ("pack tetragonal --n 0 --diameter 2", "argument --n: must be a positive integer, got 0"),
        ("pack random --n 10 --diameter -2", "argument --diameter: must be a positive number"),
        (
            "pack random --n 8 --diameter 1 --mix a=0.5,b=0.6 --density a=1,b=2",
            "sum to 1",
        ),
        ("pack cubic --n 4 --diameter 1", "invalid choice: 'cubic'"),
        ("pack random --n 8 --diameter 1 --d10 0.1", "exactly one size option"),
        ("pack random --n 8 --diameter 1 --mix a=0.5,b=0.5", "--mix needs --density"),
        ("pack hcp --diameter 1", "give --n, or both --rows and --columns"),
    ],
)
def test_bad_arguments_give_one_line(argv, message, tmp_path, capsys):
    """Bad arguments: exit status 2 and exactly one line on stderr naming the problem."""
    assert main([*argv.split(), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mpfem: error:")
    assert message in err
    assert not (tmp_path / "x.json").exists()


def test_console_command_has_no_traceback(tmp_path):
    """Through the real console entry point: non-zero exit, one line, no traceback."""
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "mpfem.cli",
            "pack",
            "tetragonal",
            "--n",
            "0",
            "--diameter",
            "2",
            "-o",
            str(tmp_path / "x.json"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().count("\n") == 0


def test_mirror_hcp_and_cells(tmp_path, capsys):
    """``pack hcp --mirror-walls`` writes the mirror-walled HCP (22 particles, 4 halves, rho
    0.8731, said in the summary); ``pack cell`` writes its column cell (4 halves, same density)
    and the square lattice's column and unit cells; the HCP unit cell and --mirror-walls with
    --n are one-line errors."""
    hcp, cell = tmp_path / "m.json", tmp_path / "c.json"
    argv = ["pack", "hcp", "--mirror-walls", "--rows", "4", "--columns", "5", "--diameter", "2"]
    assert main([*argv, "-o", str(hcp)]) == 0
    assert "mirror walls (4 half discs)" in capsys.readouterr().out
    compact = packings.load(hcp)
    assert compact.n_particles == 22 and compact.die.mirror_walls
    assert main(["pack", "cell", str(hcp), "-o", str(cell), "--plot", str(tmp_path / "c.png")]) == 0
    column = packings.load(cell)
    assert column.cut_sides().tolist() == [-1, 1, -1, 1]
    assert column.relative_density() == pytest.approx(compact.relative_density(), rel=1e-14)
    assert "relative density 0.8731" in capsys.readouterr().out
    square = tmp_path / "t.json"
    assert main(["pack", "tetragonal", "--n", "16", "--diameter", "2", "-o", str(square)]) == 0
    for which, n in (("column", 4), ("unit", 1)):
        out = tmp_path / f"{which}.json"
        assert main(["pack", "cell", str(square), "--cell", which, "-o", str(out)]) == 0
        assert packings.load(out).n_particles == n
    capsys.readouterr()
    for bad, message in (
        (["pack", "cell", str(hcp), "--cell", "unit"], "use column_cell"),
        ([*argv[:3], "--n", "20", "--diameter", "2"], "needs --rows and --columns"),
    ):
        assert main([*bad, "-o", str(tmp_path / "x.json")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err


# ---- the packing recipes behind `mpfem pack` ------------------------------------------------

REQUIRED = {
    "tetragonal": ["--n", "4", "--diameter", "1"],
    "hcp": ["--n", "4", "--diameter", "1"],
    "honeycomb": ["--n", "4", "--diameter", "1"],
    "random": [],
    "cell": ["p.json"],
}


@pytest.mark.parametrize("kind", sorted(REQUIRED))
def test_command_options_are_the_recipe_options(kind, capsys):
    """``mpfem pack KIND`` has exactly the recipe's options (plus -o and --plot), each under
    the recipe's name (``--d-min`` for ``d_min``), and its help lists each one: the command and
    the recipe cannot drift apart."""
    from mpfem.cli import build_parser
    from packings.recipes import option_names

    args = build_parser().parse_args(["pack", kind, *REQUIRED[kind], "-o", "x.json"])
    command_own = {"command", "debug", "kind", "output", "plot"}
    assert set(vars(args)) - command_own == set(option_names(kind))
    with pytest.raises(SystemExit):
        main(["pack", kind, "--help"])
    text = capsys.readouterr().out
    for name in option_names(kind):
        spelled = name if name == "packing" else "--" + name.replace("_", "-")
        assert spelled in text, name


def test_recipe_refuses_unknown_options_by_name():
    """The recipe entry point refuses an unknown option, naming it and the known ones (the
    command line spells it --seed), an unknown kind and a missing required option; nothing is
    built."""
    from packings.recipes import RecipeError, make_packing, recipe

    with pytest.raises(RecipeError) as error:
        make_packing("tetragonal", n=4, diameter=2.0, seed=1)
    assert str(error.value) == (
        "unknown option(s) seed of the tetragonal recipe; its options: diameter, n, rows, "
        "columns, material"
    )
    assert error.value.spelled(lambda name: f"--{name}").startswith("unknown option(s) --seed ")
    with pytest.raises(RecipeError, match="unknown option.s. frequencies, wall_fricton of"):
        recipe("random", n=4, diameter=1.0, frequencies=60.0, wall_fricton=0.1)
    with pytest.raises(RecipeError, match="kind must be one of tetragonal, hcp, honeycomb, "):
        recipe("cubic", n=4, diameter=1.0)
    with pytest.raises(RecipeError, match="^the hcp recipe needs diameter$"):
        recipe("hcp", n=4)


@pytest.mark.parametrize(
    "kind,options,message",
    [
        ("tetragonal", {"n": 0, "diameter": 1.0}, "n must be a positive integer, got 0"),
        ("hcp", {"n": 2.5, "diameter": 1.0}, "n must be a positive integer, got 2.5"),
        ("hcp", {"n": True, "diameter": 1.0}, "n must be a positive integer, got True"),
        ("honeycomb", {"n": 4, "diameter": "2"}, "diameter must be a number, got '2'"),
        ("tetragonal", {"n": 4, "diameter": float("nan")}, "diameter must be a finite number"),
        ("tetragonal", {"n": 4, "rows": 2, "diameter": 1.0}, "give n or rows/columns, not both"),
        ("tetragonal", {"rows": 2, "diameter": 1.0}, "give n, or both rows and columns"),
        ("tetragonal", {"n": 4, "diameter": 1.0, "material": ""}, "material must be a non-empty"),
        ("hcp", {"n": 4, "diameter": 1.0, "mirror_walls": True}, "mirror_walls needs rows and"),
        ("tetragonal", {"n": 10**12, "diameter": 1.0}, "a lattice of 1e+12 discs"),
        ("random", {"n": 4}, "exactly one size option: diameter, d10/d50/d90, bimodal or diam"),
        ("random", {"n": 4, "diameter": 1.0, "d10": 0.5}, "(got diameter, d10/d50/d90)"),
        ("random", {"diameters": [1.0, 2.0], "n": 2}, "n is implied by diameters"),
        ("random", {"diameter": 1.0}, "give n, the number of discs"),
        ("random", {"n": 30000, "diameter": 1.0}, "the limit is 20000 discs"),
        ("random", {"n": 4, "bimodal": [1.0, 2.0]}, "bimodal takes SMALL,LARGE,FRACTION"),
        ("random", {"n": 4, "bimodal": "1,2,0.3"}, "bimodal must be a list of numbers"),
        ("random", {"n": 4, "d10": 0.1, "d50": 0.2}, "needs all of d10, d50, d90"),
        ("random", {"n": 4, "diameter": 1.0, "seed": 1.0}, "seed must be an integer >= 0"),
        ("random", {"n": 4, "diameter": 1.0, "friction": -0.1}, "friction must not be negative"),
        ("random", {"n": 4, "diameter": 1.0, "restitution": 1.5}, "restitution must lie in [0, 1]"),
        ("random", {"n": 4, "diameter": 1.0, "rolling_friction": -1}, "rolling_friction must not"),
        ("random", {"n": 4, "diameter": 1.0, "vibrate": "yes"}, "vibrate must be true or false"),
        ("random", {"n": 4, "diameter": 1.0, "direction": "up"}, "direction must be one of vert"),
        ("random", {"n": 4, "diameter": 1.0, "mix": {"a": 1.0}}, "mix needs density"),
        ("random", {"n": 4, "diameter": 1.0, "density": {"a": 1.0}}, "density is used with mix"),
        ("random", {"n": 4, "diameter": 1.0, "mix": {"a": "x"}}, "mix entry 'a' must be a number"),
        ("random", {"n": 4, "diameter": 1.0, "mix": {"{0}": []}}, "mix entry '{0}' must be a num"),
        ("cell", {"packing": "p.json"}, "packing must be a Packing, got str"),
    ],
)
def test_recipe_checks_name_the_option(kind, options, message):
    """Bad values, wrong types, contradictory or missing options and absurd sizes: a
    RecipeError (a ValueError) whose message names the option, before anything is built."""
    from packings.recipes import RecipeError, recipe

    with pytest.raises(RecipeError) as error:
        recipe(kind, **options)
    assert message in str(error.value)
    assert isinstance(error.value, ValueError)


def test_recipe_values_give_the_command_bytes(tmp_path):
    """A count given as an integral float and a length as an integer (as TOML may give them)
    build byte for byte the packing of the command's --n 16 --diameter 2 (parsed by argparse,
    an independent path to the same values) and of the lattice function itself."""
    from packings.recipes import make_packing

    out = tmp_path / "t.json"
    assert main(["pack", "tetragonal", "--n", "16", "--diameter", "2", "-o", str(out)]) == 0
    text = out.read_text()
    assert packings.io.dumps(make_packing("tetragonal", n=16.0, diameter=2)) == text
    assert packings.io.dumps(packings.tetragonal(n=16, diameter=2.0)) == text


def test_pack_random_passes_the_rolling_friction(tmp_path):
    """--rolling-friction reaches the deposition: the packing equals the library's deposit with
    that rolling resistance byte for byte, and its meta records it."""
    from packings.deposit import deposit
    from packings.sizes import monodisperse

    out = tmp_path / "r.json"
    command = ["pack", "random", "--n", "12", "--diameter", "1", "--seed", "2"]
    assert main([*command, "--rolling-friction", "0.3", "-o", str(out)]) == 0
    packing = packings.io.load(out)
    assert packing.meta["settings"]["rolling_friction"] == 0.3
    reference = deposit(monodisperse(12, 1.0), seed=2, rolling_friction=0.3)
    np.testing.assert_array_equal(packing.centres, reference.centres)


def test_library_never_imports_the_command_line():
    """No module of mpfem or packings outside the command-line modules (mpfem/cli*.py) imports
    one of them, at the top or inside a function (read from the sources' syntax trees)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    offenders = []
    for package in ("mpfem", "packings"):
        for path in sorted((root / package).rglob("*.py")):
            if path.parent == root / "mpfem" and path.name.startswith("cli"):
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module or ""]
                    if node.module == "mpfem":
                        names += [f"mpfem.{alias.name}" for alias in node.names]
                else:
                    continue
                for name in names:
                    if name == "mpfem.cli" or name.startswith(("mpfem.cli.", "mpfem.cli_")):
                        offenders.append(f"{path.relative_to(root)}: {name}")
    assert offenders == []
