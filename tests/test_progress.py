"""Progress of a run: stage fractions, throttled status lines, the bar and the log file."""

import io
import math

import numpy as np
import pytest

import packings
from mpfem.compaction import run_compaction
from mpfem.compaction.loading import LoadingProgram
from mpfem.progress import LineProgress, RunProgress, format_duration, stage_fraction
from mpfem.results.recorder import MemoryRecorder
from mpfem.scene import Scene
from tests.cu_material import cu_scene


def _scene(packing_file="p.json") -> Scene:
    """The Cu load-hold-release scene every test here runs (implicit, fineness 6)."""
    return cu_scene(
        packing_file,
        contact={"friction": 0.2},
        mesh={"fineness": 6},
        loading={
            "target_density": 0.85, "punch_speed": 1.0, "hold_time": 0.1, "unload": True,
        },
        solver={"kind": "implicit", "max_increment": 0.2},
    )  # fmt: skip


def _program(**loading) -> LoadingProgram:
    return LoadingProgram(
        initial_height=10.0,
        speed=2.0,
        curve_times=np.zeros(0),
        curve_displacements=np.zeros(0),
        target_displacement=loading.get("travel", 4.0),
        target_pressure=loading.get("pressure", math.inf),
        hold_time=loading.get("hold", 1.0),
        unload=True,
    )


def _row(stage: str, travel: float = 0.0, pressure: float = 0.0, time_s: float = 0.0) -> dict:
    return {
        "stage": stage,
        "step": 3,
        "punch_displacement_mm": travel,
        "punch_pressure_MPa": pressure,
        "time_s": time_s,
        "relative_density": 0.8,
    }


def test_stage_fraction_follows_the_loading_program():
    """The fraction of a stage is the definition of the module docstring, exactly: travel over
    target travel (1 mm of 4), the larger of that and P / P_target with a pressure target (50 of
    100 MPa beats 1 of 4 mm), time held over the hold time (the hold starts at the end of
    loading, 4 mm / 2 mm/s = 2 s: at 2.25 s a quarter of 1 s is held), none in release, and
    clipped to [0, 1]."""
    assert stage_fraction(_program(), _row("load", travel=1.0)) == pytest.approx(0.25)
    program = _program(pressure=100.0)
    assert stage_fraction(program, _row("load", travel=1.0, pressure=50.0)) == pytest.approx(0.5)
    assert stage_fraction(_program(), _row("hold", time_s=2.25)) == pytest.approx(0.25)
    assert stage_fraction(_program(), _row("release", travel=3.0)) is None
    assert stage_fraction(_program(), _row("load", travel=5.0)) == 1.0


def test_format_duration():
    """Durations read as seconds, minutes or hours; an unknown one as '?'."""
    assert format_duration(42.2) == "42 s"
    assert format_duration(185.0) == "3 min 05 s"
    assert format_duration(2 * 3600 + 7 * 60) == "2 h 07 min"
    assert format_duration(math.inf) == "?"


@pytest.fixture(scope="module")
def packing():
    return packings.tetragonal(n=1, diameter=2.0, material="Cu")


def test_a_run_writes_status_lines_not_a_line_per_step(packing):
    """A line writer (as sweeps hand over) gets a status line at each stage change and at the
    end of a stage, not one per recorded step: with an interval longer than the run, a
    load-hold-release run with many rows writes at most two lines per stage (a line per step
    before). The lines carry the stage and the percentage done (100% at the end of loading)."""
    lines: list[str] = []
    recorder = MemoryRecorder()
    sink = LineProgress(lines.append, interval=1e9)
    run_compaction(_scene(), packing, recorder, progress=sink)
    assert len(recorder.rows) > 10
    status = [line for line in lines if not line.startswith("warning")]
    assert len(status) <= 6
    assert [line.split()[0] for line in status][:1] == ["load"]
    assert any(line.split()[0] == "load" and "100.0%" in line for line in status)
    assert {line.split()[0] for line in status} == {"load", "hold", "release"}


def test_bar_on_a_terminal_and_log_file(packing, tmp_path):
    """On a terminal the progress is a bar refreshed in place (carriage returns, the bar reaches
    100.0% of loading); the log file gets timestamped status lines of every stage whatever the
    display mode, here 'quiet'."""

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    bar = RunProgress("auto", stream=terminal)
    assert bar.mode == "bar"
    try:
        run_compaction(_scene(), packing, MemoryRecorder(), progress=bar)
    finally:
        bar.close()
    shown = terminal.getvalue()
    assert "\r" in shown and "100.0%" in shown and "load" in shown

    log = tmp_path / "run.log"
    quiet_stream = io.StringIO()
    quiet = RunProgress("quiet", stream=quiet_stream, log_file=str(log), interval=0.0)
    try:
        run_compaction(_scene(), packing, MemoryRecorder(), progress=quiet)
    finally:
        quiet.close()
    assert quiet_stream.getvalue() == ""
    logged = log.read_text().splitlines()
    stages = {line.split()[2] for line in logged if "%" in line or " - " in line}
    assert {"load", "hold", "release"} <= stages
    assert all(line[:4].isdigit() for line in logged)


def test_unknown_mode_is_refused():
    """A mistyped mode is a clear error, not a silent default."""
    with pytest.raises(ValueError, match="progress mode"):
        RunProgress("verbose")


def test_command_line_quiet_with_a_log_file(packing, tmp_path, capsys):
    """``mpfem run --quiet --log FILE``: nothing but the table on the terminal, while the log
    file gets the plan and the status lines of every stage."""
    from mpfem.cli import main

    packings.save(packing, tmp_path / "p.json")
    (tmp_path / "scene.toml").write_text(_scene(tmp_path / "p.json").to_toml(base=tmp_path))
    log = tmp_path / "run.log"
    argv = ["run", str(tmp_path / "scene.toml"), "-o", str(tmp_path / "out")]
    assert main([*argv, "--quiet", "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert "relative density" in out and "plan:" not in out and "%" not in out
    logged = log.read_text()
    assert "plan:" in logged
    assert all(f" {stage} " in logged for stage in ("load", "hold", "release"))
