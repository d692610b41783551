"""``mpfem run`` never loses or mixes a user's files: validation before any write, a marker on
the folders mpfem made, one writer per folder (a lock), atomic replacement, checked resumes."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

import packings

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from mpfem.cli import main
from mpfem.results.files import read_history
from mpfem.results.folder import INPUTS
from tests.cu_material import CU_MATERIAL

SCENE = (
    """
[packing]
file = "p.json"
"""
    + CU_MATERIAL
    + """[contact]
friction = 0.2
[mesh]
fineness = 6
[loading]
target_density = 0.85
punch_speed = 1.0
[solver]
kind = "implicit"
max_increment = 0.2
[output]
fields_every = 4
"""
)

BAD_SCENES = {
    "negative E": SCENE.replace("E = 120000.0", "E = -120000.0"),
    "missing packing file": SCENE.replace('file = "p.json"', 'file = "missing.json"'),
    "unknown material label": SCENE.replace("[materials.Cu]", "[materials.Fe]"),
    "bad solver option": SCENE.replace("max_increment = 0.2", "max_incremnt = 0.2"),
}

HOLD_LOCK = """
import fcntl, os, sys
fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o644)
fcntl.flock(fd, fcntl.LOCK_EX)
os.ftruncate(fd, 0)
os.write(fd, str(os.getpid()).encode())
print("locked", flush=True)
if sys.argv[2] == "die":
    os.kill(os.getpid(), 9)
sys.stdin.read()
"""


def _tree(folder):
    """{relative path: sha256} of every file below ``folder``."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            out[os.path.relpath(path, folder)] = hashlib.sha256(open(path, "rb").read()).hexdigest()
    return out


