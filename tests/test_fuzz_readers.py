"""Property-based fuzzing (hypothesis) of the input readers: scene TOML, packing JSON, sweep TOML
and history CSV (with the fit's history loader).

Property, for arbitrary text, for valid documents with one value mutated (wrong types, NaN and
infinities, negative, huge, nested, missing or extra keys) and for every truncation of a valid
file: the reader returns a valid object or raises its documented ValueError subclass
(SceneError, PackingError, SweepError, HistoryError or FitError), never any other exception.
Each test also counts the outcomes and asserts that some inputs were refused, so a reader that
read everything (garbage included) fails it. Derandomized, so every run tries the same inputs.
"""

from __future__ import annotations

import collections
import copy
import datetime
import json
import math
import shutil
import sys
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import packings
from mpfem.fits import HECKEL, FitError, FitResult, fit_history
from mpfem.results.files import HistoryError, history_csv, read_history
from mpfem.results.recorder import HISTORY_COLUMNS
from mpfem.scene import Scene, SceneError, parse_scene
from mpfem.sweep import SweepError, SweepSpec, parse_sweep, plan_runs

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCENE_TEXT = (EXAMPLES / "cu_tetragonal16.toml").read_text()
PACKING_TEXT = packings.io.dumps(packings.tetragonal(4, 2.0, material="Cu"))
SWEEP_TEXT = """[sweep]
scene = "base.toml"
mode = "grid"
workers = 1

[generate]
kind = "tetragonal"
n = 4
diameter = 2.0
material = "Cu"

[vary]
"contact.friction" = [0.0, 0.1]
"generate.n" = [4, 9]
"""
FUZZ = settings(
    derandomize=True,
    deadline=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _history_text() -> str:
    rows = []
    for i in range(5):
        row = {column: 0.5 * i for column in HISTORY_COLUMNS}
        row |= {"step": i, "stage": "load" if i < 4 else "release", "iterations": 3}
        row |= {"relative_density": 0.7 + 0.05 * i, "punch_pressure_MPa": 20.0 * (i + 1)}
        rows.append(row)
    return history_csv(rows)


HISTORY_TEXT = _history_text()


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """A folder with the base scene of the sweep (base.toml) and its packing file."""
    path = tmp_path_factory.mktemp("fuzz")
    shutil.copyfile(EXAMPLES / "cu_tetragonal16.toml", path / "base.toml")
    shutil.copyfile(EXAMPLES / "cu_tetragonal16.json", path / "cu_tetragonal16.json")
    return path


# ---- the readers and their property ----------------------------------------------------------


def read_scene(text: str, folder: Path) -> str:
    """The scene reader: a Scene ("read") or a SceneError ("refused")."""
    try:
        scene = parse_scene(text, folder)
    except SceneError:
        return REFUSED
    assert isinstance(scene, Scene)
    return READ


def read_packing(text: str, folder: Path) -> str:
    """The packing reader, from text and from a file: a valid Packing or a PackingError, the
    same outcome from both ("read" or "refused")."""
    path = folder / "fuzz.json"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    outcomes = set()
    for read in (lambda: packings.io.loads(text), lambda: packings.load(path)):
        try:
            packing = read()
        except packings.PackingError:
            outcomes.add(REFUSED)
            continue
        assert isinstance(packing, packings.Packing)
        packing.validate()
        outcomes.add(READ)
    assert len(outcomes) == 1, outcomes
    return outcomes.pop()


def read_sweep(text: str, folder: Path) -> str:
    """The sweep reader and its expansion into runs: a SweepSpec and its runs ("read"), or
    SweepError ("refused")."""
    try:
        spec = parse_sweep(text, folder)
        assert isinstance(spec, SweepSpec)
        runs = plan_runs(spec)
    except SweepError:
        return REFUSED
    assert all(len(run.id) == 12 for run in runs)
    return READ


def read_history_file(text: str, folder: Path) -> str:
    """history.csv through read_history (rows or HistoryError) and the fit's loader (a FitResult,
    or HistoryError for the file, FitError for its data); "read" if the fit was made, else
    "refused"."""
    path = folder / "history.csv"
    path.write_bytes(text.encode("utf-8", errors="surrogatepass"))
    try:
        rows = read_history(path)
    except HistoryError:
        rows = None
    assert rows is None or all(isinstance(row, dict) for row in rows)
    try:
        assert isinstance(fit_history(path, HECKEL), FitResult)
    except (HistoryError, FitError):
        return REFUSED
    return READ


READ, REFUSED = "read", "refused"
READERS = {
    "scene": (read_scene, SCENE_TEXT),
    "packing": (read_packing, PACKING_TEXT),
    "sweep": (read_sweep, SWEEP_TEXT),
    "history": (read_history_file, HISTORY_TEXT),
}


# ---- arbitrary text and truncations ----------------------------------------------------------


@pytest.mark.parametrize("kind", sorted(READERS))
def test_valid_documents_are_read(kind, folder):
    """The unmutated documents are valid (so the mutations start from a readable file)."""
    if kind == "scene":
        assert isinstance(parse_scene(SCENE_TEXT, folder), Scene)
    elif kind == "packing":
        assert packings.io.loads(PACKING_TEXT).n_particles == 4
    elif kind == "sweep":
        assert len(plan_runs(parse_sweep(SWEEP_TEXT, folder))) == 4
    else:
        (folder / "valid.csv").write_text(HISTORY_TEXT)
        assert fit_history(folder / "valid.csv", HECKEL).n_used == 4


@pytest.mark.parametrize("kind", sorted(READERS))
def test_arbitrary_text(kind, folder):
    """Arbitrary text (any characters) and text built from the format's own characters."""
    read, valid = READERS[kind]
    alphabet = st.sampled_from([*sorted(set(valid)), "\x00", "\ufeff", "\\", '"'])

    outcomes = collections.Counter()

    @FUZZ
    @given(st.one_of(st.text(max_size=200), st.text(alphabet, max_size=300)))
    def check(text):
        outcomes[read(text, folder)] += 1

    check()
    # the property holds on every input (no other exception); most are refused, by name
    assert outcomes[REFUSED] > 0


@pytest.mark.parametrize("kind", sorted(READERS))
def test_every_truncation(kind, folder):
    """A valid file cut at every length (a crash while writing, a copy cut short)."""
    read, valid = READERS[kind]
    outcomes = collections.Counter(read(valid[:end], folder) for end in range(len(valid)))
    # the empty file and a cut inside the first table or line are refused
    assert read("", folder) == REFUSED and outcomes[REFUSED] > 0


# ---- valid documents with one value mutated ----------------------------------------------------

BAD_VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, -0.0, 1e308, -1e308, 5e-324]),
    st.sampled_from([0, -1, 2**63, 10**30, -(10**30), True, False]),
    st.sampled_from(["", "abc", "1.0", "nan", "Cu", "../x.json", "\x00"]),
    st.sampled_from([[], [[]], [1, [2]], [[1.0, 2.0]], ["a", 1], {}, {"a": 1}, {"": {}}]),
    st.sampled_from([datetime.date(2026, 1, 1), datetime.time(12, 0)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.text(max_size=8),
)


def _paths(document, prefix=()) -> list[tuple]:
    """Every key path of a nested dict/list document (tables and leaves)."""
    out = [prefix] if prefix else []
    if isinstance(document, dict):
        for key, value in document.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(document, list):
        for index, value in enumerate(document[:3]):
            out += _paths(value, (*prefix, index))
    return out


def _mutate(document, path: tuple, how: str, value):
    """A copy of ``document`` with the value at ``path`` replaced or deleted, or a key added."""
    out = copy.deepcopy(document)
    parent = out
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if how == "replace":
        parent[key] = value
    elif how == "delete":
        del parent[key]
    elif isinstance(parent, dict):
        parent[f"extra_{len(parent)}"] = value
    else:
        parent.append(value)
    return out


def _mutations(document) -> st.SearchStrategy:
    paths = _paths(document)
    return st.builds(
        _mutate,
        st.just(document),
        st.sampled_from(paths),
        st.sampled_from(["replace", "delete", "add"]),
        BAD_VALUES,
    )


def _toml_text(document) -> str | None:
    """The document as TOML, or None when TOML cannot hold it (a None, a mixed table)."""
    try:
        return tomli_w.dumps(document)
    except (TypeError, ValueError):
        return None


@pytest.mark.parametrize("kind", ["scene", "sweep"])
def test_mutated_toml_documents(kind, folder):
    """Scene and sweep files with one value replaced by a wrong type, NaN, inf, a negative or
    huge number, a nested list or table, a date; one key deleted; or one unknown key added."""
    read, valid = READERS[kind]

    outcomes = collections.Counter()

    @settings(FUZZ, report_multiple_bugs=False)
    @given(_mutations(tomllib.loads(valid)))
    def check(document):
        text = _toml_text(document)
        if text is not None:
            outcomes[read(text, folder)] += 1

    check()
    # a wrong type, NaN, a negative count or an unknown key is refused, not read
    assert outcomes[REFUSED] > 0


def test_mutated_packing_documents(folder):
    """Packing JSON with one value replaced (strings for numbers, nested lists, NaN literals,
    huge integers, null), one key deleted or one added."""
    values = st.one_of(BAD_VALUES.filter(lambda v: not isinstance(v, datetime.date)), st.none())

    @FUZZ
    @given(
        st.builds(
            _mutate,
            st.just(json.loads(PACKING_TEXT)),
            st.sampled_from(_paths(json.loads(PACKING_TEXT))),
            st.sampled_from(["replace", "delete", "add"]),
            values.filter(lambda v: not isinstance(v, datetime.time)),
        )
    )
    def check(document):
        outcomes[read_packing(json.dumps(document), folder)] += 1

    outcomes = collections.Counter()
    check()
    assert outcomes[REFUSED] > 0


def test_mutated_history_files(folder):
    """history.csv with one cell replaced (empty, NaN, text, quotes, separators, a line break),
    a cell dropped or added on one line, or a line duplicated."""
    lines = HISTORY_TEXT.splitlines(keepends=True)
    cells = st.one_of(
        st.sampled_from(["", "nan", "inf", "-inf", "abc", "1e400", '"', '"a,b"', ",", "\n", "0"]),
        st.text(max_size=6),
    )

    @FUZZ
    @given(
        st.integers(0, len(lines) - 1),
        st.integers(0, len(HISTORY_COLUMNS) + 1),
        st.sampled_from(["replace", "drop", "add", "duplicate"]),
        cells,
    )
    def check(line, column, how, cell):
        out = list(lines)
        parts = out[line].rstrip("\n").split(",")
        k = min(column, len(parts) - 1)
        if how == "replace":
            parts[k] = cell
        elif how == "drop":
            del parts[k]
        elif how == "add":
            parts.insert(k, cell)
        else:
            out.insert(line, out[line])
        if how != "duplicate":
            out[line] = ",".join(parts) + "\n"
        outcomes[read_history_file("".join(out), folder)] += 1

    outcomes = collections.Counter()
    check()
    # a duplicated line or an extra cell may still read; damaged numbers are refused
    assert outcomes[REFUSED] > 0 and outcomes[READ] > 0
