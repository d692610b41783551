"""Contacts and coordination numbers from the deformed geometry, and reading a run folder."""

import numpy as np
import pytest
from analysis_twin import lattice_snapshot

import packings
from mpfem.analysis import (
    AnalysisError,
    Snapshot,
    contact_network,
    default_gap_tolerance,
    read_run,
)
from mpfem.results import HISTORY_COLUMNS, FieldSnapshot
from mpfem.results.files import FileRecorder


def _moved(snapshot, mesh, shift):
    """The snapshot with body b translated by shift[b] (mm)."""
    nodes = snapshot.nodes + shift[mesh.node_body]
    return Snapshot(
        0.0,
        nodes,
        snapshot.quads,
        snapshot.element_body,
        snapshot.element_material,
        cell_data=snapshot.cell_data,
        point_data=snapshot.point_data,
        die_width=snapshot.die_width,
        cavity_height=snapshot.cavity_height,
    )


def test_tetragonal_lattice_coordination_is_four_with_walls():
    """4x4 square lattice, undeformed: every disc CN = 4 with walls (exact integers).

    Corner discs have 2 neighbours + 2 walls, edge discs 3 + 1, inner discs 4 + 0; there are
    2 x 4 x 3 = 24 neighbour pairs, all touching at a shared node position (gap 0 to round-off).
    """
    snapshot, _, _ = lattice_snapshot()
    contacts = contact_network(snapshot)
    assert np.all(contacts.coordination_numbers() == 4)
    walls = contacts.wall_contact.sum(axis=1).reshape(4, 4)  # rows bottom to top
    expected = np.array([[2, 1, 1, 2], [1, 0, 0, 1], [1, 0, 0, 1], [2, 1, 1, 2]])
    np.testing.assert_array_equal(walls, expected)
    np.testing.assert_array_equal(contacts.coordination_numbers(walls=False), 4 - expected.ravel())
    assert len(contacts.pairs) == 24 and np.max(contacts.gap) < 1e-12
    assert contacts.coordination_histogram() == {4: 16}


def test_gap_tolerance_separates_touching_from_apart():
    """Discs moved apart by a gap of 0.5 tol still touch; by 2 tol they do not (walls stay).

    The lattice is spread about its centre so that neighbour gaps are exactly the chosen gap;
    the outer discs then overlap the walls' planes, which still counts as wall contact.
    """
    snapshot, mesh, packing = lattice_snapshot()
    tol = default_gap_tolerance(snapshot)
    centre = packing.centres - 4.0
    for gap, pairs in ((0.5 * tol, 24), (2.0 * tol, 0)):
        spread = _moved(snapshot, mesh, centre * gap / 2.0)
        contacts = contact_network(spread, gap_tolerance=tol)
        assert len(contacts.pairs) == pairs
        assert contacts.wall_contact.sum() == 16


def test_overlapping_bodies_are_in_contact():
    """Two discs pushed into each other by 0.2 mm (> tolerance) are in contact with gap 0."""
    snapshot, mesh, _ = lattice_snapshot(rows=1, columns=2)
    shift = np.array([[0.1, 0.0], [-0.1, 0.0]])
    contacts = contact_network(_moved(snapshot, mesh, shift), gap_tolerance=0.01)
    assert contacts.pairs.tolist() == [[0, 1]] and contacts.gap[0] == 0.0


def test_contact_forces_from_nodal_field_and_load_carrying_cn():
    """Nodal contact forces: each vertical contact between rows r, r+1 carries r + 1 N/mm
    (set on the two touching nodes, opposite), horizontal contacts and side walls carry 0,
    punches 1 and 4 N/mm. Recovered forces equal these (1e-12); load-carrying CN is 2 for all.
    """
    snapshot, mesh, packing = lattice_snapshot()
    x = snapshot.nodes
    force = np.zeros((len(x), 3))
    rows = np.round((packing.centres[:, 1] - 1.0) / 2.0).astype(int)
    relative = x - packing.centres[mesh.node_body]
    up = np.isclose(relative[:, 1], 1.0)
    down = np.isclose(relative[:, 1], -1.0)
    row = rows[mesh.node_body]
    force[up & (row < 3), 1] = -(row[up & (row < 3)] + 1.0)
    force[down & (row > 0), 1] = row[down & (row > 0)]
    force[down & (row == 0), 1] = 1.0
    force[up & (row == 3), 1] = -4.0
    snap = Snapshot(
        0.0,
        x,
        snapshot.quads,
        snapshot.element_body,
        snapshot.element_material,
        point_data={"contact_force": force},
        die_width=8.0,
        cavity_height=8.0,
    )
    contacts = contact_network(snap)
    assert contacts.force_source == "contact_force"
    for (a, b), f in zip(contacts.pairs, contacts.force, strict=True):
        vertical = rows[a] != rows[b]
        expected = min(rows[a], rows[b]) + 1.0 if vertical else 0.0
        assert f == pytest.approx(expected, abs=1e-12)
    np.testing.assert_allclose(contacts.wall_force[rows == 0, 2], 1.0, atol=1e-12)
    np.testing.assert_allclose(contacts.wall_force[rows == 3, 3], 4.0, atol=1e-12)
    np.testing.assert_array_equal(contacts.coordination_numbers(load_carrying=True), 2)


