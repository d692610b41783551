"""Packing model and its JSON file: derived quantities, validation, round trip."""

import json

import numpy as np
import pytest

import packings
from packings import Die, Packing, PackingError, io, lattice


def _two_discs(gap=0.0, **kw):
    """Two discs of radius 1 side by side on the floor of a 4 x 2 die, ``gap`` mm apart."""
    return Packing(
        die=Die(width=4.0 + gap, height=2.0),
        centres=[[1.0, 1.0], [3.0 + gap, 1.0]],
        radii=[1.0, 1.0],
        material=["a", "b"],
        **kw,
    )


def test_relative_density_of_two_discs():
    """rho = 2 pi r^2 / (W H) (formula, round-off)."""
    assert _two_discs().relative_density() == pytest.approx(2 * np.pi / 8.0, rel=1e-15)


def test_coordination_counts_walls():
    """Two touching discs in a fitted die: each touches its partner, floor, top and one wall."""
    p = _two_discs()
    assert p.coordination_numbers().tolist() == [4, 4]
    assert p.coordination_numbers(walls=False).tolist() == [1, 1]
    separated = _two_discs(gap=0.1)
    assert separated.coordination_numbers(walls=False).tolist() == [0, 0]


def test_size_statistics_and_mass_fraction():
    """Mass fraction: (rho_a / (rho_a + rho_b)) for equal discs (formula, round-off)."""
    p = _two_discs()
    assert p.size_statistics()["D50"] == pytest.approx(2.0)
    fractions = p.mass_fractions({"a": 2.70, "b": 7.87})
    assert fractions["a"] == pytest.approx(2.70 / (2.70 + 7.87), rel=1e-14)
    with pytest.raises(PackingError, match="no density given for material"):
        p.mass_fractions({"a": 1.0})


def test_json_round_trip_is_exact(tmp_path):
    """save -> load returns the same numbers bit for bit (JSON floats are shortest repr)."""
    p = lattice.hcp(20, 2.0)
    path = tmp_path / "h.json"
    packings.save(p, path)
    q = packings.load(path)
    assert np.array_equal(p.centres, q.centres)
    assert np.array_equal(p.radii, q.radii)
    assert q.die == p.die and q.meta == p.meta
    assert io.dumps(q) == path.read_text()
    data = json.loads(path.read_text())
    assert data["schema"] == "mpfem.packing/1" and data["units"] == "mm"
    assert set(data["particles"]) == {"x", "y", "radius", "material"}


def test_3d_round_trip(tmp_path):
    """The model is dimension-generic: a 3D packing (z vertical) saves and loads."""
    p = Packing(
        die=Die(width=2.0, height=2.0, depth=2.0),
        centres=[[1.0, 1.0, 1.0]],
        radii=[1.0],
        material=["a"],
    )
    assert p.relative_density() == pytest.approx(4 / 3 * np.pi / 8)
    packings.save(p, tmp_path / "s.json")
    data = json.loads((tmp_path / "s.json").read_text())
    assert "z" in data["particles"] and data["die"]["depth"] == 2.0
    assert packings.load(tmp_path / "s.json").dim == 3


def _document(**changes):
    data = io.to_dict(_two_discs())
    for path, value in changes.items():
        target = data
        keys = path.split(".")
        for key in keys[:-1]:
            target = target[key]
        if value is KeyError:
            del target[keys[-1]]
        else:
            target[keys[-1]] = value
    return data


@pytest.mark.parametrize(
    "changes,message",
    [
        ({"particles.x": [1.0, 2.5]}, r"particles 0 and 1 overlap by 0.5 mm \(50.00%"),
        ({"particles.x": [1.0, 3.5]}, "particle 1 .* outside the die: it crosses the right wall"),
        ({"particles.y": [0.5, 1.0]}, "particle 0 .* crosses the bottom punch"),
        ({"particles.radius": [1.0, -1.0]}, "particle 1 has non-positive radius"),
        ({"particles.radius": [1.0, 0.0]}, "particle 1 has non-positive radius"),
        ({"schema": "other/2"}, "unknown packing schema 'other/2'"),
        ({"die": KeyError}, "misses the key 'die'"),
        ({"die.height": KeyError}, "misses the key 'die.height'"),
        ({"particles.radius": KeyError}, "misses the key 'particles.radius'"),
        ({"particles.material": KeyError}, "misses the key 'particles.material'"),
        ({"particles.y": [1.0, float("nan")]}, "'particles.y' of particle 1 is not finite"),
        ({"die.width": float("inf")}, "'die.width' must be a finite number"),
        ({"die.width": -4.0}, "die width must be a positive"),
        ({"particles.x": [1.0]}, "'particles.x' has 1 entries, 'radius' has 2"),
        ({"dim": 4}, "'dim' must be 2 or 3"),
        ({"units": "m"}, "packing units must be 'mm'"),
    ],
)
def test_refused_inputs(changes, message):
    """Every invalid packing document is refused with a message naming the problem."""
    with pytest.raises(PackingError, match=message):
        io.from_dict(_document(**changes))


def test_small_overlap_is_accepted():
    """An overlap below 1% of the smaller radius (DEM settling residue) is accepted."""
    p = _two_discs(gap=-0.009)
    p.validate()
    with pytest.raises(PackingError, match="overlap"):
        _two_discs(gap=-0.011).validate()


def test_load_reports_file_problems(tmp_path):
    """Unreadable and non-JSON files are named in the error."""
    with pytest.raises(PackingError, match="cannot read packing file"):
        packings.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(PackingError, match="bad.json is not valid JSON"):
        packings.load(bad)
    bad.write_text(json.dumps(_document(**{"particles.x": [1.0, 2.5]})))
    with pytest.raises(PackingError, match="bad.json: particles 0 and 1 overlap"):
        packings.load(bad)


def test_atomic_write_keeps_old_file_on_failure(tmp_path, monkeypatch):
    """A write that fails before the rename keeps the previous file intact and leaves no temp."""
    target = tmp_path / "p.json"
    packings.save(_two_discs(), target)
    before = target.read_bytes()

    def failing_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(io.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        packings.save(lattice.hcp(20, 2.0), target)
    assert target.read_bytes() == before
    assert [f.name for f in tmp_path.iterdir()] == ["p.json"]


def test_atomic_write_gives_the_permissions_of_a_plain_open(tmp_path):
    """An atomically written file gets the mode a plain open() would give it (0666 less the
    umask), not the temporary file's private 0600: run outputs stay readable by a group."""
    plain = tmp_path / "plain.txt"
    plain.write_bytes(b"x")
    atomic = tmp_path / "atomic.txt"
    io.atomic_write_bytes(atomic, b"x")
    assert atomic.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777
