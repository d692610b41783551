"""The command's error boundary: every failure is one line with an exit status, never a
traceback; ``--debug`` and ``MPFEM_DEBUG=1`` show the traceback; the known escapes are refused
at their reader or option check, naming the problem."""

import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest

import mpfem.cli
import packings
from mpfem.cli import main
from mpfem.results.files import history_csv
from mpfem.results.recorder import HISTORY_COLUMNS


def _one_line(capsys) -> str:
    """The standard error of the last command, asserted to be exactly one line."""
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _raiser(error: BaseException):
    def run(args):
        raise error

    return run


UNEXPECTED = [
    TypeError("unsupported operand type(s) for +: 'int' and 'str'"),
    ZeroDivisionError("float division by zero"),
    KeyError("relative_density"),
    zipfile.BadZipFile("File is not a zip file"),
    EOFError("No data left in file"),
    AttributeError("'NoneType' object has no attribute 'shape'"),
    AssertionError("multi\nline message"),
]


@pytest.mark.parametrize("error", UNEXPECTED, ids=lambda e: type(e).__name__)
def test_unexpected_errors_are_one_line_with_status_3(error, monkeypatch, capsys, tmp_path):
    """Any exception the command does not expect ends in one line naming its type and message,
    that it is a bug or an unchecked input, and --debug / MPFEM_DEBUG; exit status 3."""
    monkeypatch.delenv("MPFEM_DEBUG", raising=False)
    monkeypatch.setattr(mpfem.cli, "run_show", _raiser(error))
    assert main(["show", str(tmp_path / "p.json")]) == mpfem.cli.EXIT_INTERNAL_ERROR == 3
    err = _one_line(capsys)
    assert err.startswith(f"mpfem: internal error: {type(error).__name__}: ")
    assert "--debug" in err and "MPFEM_DEBUG=1" in err and "bug in mpfem" in err


def test_memory_error_is_a_run_failure(monkeypatch, capsys, tmp_path):
    """MemoryError: one line saying what to make smaller; exit status 1 (the run failed)."""
    monkeypatch.delenv("MPFEM_DEBUG", raising=False)
    monkeypatch.setattr(mpfem.cli, "run_show", _raiser(MemoryError()))
    assert main(["show", str(tmp_path / "p.json")]) == 1
    err = _one_line(capsys)
    assert err.startswith("mpfem: out of memory: make the packing, mesh or run smaller")


@pytest.mark.parametrize(
    "error,status,prefix",
    [
        (ValueError("bad input"), 2, "mpfem: error: bad input"),
        (FileNotFoundError(2, "No such file or directory"), 2, "mpfem: error: "),
        (RuntimeError("Newton failed at step 3"), 1, "mpfem: run failed: Newton failed"),
        (KeyboardInterrupt(), 130, "mpfem: interrupted"),
    ],
)
def test_expected_errors_keep_their_status(error, status, prefix, monkeypatch, capsys, tmp_path):
    """Input errors stay 2, run failures 1 and Ctrl-C 130, each one line."""
    monkeypatch.delenv("MPFEM_DEBUG", raising=False)
    monkeypatch.setattr(mpfem.cli, "run_show", _raiser(error))
    assert main(["show", str(tmp_path / "p.json")]) == status
    assert _one_line(capsys).startswith(prefix)


@pytest.mark.parametrize("how", ["flag", "environment"])
@pytest.mark.parametrize("error", [ZeroDivisionError("x"), ValueError("y"), KeyboardInterrupt()])
def test_debug_lets_the_exception_through(how, error, monkeypatch, tmp_path):
    """``mpfem --debug COMMAND`` and ``MPFEM_DEBUG=1`` re-raise the original exception (its
    traceback shown by Python) instead of the one line."""
    monkeypatch.setattr(mpfem.cli, "run_show", _raiser(error))
    argv = ["show", str(tmp_path / "p.json")]
    if how == "flag":
        monkeypatch.delenv("MPFEM_DEBUG", raising=False)
        argv = ["--debug", *argv]
    else:
        monkeypatch.setenv("MPFEM_DEBUG", "1")
    with pytest.raises(type(error)):
        main(argv)


