"""Figures: every analysis figure and ``mpfem plot`` produce non-empty PNG files."""

import argparse

import numpy as np
import pytest
from analysis_twin import lattice_snapshot

import packings
from mpfem import plots
from mpfem.analysis import (
    contact_network,
    energy_budget,
    line_profile,
    particle_statistics,
)
from mpfem.cli_plot import FIGURES, add_plot_parser, run_plot
from mpfem.fits import HECKEL, fit_history
from mpfem.results import HISTORY_COLUMNS, FieldSnapshot
from mpfem.results.files import FileRecorder

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    data = path.read_bytes()
    return len(data) > 1000 and data[:8] == PNG


def _history(n=8):
    """Rows following Heckel ln(1/(1-rho)) = 0.01 P + 1.2 exactly, with energy columns."""
    rows = []
    for k, p in enumerate(np.linspace(0.0, 140.0, n)):
        row = {c: 0.0 for c in HISTORY_COLUMNS}
        rho = 1.0 - np.exp(-(0.01 * p + 1.2))
        row.update(
            step=k,
            time_s=float(k),
            stage="load",
            relative_density=rho,
            punch_pressure_MPa=p,
            cavity_height_mm=4.0 * (1.0 - np.exp(-1.2)) / rho,
            true_strain=np.log(rho / (1.0 - np.exp(-1.2))),
            internal_energy=2.0 * k,
            external_work=2.0 * k + 0.1 * k,
            friction_dissipation=0.1 * k,
        )
        rows.append(row)
    return rows


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A 2 x 2 lattice run: history, packing and three snapshots squeezed vertically."""
    folder = tmp_path_factory.mktemp("run")
    _, mesh, packing = lattice_snapshot(rows=2, columns=2)
    packings.save(packing, folder / "packing.json")
    recorder = FileRecorder(folder)
    rows = _history()
    for row in rows:
        recorder.record(row)
    for k in (0, 4, 7):
        scale = rows[k]["cavity_height_mm"] / 4.0
        nodes = mesh.nodes * [1.0, scale]
        recorder.snapshot(
            FieldSnapshot(
                k,
                float(k),
                nodes,
                mesh.elements,
                point_data={"displacement": nodes - mesh.nodes},
                cell_data={
                    "von_mises": np.linspace(0, 10 * k, mesh.n_elements),
                    "equivalent_plastic_strain": np.zeros(mesh.n_elements),
                    "pressure": np.full(mesh.n_elements, 5.0 * k),
                    "body_id": mesh.element_body,
                    "material_id": mesh.element_material,
                },
            )
        )
    recorder.finish({})
    return folder


def test_figure_functions_write_pngs(tmp_path):
    """Each figure function writes a non-empty PNG (signature and > 1 kB)."""
    snapshot, _, _ = lattice_snapshot(
        rows=2, columns=2, von_mises=np.linspace(0, 50, 192), pressure=np.full(192, 10.0)
    )
    rows = _history()
    plots.plot_density_strain([rows, rows], tmp_path / "strain.png", ["a", "b"])
    plots.plot_fit(fit_history(rows, HECKEL), tmp_path / "fit.png", "a")
    plots.plot_field_snapshot(snapshot, tmp_path / "vm.png")
    plots.plot_coordination_histograms(
        [np.array([2, 3, 4]), np.array([4, 4, 5])], tmp_path / "cn.png", ["ρ = 0.7", "ρ = 0.9"]
    )
    plots.plot_particle_statistics(particle_statistics(snapshot), tmp_path / "stress.png")
    plots.plot_force_chains(snapshot, contact_network(snapshot), tmp_path / "chains.png")
    plots.plot_energy_budget(energy_budget(rows), tmp_path / "energy.png")
    profile = line_profile(snapshot, 0, (1.0, 0.0))
    plots.plot_line_profiles([profile], tmp_path / "profile.png", ["x"])
    names = ("strain", "fit", "vm", "cn", "stress", "chains", "energy", "profile")
    for name in names:
        assert _is_png(tmp_path / f"{name}.png"), name


def test_plot_command_draws_every_figure(run_folder, tmp_path, capsys):
    """``mpfem plot RUN RUN --labels a,b --law heckel`` writes every figure kind as PNGs and
    prints their paths; rho-p and rho-strain are one file for both runs."""
    parser = argparse.ArgumentParser()
    add_plot_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "figures"
    args = parser.parse_args(
        [
            "plot",
            str(run_folder),
            str(run_folder),
            "--labels",
            "a,b",
            "-o",
            str(out),
            "--law",
            "heckel",
        ]
    )
    run_plot(args)
    printed = capsys.readouterr().out.split()
    written = sorted(out.glob("*.png"))
    assert sorted(str(p) for p in written) == sorted(printed)
    assert all(_is_png(p) for p in written)
    kinds = {p.name.split("-")[0] for p in written}
    assert kinds == {"rho", "fit", "contours", "cn", "stress", "chains", "energy"}
    assert (out / "rho-p.png").exists() and (out / "rho-strain.png").exists()
    # peak pressure snapshot and last snapshot are the same (index 2): one contour per run
    assert len(list(out.glob("contours-a-*.png"))) == 1
    assert set(FIGURES) >= {"rho-p", "contours"}


def test_plot_command_pressure_choice_and_bad_names(run_folder, tmp_path):
    """--pressures picks the snapshots nearest each pressure (60 MPa -> snapshot 1); an unknown
    figure name is refused by the parser."""
    parser = argparse.ArgumentParser()
    add_plot_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "f"
    args = parser.parse_args(
        ["plot", str(run_folder), "-o", str(out), "--what", "contours", "--pressures", "0,60"]
    )
    run_plot(args)
    assert sorted(p.name for p in out.glob("*.png")) == [
        f"contours-{run_folder.name}-00000.png",
        f"contours-{run_folder.name}-00001.png",
    ]
    with pytest.raises(SystemExit):
        parser.parse_args(["plot", str(run_folder), "--what", "nonsense"])
