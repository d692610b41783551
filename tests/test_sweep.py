"""``mpfem sweep``: sweep files, run ids, Dask runs with a cache, failures, generated packings.

Every compaction here is 2x2 tetragonal Cu discs (d = 2 mm), fineness 4, implicit, pressed to
rho = 0.85 without release (about 0.3 s a run once numba's cache is warm); the Dask runs spawn
worker processes, which costs about two seconds a sweep.
"""

import csv
import dataclasses
import json
import shutil
import subprocess
import sys

import pytest
from cu_material import CU_MATERIAL

import packings
from mpfem.cli import main
from mpfem.compaction import run_scene
from mpfem.results.files import FileRecorder, read_history
from mpfem.scene import load_scene
from mpfem.sweep import (
    SweepError,
    SweepSpec,
    format_table,
    load_sweep,
    parse_sweep,
    plan_runs,
    run_id,
    run_sweep,
)
from mpfem.sweep.generate import generate_packing, recipe_options
from mpfem.sweep.table import DENSITY_LEVELS, draw_figures, level_pressures

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

SCENE = (
    """
[packing]
file = "p.json"
"""
    + CU_MATERIAL
    + """[contact]
friction = 0.2
wall_friction = 0.0
[mesh]
fineness = 4
[loading]
target_density = 0.85
punch_speed = 1.0
unload = false
[solver]
kind = "implicit"
max_increment = 0.2
"""
)

SWEEP = """
[sweep]
scene = "base.toml"
workers = 2
[vary]
"contact.friction" = [0.1, 0.2]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder with the base scene (base.toml), its packing (p.json) and a sweep file."""
    path = tmp_path_factory.mktemp("sweep")
    packings.save(packings.tetragonal(n=4, diameter=2.0, material="Cu"), path / "p.json")
    (path / "base.toml").write_text(SCENE)
    (path / "sweep.toml").write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def friction_sweep(folder):
    """The two-friction grid sweep, run once with two workers: (output folder, results)."""
    output = folder / "out"
    results = run_sweep(load_sweep(folder / "sweep.toml"), output, progress=None)
    return output, results


def base_scene_data(folder):
    """The base scene's TOML data."""
    return tomllib.loads((folder / "base.toml").read_text())


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_grid_sweep_runs_both_and_summary_matches(friction_sweep):
    """Both frictions complete in their own run folders; each summary.csv row equals its run's
    summary.json (exact: repr-written floats read back) and its pressure at rho = 0.85 is the
    last loading row's (the run stops at the target 0.85 exactly, to rounding, so the
    interpolation weight is 1; 1e-12 relative covers the subtraction in the weight)."""
    output, results = friction_sweep
    assert [r.parameters for r in results] == [
        {"contact.friction": 0.1},
        {"contact.friction": 0.2},
    ]
    assert [(r.status, r.cached, r.error) for r in results] == [("completed", False, None)] * 2
    rows = _csv(output / "summary.csv")
    assert [row["id"] for row in rows] == [r.id for r in results]
    for row, result in zip(rows, results, strict=True):
        summary = json.loads((result.folder / "summary.json").read_text())
        assert row["contact.friction"] == repr(result.parameters["contact.friction"])
        assert row["status"] == "completed" and row["cached"] == "false" and row["error"] == ""
        assert float(row["final_relative_density"]) == summary["final"]["relative_density"]
        assert float(row["peak_punch_pressure_MPa"]) == summary["peak"]["punch_pressure_MPa"]
        assert (
            float(row["initial_relative_density"]) == (summary["model"]["initial_relative_density"])
        )
        assert int(row["steps"]) == summary["statistics"]["steps"]
        assert float(row["wall_time_s"]) == summary["statistics"]["wall_time_s"]
        last = read_history(result.folder / "history.csv")[-1]
        assert float(row["punch_pressure_MPa_at_rho_0.85"]) == pytest.approx(
            last["punch_pressure_MPa"], rel=1e-12
        )
        assert row["punch_pressure_MPa_at_rho_0.90"] == ""  # never reached
        assert 0.0 < float(row["doublelog_r_squared"]) <= 1.0
        scene = load_scene(result.folder / "scene.toml")
        assert scene.contact.friction == result.parameters["contact.friction"]
    assert (output / "density_pressure.png").stat().st_size > 0