def test_debug_environment_values(monkeypatch):
    """MPFEM_DEBUG: 1/true/yes/on ask for tracebacks, 0 and empty do not; --debug counts only
    before the command name (after it, it belongs to the command)."""
    for value, expected in (("1", True), ("TRUE", True), ("on", True), ("0", False), ("", False)):
        monkeypatch.setenv("MPFEM_DEBUG", value)
        assert mpfem.cli.debug_requested(["show", "x"]) is expected
    monkeypatch.delenv("MPFEM_DEBUG")
    assert mpfem.cli.debug_requested(["--debug", "show", "x"])
    assert not mpfem.cli.debug_requested(["show", "x", "--debug"])


def test_console_traceback_only_with_debug(tmp_path):
    """Through the real entry point, a directory given as a packing (a read error): one line
    and status 2; with --debug the traceback of the PackingError."""
    command = [sys.executable, "-m", "mpfem.cli", "show", str(tmp_path)]
    plain = subprocess.run(command, capture_output=True, text=True, check=False)
    assert plain.returncode == 2 and "Traceback" not in plain.stderr
    assert plain.stderr.count("\n") == 1 and "Is a directory" in plain.stderr
    debug = [*command[:3], "--debug", *command[3:]]
    traced = subprocess.run(debug, capture_output=True, text=True, check=False)
    assert traced.returncode == 1 and "Traceback" in traced.stderr
    assert "packings.model.PackingError" in traced.stderr


# ---- sizes: refused before allocating ----------------------------------------------------------


@pytest.mark.parametrize(
    "argv,message",
    [
        ("tetragonal --n 1e12 --diameter 2", "lattice of 1e+12 discs would need about 1.4e+03 TB"),
        ("hcp --n 1000000000000 --diameter 2", "lattice of 1e+12 discs"),
        ("honeycomb --rows 1000000 --columns 1000000 --diameter 2", "lattice of 1e+12 discs"),
        ("hcp --mirror-walls --rows 1e6 --columns 1e6 --diameter 2", "lattice of 1e+12 discs"),
        ("random --n 1e12 --diameter 1", "depositing 1e+12 discs would take 1.67e+07 hours"),
        ("random --n 30000 --d10 1 --d50 2 --d90 3", "the limit is 20000 discs"),
        (
            "random --n 20 --diameter 1 --vibrate --duration 1e9",
            "needs 9.9e+12 pymunk time steps (duration / dt",
        ),
        ("random --n 20 --diameter 1 --vibrate --frequency 1e12", "the limit is 1e+06 steps"),
        ("random --n 5 --diameter 1 --width 1e300", "is 1e+300 mean diameters; the limit is 1e+06"),
    ],
)
def test_absurd_pack_sizes_are_refused(argv, message, tmp_path, capsys):
    """Sizes whose memory or time is absurd: status 2, one line naming the estimate and the
    limit, at once (nothing allocated, nothing written)."""
    out = tmp_path / "x.json"
    assert main(["pack", *argv.split(), "-o", str(out)]) == 2
    err = _one_line(capsys)
    assert err.startswith("mpfem: error: ") and message in err
    assert not out.exists()


def test_exponent_notation_counts(tmp_path):
    """``--n 1.6e1`` is 16 discs; ``--n 1.5`` is refused as not a whole number."""
    argv = ["pack", "tetragonal", "--diameter", "2", "-o"]
    assert main([*argv, str(tmp_path / "t"), "--n", "1.6e1"]) == 0
    assert packings.load(tmp_path / "t").n_particles == 16
    assert main([*argv, str(tmp_path / "u"), "--n", "1.5"]) == 2
    assert not (tmp_path / "u").exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "0", "-1", "1e400", "abc", ""])
@pytest.mark.parametrize(
    "option", ["--diameter", "--width", "--frequency", "--amplitude", "--duration"]
)
def test_non_finite_or_non_positive_pack_options(option, value, tmp_path, capsys):
    """NaN, infinities, zero, negative and non-numbers for the positive pack options: one line,
    status 2, naming the option."""
    argv = ["pack", "random", "--n", "4", "--vibrate"]
    if option != "--diameter":
        argv += ["--diameter", "1"]
    assert main([*argv, option, value, "-o", str(tmp_path / "x.json")]) == 2
    assert f"argument {option}" in _one_line(capsys)


# ---- readers ---------------------------------------------------------------------------------