def _write_inputs(folder, scene=SCENE):
    folder.mkdir(parents=True, exist_ok=True)
    packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), folder / "p.json")
    (folder / "scene.toml").write_text(scene)
    return folder / "scene.toml"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished tiny run made by ``mpfem run`` (copied by the tests that change it)."""
    base = tmp_path_factory.mktemp("finished")
    scene = _write_inputs(base / "inputs")
    assert main(["run", str(scene), "-o", str(base / "run"), "--quiet"]) == 0
    return base / "run"


@pytest.fixture
def old_run(finished, tmp_path):
    """A copy of the finished run in ``tmp_path/runs/old``, and the inputs to run again."""
    runs = tmp_path / "runs"
    runs.mkdir()
    shutil.copytree(finished, runs / "old")
    scene = _write_inputs(tmp_path / "inputs", SCENE.replace("friction = 0.2", "friction = 0.1"))
    return runs / "old", scene


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mpfem: error: "), err
    return err


def test_run_writes_a_marker_with_the_input_hashes(finished):
    """The run folder holds .mpfem-run (JSON) whose sha256 of scene.toml and packing.json match
    the files, and the lock file .mpfem-lock naming the PID that wrote the run."""
    marker = json.loads((finished / ".mpfem-run").read_text())
    for name in ("scene.toml", "packing.json"):
        assert marker["inputs"][name] == hashlib.sha256((finished / name).read_bytes()).hexdigest()
    assert marker["format"] == 1
    assert (finished / ".mpfem-lock").read_text().strip() == str(os.getpid())


@pytest.mark.parametrize("problem", sorted(BAD_SCENES))
def test_a_bad_scene_never_touches_the_earlier_run(old_run, tmp_path, capsys, problem):
    """--overwrite with an invalid scene is refused on one line (exit 2) before anything is
    written: every file of the earlier run is byte for byte as it was, nothing is added beside
    it, and without --overwrite a new folder is not even created."""
    old, _ = old_run
    bad = tmp_path / "inputs" / "bad.toml"
    bad.write_text(BAD_SCENES[problem])
    before = _tree(old)
    assert main(["run", str(bad), "-o", str(old), "--overwrite"]) == 2
    _one_line_error(capsys)
    assert _tree(old) == before
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]
    assert main(["run", str(bad), "-o", str(tmp_path / "new" / "out")]) == 2
    _one_line_error(capsys)
    assert not (tmp_path / "new").exists()


def test_overwrite_replaces_an_earlier_run(old_run, capsys):
    """--overwrite of an mpfem run folder, holding the temporary files interrupted writes
    leave, leaves the new run in its place (its scene, marker hashes of the new inputs, a
    completed summary, none of the temporary files) and nothing beside it."""
    old, scene = old_run
    leftovers = [".history.csv.k2j3.tmp", ".density_pressure.png.tmp.png"]
    leftovers += ["fields/.snapshot_00009.vtu.tmp", "..mpfem-run.x1.tmp"]
    for name in leftovers:
        (old / name).write_text("partial")
    assert main(["run", str(scene), "-o", str(old), "--overwrite", "--quiet"]) == 0
    assert (old / "scene.toml").read_text() == scene.read_text()
    marker = json.loads((old / ".mpfem-run").read_text())
    assert marker["inputs"]["scene.toml"] == hashlib.sha256(scene.read_bytes()).hexdigest()
    assert json.loads((old / "summary.json").read_text())["status"] == "completed"
    assert not any((old / name).exists() for name in leftovers)
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]


def test_interrupt_before_the_first_checkpoint_keeps_the_earlier_run(old_run, monkeypatch):
    """Ctrl-C after the new run's model is built and its first row recorded, but before its
    first checkpoint: exit 130, the earlier run is byte for byte intact, no temporary folder
    is left beside it."""
    import mpfem.compaction.run as run_module

    def interrupted(stepper, program, log, state):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "drive", interrupted)
    old, scene = old_run
    before = _tree(old)
    assert main(["run", str(scene), "-o", str(old), "--overwrite", "--quiet"]) == 130
    assert _tree(old) == before
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]


def test_interrupt_after_the_first_checkpoint_leaves_a_resumable_new_run(old_run, monkeypatch):
    """A new run interrupted after its first checkpoint has replaced the earlier run (no
    folder lost, none left beside it) and ``--resume`` finishes it (exit 0, completed)."""
    import mpfem.compaction.run as run_module

    def checkpoint_then_interrupt(stepper, program, log, state):
        log.checkpoint(state.to_checkpoint())
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "drive", checkpoint_then_interrupt)
    old, scene = old_run
    assert main(["run", str(scene), "-o", str(old), "--overwrite", "--quiet"]) == 130
    assert (old / "scene.toml").read_text() == scene.read_text()
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]
    monkeypatch.undo()
    assert main(["run", "--resume", str(old), "--quiet"]) == 0
    assert json.loads((old / "summary.json").read_text())["status"] == "completed"


@pytest.mark.parametrize("case", ["working directory", "holds the scene", "no marker", "foreign"])
def test_overwrite_removes_only_folders_mpfem_made(finished, tmp_path, monkeypatch, capsys, case):
    """--overwrite refuses, naming why, the working directory, a folder holding the scene (or
    packing) file, a folder without the .mpfem-run marker and an mpfem run folder holding a
    file mpfem did not write; every file stays as it was."""
    inputs = tmp_path / "inputs"
    scene = _write_inputs(inputs)
    if case == "working directory":
        (inputs / "notes.txt").write_text("my notes")
        monkeypatch.chdir(inputs)
        target, scene, reason = inputs, "scene.toml", "working directory"
        args = ["run", "scene.toml", "-o", ".", "--overwrite"]
    else:
        target = tmp_path / "target"
        shutil.copytree(finished, target)
        if case == "holds the scene":
            packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), target / "p.json")
            scene, reason = target / "scene.toml", "holds the scene file"
        elif case == "no marker":
            (target / ".mpfem-run").unlink(missing_ok=True)
            reason = "no .mpfem-run marker"
        else:
            (target / "fields" / "my_figure.svg").write_text("<svg/>")
            reason = "my_figure.svg"
        args = ["run", str(scene), "-o", str(target), "--overwrite"]
    before = _tree(target)
    assert main(args) == 2
    assert reason in _one_line_error(capsys)
    assert _tree(target) == before


def _hold_lock(path, mode="hold"):
    holder = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(HOLD_LOCK), str(path), mode],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "locked"
    return holder


def test_one_writer_per_folder(old_run, capsys):
    """While another process holds the folder's lock, --resume and --overwrite into it are
    refused on one line naming that process's PID and the folder stays as it was; once the
    holder has ended, --resume goes ahead (exit 0)."""
    old, scene = old_run
    before = _tree(old)
    holder = _hold_lock(old / ".mpfem-lock")
    try:
        assert main(["run", "--resume", str(old), "--quiet"]) == 2
        err = _one_line_error(capsys)
        assert f"in use by process {holder.pid}" in err
        assert main(["run", str(scene), "-o", str(old), "--overwrite", "--quiet"]) == 2
        assert f"in use by process {holder.pid}" in _one_line_error(capsys)
        before.pop(".mpfem-lock")
        after = _tree(old)
        after.pop(".mpfem-lock")
        assert after == before
    finally:
        holder.communicate("")
    assert main(["run", "--resume", str(old), "--quiet"]) == 0


def test_a_stale_lock_does_not_block(old_run):
    """A lock file whose holder was killed (kill -9 while holding it) does not block --resume."""
    old, _ = old_run
    holder = _hold_lock(old / ".mpfem-lock", "die")
    holder.wait()
    assert holder.returncode == -9
    assert (old / ".mpfem-lock").read_text() == str(holder.pid)
    assert main(["run", "--resume", str(old), "--quiet"]) == 0


@pytest.mark.parametrize("name", ["scene.toml", "packing.json"])
def test_resume_refuses_edited_inputs(old_run, capsys, name):
    """--resume after the folder's scene.toml or packing.json was edited is refused on one
    line that names the changed file and says to start a new run."""
    old, _ = old_run
    path = old / name
    path.write_text(path.read_text().replace("448.0", "100.0") + "\n")
    assert main(["run", "--resume", str(old), "--quiet"]) == 2
    err = _one_line_error(capsys)
    assert f"{path} changed" in err and "new run" in err


def test_sweeps_and_studies_remove_only_run_folders(tmp_path):
    """A sweep's run and a study's case whose folder holds a user's files without the marker
    refuse to replace it (the sweep records the run failed with the reason; the study raises
    FolderError): every file stays as it was."""
    from mpfem.results.folder import FolderError
    from mpfem.sweep import SweepSpec, plan_runs
    from mpfem.sweep.runs import execute_run
    from studies.common import run_case

    scene = _write_inputs(tmp_path / "inputs")
    spec = SweepSpec(
        scene=tomllib.loads(scene.read_text()),
        base=scene.parent,
        vary={"contact.friction": [0.1]},
        workers=1,
    )
    (run,) = plan_runs(spec)
    user = tmp_path / "user"
    user.mkdir()
    (user / "thesis.tex").write_text("years of work")
    before = _tree(user)
    result = execute_run(run, str(user), False, None)
    assert result.status == "failed" and "no .mpfem-run marker" in result.error
    assert _tree(user) == before
    packing = packings.load(tmp_path / "inputs" / "p.json")
    with pytest.raises(FolderError, match="no .mpfem-run marker"):
        run_case(user, SCENE.replace('"p.json"', '"packing.json"'), packing, progress=None)
    assert _tree(user) == before


def test_a_sweep_replaces_an_earlier_run_as_mpfem_run_does(old_run, tmp_path, monkeypatch):
    """A sweep's run into a folder an earlier ``mpfem run`` left opens it as the command does
    (open_run_folder): Ctrl-C before the new run's first checkpoint leaves the earlier run byte
    for byte, with nothing beside it; after its first checkpoint the new run has replaced it
    and resumes to completed; a run failing before its first checkpoint (a bad scene) replaces
    it with its own scene and error.txt, the record of the failure (the sweep's rule)."""
    import mpfem.compaction.run as run_module
    from mpfem.sweep import SweepSpec, plan_runs
    from mpfem.sweep.runs import execute_run

    old, scene = old_run

    def planned(friction):
        spec = SweepSpec(
            scene=tomllib.loads(scene.read_text()),
            base=scene.parent,
            vary={"contact.friction": [friction]},
            workers=1,
        )
        return plan_runs(spec)[0]

    def interrupted(stepper, program, log, state):
        raise KeyboardInterrupt

    def checkpoint_then_interrupt(stepper, program, log, state):
        log.checkpoint(state.to_checkpoint())
        raise KeyboardInterrupt

    run = planned(0.3)
    before = _tree(old)
    monkeypatch.setattr(run_module, "drive", interrupted)
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, str(old), False, None)
    assert _tree(old) == before
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]

    monkeypatch.setattr(run_module, "drive", checkpoint_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, str(old), False, None)
    assert tomllib.loads((old / "scene.toml").read_text())["contact"]["friction"] == 0.3
    assert not (old / "summary.json").exists()
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]
    monkeypatch.undo()
    assert execute_run(run, str(old), True, None).status == "completed"

    failed = execute_run(planned(-1.0), str(old), False, None)
    assert failed.status == "failed" and "friction" in failed.error
    assert (old / "error.txt").read_text().strip() == failed.error
    assert tomllib.loads((old / "scene.toml").read_text())["contact"]["friction"] == -1.0
    assert not (old / "history.csv").exists()
    assert sorted(p.name for p in old.parent.iterdir()) == ["old"]


