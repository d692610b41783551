"""``mpfem fit``: the subcommand on a small history.csv written in the test (real file format,
mpfem.results.files.history_csv), its JSON parsed back and its table read."""

import argparse
import json

import numpy as np
import pytest

from mpfem.cli_fit import add_fit_parser, run_fit
from mpfem.fits import FitError
from mpfem.results.files import history_csv

K, A = 3.0e-3, 0.9  # Heckel parameters of the synthetic run, K in 1/MPa
RHO0, m, M = 0.7, 2.5, 300.0  # double-log parameters, M in MPa


def parse(argv: list[str]) -> argparse.Namespace:
    """The ``fit`` subcommand's arguments, parsed as ``mpfem`` would."""
    parser = argparse.ArgumentParser(prog="mpfem")
    add_fit_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["fit", *argv])


def fit_json(argv: list[str], capsys) -> dict:
    run_fit(parse([*argv, "--json"]))
    return json.loads(capsys.readouterr().out)


@pytest.fixture
def heckel_run(tmp_path):
    """An output folder whose history follows Heckel exactly while loading (P = 0 first row),
    then holds and releases at other densities."""
    pressure = np.r_[0.0, np.linspace(20.0, 800.0, 10)]
    rho = 1.0 - np.exp(-(K * pressure + A))
    rows = [
        {"step": i, "stage": "load", "relative_density": r, "punch_pressure_MPa": p}
        for i, (r, p) in enumerate(zip(rho, pressure, strict=True))
    ]
    rows += [
        {"step": 11 + i, "stage": s, "relative_density": r, "punch_pressure_MPa": p}
        for i, (s, r, p) in enumerate(
            [("hold", 0.97, 790.0), ("release", 0.95, 300.0), ("release", 0.94, 0.0)]
        )
    ]
    (tmp_path / "history.csv").write_text(history_csv(rows))
    return tmp_path


def test_json_output_recovers_heckel_parameters(heckel_run, capsys):
    """--json on history.csv: K and A of the loading rows to 1e-10 (exact data; rounding
    only), 10 points used, the P = 0 row dropped, the hold and release rows not read."""
    d = fit_json([str(heckel_run / "history.csv"), "--law", "heckel"], capsys)
    assert d["parameters"]["K"]["value"] == pytest.approx(K, rel=1e-10)
    assert d["parameters"]["A"]["value"] == pytest.approx(A, rel=1e-10)
    assert d["parameters"]["K"]["unit"] == "1/MPa"
    assert d["n_used"] == 10 and d["dropped"]["P <= 0"] == 1 and d["n_dropped"] == 1
    assert d["stage"] == "load" and d["r_squared"] == pytest.approx(1.0, abs=1e-12)


def test_folder_argument_reads_its_history(heckel_run, capsys):
    """A run's folder in place of the file gives the same fit (same bytes read: equal dicts
    apart from the path)."""
    by_file = fit_json([str(heckel_run / "history.csv"), "--law", "panelli"], capsys)
    by_folder = fit_json([str(heckel_run), "--law", "panelli"], capsys)
    assert {k: v for k, v in by_folder.items() if k != "history"} == {
        k: v for k, v in by_file.items() if k != "history"
    }


def test_options_reach_the_fit(heckel_run, capsys):
    """--p-min/--p-max/--rho-min/--rho-max select points (counts exact), --stage all reads every
    row, --confidence widens the interval (0.99 > 0.95 on the same data)."""
    d = fit_json([str(heckel_run), "--law", "heckel", "--p-min", "100", "--p-max", "700"], capsys)
    # loading pressures 20 + 86.67 k MPa: 106.7 ... 626.7 are inside, 20, 713.3, 800 are not
    assert d["n_used"] == 7 and d["dropped"]["outside range"] == 3
    assert d["pressure_range_MPa"][0] >= 100.0 and d["pressure_range_MPa"][1] <= 700.0
    # rho = 1 - exp(-(K P + A)) is in [0.8, 0.95] for 236.5 <= P <= 698.6 MPa: 280 ... 626.7
    d = fit_json(
        [str(heckel_run), "--law", "heckel", "--rho-min", "0.8", "--rho-max", "0.95"], capsys
    )
    assert d["n_used"] == 5 and d["dropped"]["outside range"] == 5
    d = fit_json([str(heckel_run), "--law", "heckel", "--stage", "all"], capsys)
    assert d["n_used"] == 12 and d["dropped"]["P <= 0"] == 2
    wide = fit_json(
        [str(heckel_run), "--law", "heckel", "--stage", "all", "--confidence", "0.99"], capsys
    )
    width = d["parameters"]["K"]["confidence_interval"]
    wide_width = wide["parameters"]["K"]["confidence_interval"]
    assert wide_width[1] - wide_width[0] > width[1] - width[0]


def test_double_log_with_given_rho0(tmp_path, capsys):
    """doublelog with --rho0: m and M (MPa) of an exact double-log history to 1e-10."""
    pressure = np.linspace(20.0, 800.0, 9)
    q = np.exp((pressure / M) ** (1.0 / m))  # ln Q = (P/M)^(1/m)
    rho = q * RHO0 / (1.0 - RHO0 + q * RHO0)
    rows = [
        {"stage": "load", "relative_density": r, "punch_pressure_MPa": p}
        for r, p in zip(rho, pressure, strict=True)
    ]
    (tmp_path / "history.csv").write_text(history_csv(rows))
    d = fit_json([str(tmp_path), "--law", "doublelog", "--rho0", str(RHO0)], capsys)
    assert d["parameters"]["m"]["value"] == pytest.approx(m, rel=1e-10)
    assert d["parameters"]["M"]["value"] == pytest.approx(M, rel=1e-10)
    assert d["parameters"]["M"]["unit"] == "MPa" and d["initial_density"] == RHO0
    assert d["n_used"] == 9


def test_table_output(heckel_run, capsys):
    """Without --json: a table naming the law, the points used and dropped, each parameter with
    its unit, and R^2."""
    run_fit(parse([str(heckel_run), "--law", "heckel"]))
    out = capsys.readouterr().out
    assert "heckel: ln(1/(1 - rho)) = K P + A" in out
    assert "10 used, 1 dropped (P <= 0: 1)" in out
    k_line = next(line for line in out.splitlines() if line.startswith("K "))
    assert k_line.endswith("1/MPa") and "0.003" in k_line
    assert "R^2        1.000000" in out


def test_missing_history_is_a_clear_error(tmp_path):
    """A folder without history.csv: FitError (printed on one line by mpfem) naming the path."""
    with pytest.raises(FitError, match="history.csv: no such history file"):
        run_fit(parse([str(tmp_path), "--law", "heckel"]))


def test_bad_arguments_are_refused(heckel_run, capsys):
    """An unknown law or a non-numeric bound is refused by the parser (exit status 2)."""
    for argv in (["--law", "kawakita"], ["--law", "heckel", "--p-min", "abc"]):
        with pytest.raises(SystemExit) as exit_info:
            parse([str(heckel_run), *argv])
        assert exit_info.value.code == 2