def test_rerun_is_cached_and_leaves_runs_alone(folder, friction_sweep):
    """A second sweep into the same folder marks both runs cached and rewrites neither run's
    history.csv (its modification time, in ns, is unchanged); summary.csv says cached."""
    output, first = friction_sweep
    before = [(r.folder / "history.csv").stat().st_mtime_ns for r in first]
    again = run_sweep(load_sweep(folder / "sweep.toml"), output, progress=None)
    assert [(r.id, r.status, r.cached) for r in again] == [(r.id, "completed", True) for r in first]
    assert [(r.folder / "history.csv").stat().st_mtime_ns for r in again] == before
    assert [row["cached"] for row in _csv(output / "summary.csv")] == ["true", "true"]


def test_cli_records_a_failed_run_and_goes_on(folder, tmp_path, capfd):
    """Through ``mpfem sweep``: friction -1 is recorded failed with the scene's message naming
    friction (summary.csv, error.txt), the other run completes, the command exits 0 and says
    how many failed; progress lines from the worker carry the run id, on the terminal and,
    timestamped, in the --log file."""
    sweep = tmp_path / "bad.toml"
    sweep.write_text(
        SWEEP.replace("[0.1, 0.2]", "[0.3, -1.0]").replace('"base.toml"', f'"{folder}/base.toml"')
    )
    output = tmp_path / "out"
    log = tmp_path / "sweep.log"
    assert main(["sweep", str(sweep), "-o", str(output), "--workers", "1", "--log", str(log)]) == 0
    out = capfd.readouterr().out
    rows = _csv(output / "summary.csv")
    assert [row["status"] for row in rows] == ["completed", "failed"]
    assert "[contact] friction must be >= 0.0, got -1.0" in rows[1]["error"]
    error = (output / "runs" / rows[1]["id"] / "error.txt").read_text()
    assert error.strip() == rows[1]["error"]
    assert f"[{rows[0]['id']}]    load   0.0%  step" in out
    logged = log.read_text()
    assert f"  [{rows[0]['id']}]    load   0.0%  step" in logged
    assert f"[{rows[1]['id']}] failed" in logged
    assert "2 runs, 1 failed" in out


def test_retry_failed_reruns_only_the_failed(folder, tmp_path):
    """A failed run is skipped on a rerun (cached, same message) and run again with
    retry_failed (not cached, failing again the same way); completed runs stay cached."""
    spec = SweepSpec(
        scene=base_scene_data(folder),
        base=folder,
        vary={"contact.friction": [0.2, -1.0]},
        workers=1,
    )
    output = tmp_path / "out"
    first = run_sweep(spec, output, progress=None)
    again = run_sweep(spec, output, progress=None)
    assert [(r.status, r.cached) for r in again] == [("completed", True), ("failed", True)]
    assert again[1].error == first[1].error and "friction" in first[1].error
    retried = run_sweep(dataclasses.replace(spec, retry_failed=True), output, progress=None)
    assert [(r.status, r.cached) for r in retried] == [("completed", True), ("failed", False)]