def _history_rows(n: int = 6) -> list[dict]:
    rows = []
    for i in range(n):
        row = {column: float(i) for column in HISTORY_COLUMNS}
        row |= {"step": i, "stage": "load", "relative_density": 0.6 + 0.05 * i}
        row |= {"punch_pressure_MPa": 10.0 * (i + 1)}
        rows.append(row)
    return rows


def test_fit_of_a_history_cut_mid_line(tmp_path, capsys):
    """``mpfem fit`` on a history.csv cut in the middle of its last line (a TypeError once):
    status 2, one line naming the file."""
    text = history_csv(_history_rows())
    path = tmp_path / "history.csv"
    path.write_text(text[: text.rindex(",") - 3])
    assert main(["fit", str(path), "--law", "heckel"]) == 2
    assert str(path) in _one_line(capsys)


@pytest.mark.parametrize("cell", [None, "", "abc", [0.8], True])
def test_fit_of_rows_with_bad_cells(cell):
    """The fit's history loader refuses missing, empty, None, non-numeric and boolean cells
    with a FitError naming the row and column."""
    from mpfem.fits import HECKEL, FitError, fit_history

    rows = _history_rows()
    rows[2]["relative_density"] = cell
    with pytest.raises(FitError, match="history row 2 .*relative_density"):
        fit_history(rows, HECKEL)
    with pytest.raises(FitError, match="list of rows"):
        fit_history([*rows[:2], "not a row"], HECKEL)


def _packing_document() -> dict:
    return packings.io.to_dict(packings.tetragonal(4, 2.0, material="Cu"))


@pytest.mark.parametrize(
    "change,message",
    [
        (lambda d: d["particles"].update(x=["1", 3, 1, 3]), "'particles.x' must be a list"),
        (lambda d: d["particles"].update(x=[[1.0], 3, 1, 3]), "'particles.x' must be a list"),
        (lambda d: d["particles"].update(material="Cu"), "'particles.material' must be a list"),
        (lambda d: d["particles"].update(material=[1, 2, 3, 4]), "must hold non-empty strings"),
        (lambda d: d["particles"].update(radius=1.0), "'particles.radius' must be a list"),
        (lambda d: d.update(die=[8.0, 8.0]), "'die' must be an object"),
        (lambda d: d["die"].update(width="8"), "'die.width' must be a finite number"),
        (lambda d: d["die"].update(width=10**400), "'die.width' must be a finite number"),
        (lambda d: d["particles"].update(x=[10**400, 3, 1, 3]), "particles.x"),
        (lambda d: d.update(meta=[1]), "'meta' must be an object"),
        (lambda d: d.update(dim=[2]), "'dim' must be 2 or 3"),
        (lambda d: d.update(units=["mm"]), "packing units must be 'mm'"),
        (lambda d: d["particles"].pop("y"), "misses the key 'particles.y'"),
    ],
)
def test_packing_documents_with_wrong_types(change, message, tmp_path, capsys):
    """Packing JSON with strings for numbers, nested lists, scalars for lists, huge integers or
    a non-object meta: a PackingError naming the key (was TypeError, OverflowError or
    AttributeError), and ``mpfem show`` says so in one line."""
    document = _packing_document()
    change(document)
    with pytest.raises(packings.PackingError, match=message):
        packings.io.from_dict(document)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(document))
    assert main(["show", str(path)]) == 2
    assert message in _one_line(capsys)


def test_huge_packing_document_is_refused_before_validating():
    """A packing of more particles than the lattice limit is refused naming the count, before
    arrays are built (a JSON list that large would already be gigabytes)."""
    document = _packing_document()
    document["particles"] = {k: v * 3_000_000 for k, v in document["particles"].items()}
    with pytest.raises(packings.PackingError, match="holds 12000000 particles; at most 10000000"):
        packings.io.from_dict(document)


def test_packing_with_nan_text(tmp_path):
    """JSON ``NaN`` and ``Infinity`` literals (Python's json reads them) are refused by name."""
    text = packings.io.dumps(packings.tetragonal(4, 2.0))
    path = tmp_path / "p.json"
    path.write_text(text.replace('"width": 4.0', '"width": NaN'))
    with pytest.raises(packings.PackingError, match="'die.width' must be a finite number"):
        packings.load(path)
    np.testing.assert_equal(json.loads(text)["die"]["width"], 4.0)
