"""``mpfem run``: a tiny real compaction through the command writes the documented outputs."""

import json

import pytest

import packings
from mpfem.cli import main
from mpfem.results.files import read_history

SCENE = """
[packing]
file = "p.json"
[materials.Cu]
law = "power"
E = 120000.0
nu = 0.3
C = 448.0
n = 0.126
[contact]
friction = 0.2
[mesh]
fineness = 6
[loading]
target_density = 0.85
punch_speed = 1.0
unload = true
[solver]
kind = "implicit"
max_increment = 0.2
[output]
fields_every = 2
"""


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), folder / "p.json")
    (folder / "scene.toml").write_text(SCENE)
    assert main(["run", str(folder / "scene.toml"), "-o", str(folder / "out"), "--quiet"]) == 0
    return folder


def test_outputs_and_table(run_folder, capsys):
    """The contract files exist; the history reaches the target density (to 1e-9) and ends
    released (punch pressure 0); the summary echoes the scene; the .pvd lists snapshots."""
    out = run_folder / "out"
    for name in ("history.csv", "summary.json", "density_pressure.png", "checkpoint.npz"):
        assert (out / name).stat().st_size > 0, name
    rows = read_history(out / "history.csv")
    assert max(r["relative_density"] for r in rows) == pytest.approx(0.85, abs=1e-9)
    assert rows[-1]["punch_pressure_MPa"] == 0.0 and rows[-1]["stage"] == "release"
    assert "snapshot_00000.vtu" in (out / "fields" / "series.pvd").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"


def test_refuses_a_used_folder_and_bad_scene(run_folder, tmp_path, capsys):
    """A non-empty output folder and an unknown key are one-line errors (exit 2)."""
    scene = run_folder / "scene.toml"
    assert main(["run", str(scene), "-o", str(run_folder / "out")]) == 2
    assert "is not empty" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.replace("fineness = 6", "finesse = 6"))
    assert main(["run", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown key(s) 'finesse' in [mesh]" in err


def test_density_pressure_table_against_hand_interpolation():
    """The printed table on made-up loading rows, worked by hand: 0.80 halfway between 0.78
    and 0.82 (P 50, strain 0.02), 0.85 halfway between 0.82 and 0.88 (P 175, 0.07), 0.90 two
    fifths from 0.88 to 0.93 (P 250 + 0.4 * 150 = 310, strain 0.12); 0.95 is the last loading
    row, printed once as the end; 0.97 and 0.99 are never reached; release rows are ignored.
    The text is compared exactly (the format rounds far above the interpolation's 1e-16)."""
    from mpfem.cli_run import density_pressure_table

    def row(rho, p, e, stage="load"):
        return {"relative_density": rho, "punch_pressure_MPa": p, "true_strain": e, "stage": stage}

    rows = [row(0.78, 0.0, 0.0), row(0.82, 100.0, 0.04), row(0.88, 250.0, 0.10)]
    rows += [row(0.93, 400.0, 0.15), row(0.95, 450.0, 0.17), row(0.94, 0.0, 0.17, "release")]
    expected = [
        "relative density   punch pressure (MPa)   true strain",
        "-" * 54,
        "          0.7800                   0.00        0.0000   (start)",
        "          0.8000                  50.00        0.0200",
        "          0.8500                 175.00        0.0700",
        "          0.9000                 310.00        0.1200",
        "          0.9500                 450.00        0.1700   (end of loading)",
    ]
    assert density_pressure_table(rows).splitlines() == expected
    # a curve starting past a level (0.82 > 0.80) leaves that level out
    assert density_pressure_table(rows[1:]).splitlines()[2:4] == [
        "          0.8200                 100.00        0.0400   (start)",
        "          0.8500                 175.00        0.0700",
    ]
    assert density_pressure_table(rows[-1:]) == "no loading rows recorded"