def test_interrupted_run_resumes_to_the_same_history(folder, friction_sweep, tmp_path):
    """A run folder holding a checkpoint at step 4 but no summary (as a crash leaves it) is
    resumed, not restarted (a marked row before the checkpoint survives): it completes and its
    history equals the uninterrupted run's row for row (same densities and pressures to 1e-12
    relative: the resumed solver repeats the same arithmetic from the checkpointed state)."""
    _, results = friction_sweep
    complete = results[1]  # friction 0.2
    spec = SweepSpec(
        scene=base_scene_data(folder), base=folder, vary={"contact.friction": [0.2]}, workers=1
    )
    (run,) = plan_runs(spec)
    assert run.id == complete.id
    crashed = tmp_path / "out" / "runs" / run.id
    crashed.mkdir(parents=True)
    shutil.copyfile(complete.folder / "scene.toml", crashed / "scene.toml")
    shutil.copyfile(complete.folder / "packing.json", crashed / "packing.json")
    stopped = tmp_path / "stopped.toml"
    text = SCENE.replace('kind = "implicit"', 'kind = "implicit"\nmax_steps = 4')
    stopped.write_text(text.replace('"p.json"', f'"{crashed}/packing.json"'))
    scene = load_scene(stopped)
    assert run_scene(scene, FileRecorder(crashed), progress=None)["status"] == "max_steps"
    (crashed / "summary.json").unlink()
    # mark the rows before the checkpoint: a resumed run keeps them, a restarted one would not
    history = (crashed / "history.csv").read_text().splitlines()
    header = history[0].split(",")
    first = history[1].split(",")
    first[header.index("wall_time_s")] = "-1.0"
    history[1] = ",".join(first)
    (crashed / "history.csv").write_text("\n".join(history) + "\n")
    (result,) = run_sweep(spec, tmp_path / "out", progress=None)
    assert (result.status, result.cached) == ("completed", False)
    resumed = read_history(crashed / "history.csv")
    assert resumed[0]["wall_time_s"] == -1.0
    assert result.summary["statistics"]["steps"] == complete.summary["statistics"]["steps"]
    reference = read_history(complete.folder / "history.csv")
    assert [r["step"] for r in resumed] == [r["step"] for r in reference]
    for a, b in zip(resumed, reference, strict=True):
        assert a["relative_density"] == pytest.approx(b["relative_density"], rel=1e-12)
        assert a["punch_pressure_MPa"] == pytest.approx(b["punch_pressure_MPa"], rel=1e-12)


def test_generate_zip_sweep_builds_the_packings_of_mpfem_pack(folder, tmp_path):
    """[generate] with kind and n zipped: the runs get a tetragonal 4-disc and an hcp 5-disc
    packing, byte-identical to what ``mpfem pack`` writes for the same options, and both
    compactions complete."""
    spec = SweepSpec(
        scene=base_scene_data(folder),
        base=folder,
        generate={"kind": "tetragonal", "n": 4, "diameter": 2.0, "material": "Cu"},
        vary={"generate.kind": ["tetragonal", "hcp"], "generate.n": [4, 5]},
        mode="zip",
        workers=2,
    )
    results = run_sweep(spec, tmp_path / "out", progress=None)
    assert [r.status for r in results] == ["completed", "completed"]
    for result, kind, n in zip(results, ("tetragonal", "hcp"), (4, 5), strict=True):
        reference = tmp_path / f"{kind}.json"
        command = ["pack", kind, "--n", str(n), "--diameter", "2.0", "--material", "Cu"]
        assert main([*command, "-o", str(reference)]) == 0
        written = (result.folder / "packing.json").read_bytes()
        assert written == reference.read_bytes()
        assert packings.load(result.folder / "packing.json").n_particles == n


def test_generated_random_packings_differ_by_seed(tmp_path):
    """generate.seed gives different random depositions (positions differ by more than 1e-6
    mm somewhere), each byte-identical to ``mpfem pack random`` with that seed."""
    files = []
    for seed in (1, 2):
        generate = {"kind": "random", "n": 6, "diameter": 1.0, "seed": seed, "material": "Cu"}
        target = tmp_path / f"sweep{seed}.json"
        generate_packing(generate, target, say=lambda line: None)
        reference = tmp_path / f"pack{seed}.json"
        command = ["pack", "random", "--n", "6", "--diameter", "1.0", "--material", "Cu"]
        assert main([*command, "--seed", str(seed), "-o", str(reference)]) == 0
        assert target.read_bytes() == reference.read_bytes()
        files.append(packings.load(target))
    assert abs(files[0].centres - files[1].centres).max() > 1e-6