def test_force_estimate_is_pressure_times_contact_length():
    """Without nodal forces, a uniform 50 MPa field gives force = 50 x contact length, where a
    point contact's length is one boundary segment 2 R sin(pi / 16) (16 segments at fineness 8);
    exact to round-off."""
    snapshot, _, _ = lattice_snapshot(pressure=np.full(768, 50.0))
    contacts = contact_network(snapshot)
    segment = 2.0 * 1.0 * np.sin(np.pi / 16)
    np.testing.assert_allclose(contacts.length, segment, rtol=1e-12)
    np.testing.assert_allclose(contacts.force, 50.0 * segment, rtol=1e-12)


def test_read_run_pairs_snapshots_with_history(tmp_path):
    """A folder written by FileRecorder reads back: fields equal (float round trip exact),
    cavity height and pressure from the history row of the snapshot's time, CN as in memory."""
    _, mesh, packing = lattice_snapshot(rows=2, columns=2)
    packings.save(packing, tmp_path / "packing.json")
    recorder = FileRecorder(tmp_path)
    von_mises = np.linspace(0.0, 100.0, mesh.n_elements)
    for step, (t, p, h) in enumerate(((0.0, 0.0, 4.0), (1.0, 120.0, 3.9), (2.0, 60.0, 3.95))):
        row = {k: 0.0 for k in HISTORY_COLUMNS}
        row.update(step=step, time_s=t, stage="load", punch_pressure_MPa=p, cavity_height_mm=h)
        recorder.record(row)
        recorder.snapshot(
            FieldSnapshot(
                step,
                t,
                mesh.nodes,
                mesh.elements,
                point_data={"displacement": np.zeros_like(mesh.nodes)},
                cell_data={
                    "von_mises": von_mises,
                    "body_id": mesh.element_body,
                    "material_id": mesh.element_material,
                },
            )
        )
    recorder.finish({})
    run = read_run(tmp_path)
    assert len(run.snapshot_files) == 3 and run.snapshot_near_pressure(100.0) == 1
    read = run.snapshot(1)
    assert read.cavity_height == 3.9 and read.punch_pressure == 120.0 and read.die_width == 4.0
    np.testing.assert_array_equal(read.cell_field("von_mises"), von_mises)
    np.testing.assert_array_equal(read.nodes, mesh.nodes)
    first = run.snapshot(0)
    np.testing.assert_array_equal(contact_network(first).coordination_numbers(), 4)


def test_bad_input_is_named():
    """Unknown die, negative tolerance and a missing field raise AnalysisError (a ValueError)."""
    snapshot, _, _ = lattice_snapshot(rows=1, columns=1)
    bare = Snapshot(
        0.0, snapshot.nodes, snapshot.quads, snapshot.element_body, snapshot.element_material
    )
    with pytest.raises(AnalysisError, match="die width"):
        contact_network(bare)
    with pytest.raises(AnalysisError, match="gap_tolerance"):
        contact_network(snapshot, gap_tolerance=-1.0)
    with pytest.raises(AnalysisError, match="von_mises"):
        snapshot.cell_field("von_mises")
    assert issubclass(AnalysisError, ValueError)


@pytest.mark.parametrize("fineness", [8, 20])
@pytest.mark.parametrize("generator", [packings.hcp, packings.honeycomb])
def test_mesh_coordination_equals_exact_disc_coordination(generator, fineness):
    """HCP and honeycomb lattices (contacts at 60 / 120 deg, between boundary nodes): CN from
    the meshed polygons equals Packing.coordination_numbers on the exact circles (independent
    implementation, walls counted), particle by particle (exact integers)."""
    from mpfem.mesh import mesh_packing

    packing = generator(n=20, diameter=1.0)
    mesh = mesh_packing(packing, fineness=fineness)
    snapshot = Snapshot(
        0.0,
        mesh.nodes,
        mesh.elements,
        mesh.element_body,
        mesh.element_material,
        die_width=packing.die.width,
        cavity_height=packing.die.height,
    )
    np.testing.assert_array_equal(
        contact_network(snapshot).coordination_numbers(), packing.coordination_numbers()
    )