def test_open_run_folder_wants_sealed_inputs_and_cleans_up_a_failed_start(tmp_path):
    """open_run_folder refuses a recorder before the inputs are sealed and a seal without
    packing.json (FolderError naming it); a new run failing before its first save leaves no
    folder it made (keep_failed=False, mpfem run's rule) or keeps its files (keep_failed=True,
    the sweeps' and studies' rule: the folder records the failure)."""
    from mpfem.results.folder import FolderError
    from mpfem.results.run_folder import open_run_folder

    target = tmp_path / "new"
    with pytest.raises(RuntimeError, match="solver broke"):
        with open_run_folder(target) as run:
            with pytest.raises(FolderError, match="before the run"):
                run.recorder  # noqa: B018 (the property refuses)
            (run.folder / "scene.toml").write_text(SCENE)
            with pytest.raises(FolderError, match="no packing.json to seal"):
                run.seal()
            run.write_inputs(SCENE, b"{}")
            assert run.recorder.folder == target and not run.saved and not run.resumed
            raise RuntimeError("solver broke")
    assert not target.exists()
    with pytest.raises(RuntimeError, match="solver broke"):
        with open_run_folder(target, keep_failed=True) as run:
            run.write_inputs(SCENE, b"{}")
            raise RuntimeError("solver broke")
    kept = sorted(p.name for p in target.iterdir())
    assert kept == sorted([".mpfem-lock", ".mpfem-run", *INPUTS])


def test_two_runs_started_at_once_into_one_folder(tmp_path):
    """Two ``mpfem run --overwrite`` processes started together into one new folder: one runs
    (exit 0), the other is refused on one line (exit 2: the folder is in use, or not empty
    when it looked in between the other's mkdir and lock) instead of deleting or joining the
    first; the folder holds one run whose history has each step once."""
    scene = _write_inputs(tmp_path / "inputs")
    out = tmp_path / "out"
    command = [sys.executable, "-m", "mpfem.cli", "run", str(scene), "-o", str(out), "--quiet"]
    command.append("--overwrite")
    runs = [subprocess.Popen(command, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    errors = [run.communicate()[1] for run in runs]
    assert sorted(run.returncode for run in runs) == [0, 2], errors
    refusal = errors[[run.returncode for run in runs].index(2)]
    assert refusal.count("\n") == 1 and ("in use by process" in refusal or "not empty" in refusal)
    steps = [row["step"] for row in read_history(out / "history.csv")]
    assert steps == sorted(set(steps))