def test_generate_values_build_what_the_command_builds(tmp_path, capsys):
    """TOML values (an integer diameter, a float count, a list, tables, true and false flags,
    dashed names) build the packing the command builds from the same options as text, byte for
    byte (independent front end: argparse's text parsing), and the run is told the command's
    report. The generate dict becomes the recipe's keyword options (kind dropped, d-min as
    d_min)."""
    generate = {
        "kind": "random",
        "n": 6.0,
        "bimodal": [1, 2.0, 0.5],
        "seed": 3,
        "vibrate": True,
        "duration": 0.2,
        "during-fill": False,
        "wall-friction": 0,
        "mix": {"soft": 0.25, "hard": 0.75},
        "density": {"soft": 2.7, "hard": 7.87},
    }
    assert recipe_options(generate) == {
        "n": 6.0,
        "bimodal": [1, 2.0, 0.5],
        "seed": 3,
        "vibrate": True,
        "duration": 0.2,
        "during_fill": False,
        "wall_friction": 0,
        "mix": {"soft": 0.25, "hard": 0.75},
        "density": {"soft": 2.7, "hard": 7.87},
    }
    lines = []
    generate_packing(generate, tmp_path / "sweep.json", say=lines.append)
    command = (
        "pack random --n 6 --bimodal 1,2,0.5 --seed 3 --vibrate --duration 0.2 --wall-friction 0 "
        "--mix soft=0.25,hard=0.75 --density soft=2.7,hard=7.87"
    )
    assert main([*command.split(), "-o", str(tmp_path / "pack.json")]) == 0
    assert (tmp_path / "sweep.json").read_bytes() == (tmp_path / "pack.json").read_bytes()
    printed = capsys.readouterr().out.splitlines()
    assert lines[:-1] == printed[:-1] and lines[0].startswith("realised mass fractions: ")
    assert lines[-1] == f"packing written to {tmp_path / 'sweep.json'}"
    with pytest.raises(ValueError, match="during_fill must be true or false, got 'no'"):
        generate_packing({**generate, "during-fill": "no"}, tmp_path / "x.json", lines.append)
    assert not (tmp_path / "x.json").exists()


def test_sweep_generates_without_the_command_line(tmp_path):
    """The library never imports the command line: in a fresh interpreter, planning a sweep
    with [generate] and generating a run's packing (mpfem.sweep, its runs module included)
    leave every mpfem.cli* module unimported, and the packing is written."""
    script = f"""
import sys
import mpfem.sweep.runs
from mpfem.sweep.generate import check_generate_options, generate_packing
generate = {{"kind": "hcp", "n": 5, "diameter": 2.0, "material": "Cu"}}
check_generate_options(generate)
generate_packing(generate, {str(tmp_path / "p.json")!r}, say=lambda line: None)
loaded = sorted(m for m in sys.modules if m == "mpfem.cli" or m.startswith("mpfem.cli_"))
print("cli modules:", loaded)
"""
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    assert "cli modules: []" in result.stdout
    assert packings.load(tmp_path / "p.json").n_particles == 5


def test_run_ids(folder, tmp_path):
    """Equal scenes give equal ids (whatever the packing file is called and in whatever order
    the keys come); a different friction, packing or generate dict gives a different id."""
    data = base_scene_data(folder)
    packing = (folder / "p.json").read_bytes()
    shutil.copyfile(folder / "p.json", tmp_path / "renamed.json")
    renamed = {**data, "packing": {"file": "renamed.json"}}
    a = plan_runs(SweepSpec(scene=data, base=folder, vary={"contact.friction": [0.1, 0.2]}))
    b = plan_runs(SweepSpec(scene=renamed, base=tmp_path, vary={"contact.friction": [0.2]}))
    assert b[0].id == a[1].id and a[0].id != a[1].id
    assert len(a[0].id) == 12 and int(a[0].id, 16) >= 0
    reordered = dict(reversed(list(data.items())))
    assert run_id(reordered, packing, None) == run_id(data, packing, None)
    assert run_id(data, packing + b" ", None) != run_id(data, packing, None)
    generated = run_id(data, None, {"kind": "hcp", "n": 5})
    assert generated != run_id(data, None, {"kind": "hcp", "n": 6})


def test_sweep_file_defaults_and_dotted_keys(folder):
    """[sweep] defaults (grid, 2 workers, local, no retry); unquoted TOML dotted keys in [vary]
    mean the same as quoted ones; the scene path is taken from the sweep file's folder."""
    text = (
        "[sweep]\nscene = 'base.toml'\n[vary]\ncontact.friction = [0.1]\nmaterials.Cu.C = [400.0]\n"
    )
    spec = parse_sweep(text, base=folder)
    assert spec.vary == {"contact.friction": [0.1], "materials.Cu.C": [400.0]}
    assert (spec.mode, spec.workers, spec.scheduler, spec.retry_failed) == ("grid", 2, "", False)
    assert spec.base == folder and spec.scene == base_scene_data(folder)
    (run,) = plan_runs(spec)
    assert run.scene["materials"]["Cu"]["C"] == 400.0 and run.scene["contact"]["friction"] == 0.1
    assert run.scene["packing"] == {"file": "packing.json"}
    assert run.packing == (folder / "p.json").read_bytes()


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ("[sweep]\nscene = 'base.toml'\nworkerz = 2\n", "unknown key(s) 'workerz' in [sweep]"),
        ("[sweep]\nscene = 'base.toml'\n[varry]\n", "unknown key(s) 'varry' in the sweep file"),
        ("[sweep]\nscene = 'base.toml'\n[vary]\n'contact.frction' = [0.1]\n", "'frction'"),
        ("[sweep]\nscene = 'base.toml'\n[vary]\n'foo.bar' = [1]\n", "'foo' is not a scene table"),
        ("[sweep]\nscene = 'base.toml'\n[vary]\n'contact.friction' = []\n", "non-empty list"),
        ("[sweep]\nscene = 'base.toml'\n[vary]\n'materials.Fe.C' = [1.0]\n", "LABEL"),
        ("[sweep]\nscene = 'base.toml'\n[vary]\n'generate.seed' = [1]\n", "needs a [generate]"),
        ("[sweep]\nscene = 'base.toml'\nmode = 'zap'\n", "mode must be 'grid' or 'zip'"),
        (
            "[sweep]\nscene = 'base.toml'\nmode = 'zip'\n[vary]\n"
            "'contact.friction' = [0.1, 0.2]\n'mesh.fineness' = [4]\n",
            "equal length; got contact.friction: 2, mesh.fineness: 1",
        ),
    ],
)
def test_sweep_errors(folder, sweep, message):
    """Structural problems of a sweep file are a SweepError naming them, before any run."""
    with pytest.raises(SweepError) as error:
        parse_sweep(sweep, base=folder)
    assert message in str(error.value)


def test_plan_errors(folder):
    """Problems found while expanding the runs: an option the recipe (`mpfem pack`) does not
    know, an unknown generator, and two runs with the same scene."""
    data = base_scene_data(folder)
    generate = {"kind": "tetragonal", "n": 4, "diameter": 2.0}
    with pytest.raises(SweepError, match="option.s. seed not understood by the tetragonal recipe"):
        plan_runs(
            SweepSpec(scene=data, base=folder, generate=generate, vary={"generate.seed": [1]})
        )
    with pytest.raises(SweepError, match="kind must be one of tetragonal, hcp, honeycomb, random"):
        plan_runs(SweepSpec(scene=data, base=folder, generate={**generate, "kind": "cubic"}))
    with pytest.raises(SweepError, match="are the same scene"):
        plan_runs(SweepSpec(scene=data, base=folder, vary={"contact.friction": [0.1, 0.1]}))


def test_cli_sweep_error_is_one_line(folder, tmp_path, capsys):
    """A SweepError through the command: exit 2, one line naming the file and the problem."""
    bad = tmp_path / "bad.toml"
    bad.write_text(f"[sweep]\nscene = '{folder}/base.toml'\n[vary]\n'foo.bar' = [1]\n")
    assert main(["sweep", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "'foo' is not a scene table" in err


def test_scheduler_without_distributed(folder, tmp_path, monkeypatch):
    """A scheduler address without dask.distributed installed is a SweepError saying what to
    install (the import is made to fail whether or not the package is present)."""
    monkeypatch.setitem(sys.modules, "distributed", None)
    spec = SweepSpec(
        scene=base_scene_data(folder),
        base=folder,
        vary={"contact.friction": [0.25]},
        scheduler="tcp://127.0.0.1:8786",
    )
    with pytest.raises(SweepError, match=r"mpfem\[cluster\]"):
        run_sweep(spec, tmp_path / "out", progress=None)


def test_level_pressures():
    """summary.csv's pressures at DENSITY_LEVELS (0.85, 0.90, 0.95): linear between loading
    rows (exact for points on a line, to 1e-12), the end point counted within 1e-9, None when
    never reached or when loading starts above."""
    assert DENSITY_LEVELS == (0.85, 0.90, 0.95)
    rows = [
        {"relative_density": 0.80, "punch_pressure_MPa": 100.0},
        {"relative_density": 0.90, "punch_pressure_MPa": 300.0},
        {"relative_density": 0.95 - 1e-12, "punch_pressure_MPa": 500.0},
    ]
    p085, p090, p095 = level_pressures(rows)
    assert p085 == pytest.approx(200.0, rel=1e-12)
    assert p090 == 300.0 and p095 == 500.0
    assert level_pressures(rows[:2])[2] is None
    assert level_pressures(rows[1:])[0] is None
    assert level_pressures([]) == [None, None, None]


def test_format_table_lists_failures():
    """The printed table has a row per run and a line per failure with its message."""
    row = {"id": "abc", "contact.friction": -1.0, "status": "failed", "cached": False}
    row |= {"error": "SceneError: friction must be >= 0.0"}
    row |= {k: None for k in ("initial_relative_density", "final_relative_density")}
    row |= {k: None for k in ("peak_punch_pressure_MPa", "doublelog_r_squared")}
    row |= {f"punch_pressure_MPa_at_rho_{v}": None for v in ("0.85", "0.90", "0.95")}
    row |= {"wall_time_s": None, "steps": None}
    text = format_table([row], ["contact.friction"])
    assert "[abc] failed: SceneError: friction must be >= 0.0" in text
    assert text.splitlines()[2].split()[:4] == ["abc", "-1", "failed", "false"]


def test_cluster_scheduler(folder, tmp_path):
    """With a scheduler address the runs go to that dask.distributed cluster (an in-process
    LocalCluster here; skipped without the optional ``cluster`` extra): the run completes and
    summary.csv records it."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        spec = SweepSpec(
            scene=base_scene_data(folder),
            base=folder,
            vary={"contact.friction": [0.15]},
            scheduler=cluster.scheduler_address,
        )
        (result,) = run_sweep(spec, tmp_path / "out", progress=None)
    assert (result.status, result.cached) == ("completed", False)
    assert [row["status"] for row in _csv(tmp_path / "out" / "summary.csv")] == ["completed"]


def test_figures_per_numeric_parameter(friction_sweep, tmp_path):
    """draw_figures draws rho-P of the completed runs and P(rho = 0.90) against each numeric
    vary key with a value there (pressures given here; the tiny runs stop at 0.85), and no
    pressure figure for a key with text values."""
    _, results = friction_sweep
    results = [
        dataclasses.replace(r, parameters={**r.parameters, "solver.kind": "implicit"})
        for r in results
    ]
    rows = [{"punch_pressure_MPa_at_rho_0.90": p} for p in (300.0, 320.0)]
    vary = {"contact.friction": [0.1, 0.2], "solver.kind": ["implicit"]}
    lines = []
    draw_figures(results, rows, vary, tmp_path, lines.append)
    assert (tmp_path / "density_pressure.png").stat().st_size > 0
    assert (tmp_path / "pressure_vs_contact.friction.png").stat().st_size > 0
    assert not (tmp_path / "pressure_vs_solver.kind.png").exists()
    assert lines == []
