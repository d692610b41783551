"""The loading driver (mpfem.compaction.driver) with a toy stepper, independently of the FE code.

The "compact" is an elastic-perfectly-plastic spring along the punch axis: punch force
F = k (d - s) while the punch travel d exceeds the permanent set s, zero after; s grows so that
F never exceeds the yield force F_y. With k = 4 N/mm, F_y = 0.5 N, punch speed 1 mm/s, steps of
1/32 s and a target travel of 1/4 mm every time and travel is a binary fraction, so the stage
ends the driver decides can be predicted exactly by hand: the loading ends at step 8 (d = 1/4,
s = 1/8, F = F_y), a hold of 1/16 s takes steps 9 and 10, the release reaches d = s = 1/8 (F = 0)
at step 14. The expected values below are that arithmetic, compared exactly (==): any other
stage rule (one step early or late, a wrong stage start or peak) changes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
import pytest

from mpfem.compaction import CompactionError, LoadingProgram
from mpfem.compaction.bookkeeping import RunLog
from mpfem.compaction.driver import Stage, Step, StepFailure, drive, record_start
from mpfem.compaction.state import SolverState
from mpfem.element import QUAD4
from mpfem.results import MemoryRecorder

STIFFNESS, YIELD_FORCE, DT = 4.0, 0.5, 1.0 / 32.0
NODES = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
TOP = NODES[:, -1] == 1.0
MESH = SimpleNamespace(
    nodes=NODES,
    elements=np.array([[0, 1, 2, 3]]),
    element_body=np.array([0]),
    element_material=np.array([0]),
    n_nodes=4,
)
# a unit square "die" of width 1 mm: pressure = force, relative density = 1 / height
MODEL = SimpleNamespace(
    mesh=MESH,
    element=QUAD4,
    width=1.0,
    punch_area=1.0,
    initial_height=1.0,
    solid_area=1.0,
    disc_area=1.0,
)


def _program(**changes) -> LoadingProgram:
    program = LoadingProgram(
        initial_height=1.0,
        speed=1.0,
        curve_times=np.zeros(0),
        curve_displacements=np.zeros(0),
        target_displacement=0.25,
        target_pressure=np.inf,
        hold_time=1.0 / 16.0,
        unload=True,
    )
    return replace(program, **changes)


@dataclass(frozen=True)
class SpringForces:
    """The punch forces of the spring (the PunchForces protocol)."""

    top_force: float
    bottom_force: float
    wall_force: float = 0.0
    wall_friction_force: float = 0.0
    max_penetration_fraction: float = 0.0


@dataclass
class SpringStepper:
    """Moves the punch by the programme, steps of DT cut to land on a stage's end time.

    The permanent set s is kept in ``state.plastic_strain`` (so checkpoints carry it). The
    bottom punch feels the spring ``lag`` mm longer (a compact that unloads later at the
    bottom: it keeps a release with ``release_bottom_fraction`` going after the top lets go).
    ``fail_at`` makes that step fail; ``done_fails`` makes the end of the loading fail.
    """

    max_steps: int = 0
    release_bottom_fraction: float | None = None
    lag: float = 0.0
    fail_at: int = 0
    done_fails: bool = False
    record_stride: int = 1
    penetration_warning: float = 0.1
    penetration_remedy: str = "soften the spring"
    entered: list[str] = field(default_factory=list)

    def initial_state(self) -> SolverState:
        material = (np.zeros((1, 4)), np.zeros(1))
        return SolverState.at_rest(NODES, 0, material, np.zeros((1, 4)), time_step=DT)

    def begin(self, state, program, log) -> None:
        pass

    def advance(self, state: SolverState, stage: Stage, log) -> Step:
        if state.step + 1 == self.fail_at:
            raise StepFailure("the spring broke", state.shallow_copy())
        dt = min(state.time_step, stage.end_time - state.time)
        time = state.time + dt
        travel = stage.travel(time)
        permanent = max(state.plastic_strain[0], travel - YIELD_FORCE / STIFFNESS)
        top = STIFFNESS * max(travel - permanent, 0.0)
        bottom = STIFFNESS * max(travel - permanent + self.lag, 0.0)
        nodes = NODES.copy()
        nodes[TOP, -1] -= max(travel, permanent)
        state.nodes, state.plastic_strain = nodes, np.array([permanent])
        state.time, state.travel, state.top_force = time, travel, top
        state.step += 1
        return Step(SpringForces(top, bottom), stage.reached(time, travel), 0, dt)

    def stage_changed(self, state) -> None:
        self.entered.append(state.stage)

    def monitor(self, state, log) -> None:
        pass

    def stage_done(self, state, finished, log) -> None:
        if self.done_fails and finished == "load":
            raise CompactionError("the loading ended badly")

    def summary(self, state, log) -> dict:
        return {}


def _log(recorder, checkpoint_every=1e9, fields_every=1000, record_every=1) -> RunLog:
    return RunLog(MODEL, recorder, None, record_every, fields_every, checkpoint_every)


def _start(stepper, recorder, **log_options):
    log = _log(recorder, **log_options)
    state = stepper.initial_state()
    record_start(log, state, SpringForces(0.0, 0.0))
    return log, state


def _run(stepper, program=None, **log_options):
    recorder = MemoryRecorder()
    log, state = _start(stepper, recorder, **log_options)
    state, status = drive(stepper, program or _program(), log, state)
    return recorder, log, state, status


def _stages(recorder):
    return [(row["step"], row["stage"]) for row in recorder.rows]


def test_load_hold_release_end_where_the_arithmetic_says():
    """Loading ends at the target travel (step 8, d = 1/4: the peak), the hold lasts exactly
    hold_time (steps 9-10, t = 1/4 ... 5/16 s, the punch at 1/4 mm), the release ends on the
    first step with no punch force (step 14, d = s = 1/8 mm); each row carries the stage it was
    taken in, the stepper is told of each new stage, the final checkpoint is written."""
    stepper = SpringStepper()
    recorder, log, state, status = _run(stepper)
    assert status == "completed" and state.stage == "done"
    expected = [(0, "load")] + [(k, "load") for k in range(1, 9)]
    expected += [(9, "hold"), (10, "hold")] + [(k, "release") for k in range(11, 15)]
    assert _stages(recorder) == expected
    travel = recorder.column("punch_displacement_mm")
    assert travel[8] == 0.25 and state.peak_travel == 0.25
    assert list(travel[8:11]) == [0.25, 0.25, 0.25]
    time = recorder.column("time_s")
    assert time[10] - time[8] == 1.0 / 16.0
    assert travel[-1] == 0.125 and recorder.rows[-1]["punch_pressure_MPa"] == 0.0
    assert recorder.rows[-2]["punch_pressure_MPa"] > 0.0
    assert log.stats.peak_pressure == YIELD_FORCE and log.stats.peak_step == 4  # yield, d = 1/8
    assert log.stats.peak_compact_height == 0.75
    assert stepper.entered == ["hold", "release", "done"]
    assert [snapshot.step for snapshot in recorder.snapshots] == [0, 8, 14]
    assert len(recorder.checkpoints) == 1 and int(recorder.checkpoints[0]["step"]) == 14


def test_target_pressure_ends_the_loading_at_the_first_step_that_reaches_it():
    """A pressure target of 0.4 MPa (F = 4 d, reached between d = 3/32 and 1/8) ends the
    loading at step 4 (d = 1/8, F = 0.5), before the target travel; no hold, no release."""
    program = _program(target_pressure=0.4, hold_time=0.0, unload=False)
    recorder, _, state, status = _run(SpringStepper(), program)
    assert status == "completed" and state.stage == "done"
    assert _stages(recorder)[-1] == (4, "load") and state.peak_travel == 0.125


def test_release_waits_for_the_bottom_punch_where_the_stepper_asks():
    """With release_bottom_fraction = 0.01 and a bottom that unloads 1/16 mm later, the release
    goes on after the top punch lets go (d = 1/8) until the bottom force is at most 1% of the
    peak force: d = 1/16, step 16."""
    stepper = SpringStepper(release_bottom_fraction=0.01, lag=1.0 / 16.0)
    recorder, log, _, _ = _run(stepper)
    assert _stages(recorder)[-1] == (16, "release")
    assert recorder.rows[-1]["punch_displacement_mm"] == 1.0 / 16.0
    assert (
        recorder.rows[-1]["bottom_pressure_MPa"] == 0.0 < recorder.rows[-2]["bottom_pressure_MPa"]
    )
    assert log.warnings == []


def test_punch_back_home_before_the_force_vanishes_ends_the_release_with_a_warning():
    """A bottom that never unloads (lag 1 mm) ends the release when the punch is back at
    d = 0 (step 18), with the warning that says so."""
    stepper = SpringStepper(release_bottom_fraction=0.01, lag=1.0)
    recorder, log, _, status = _run(stepper)
    assert status == "completed" and _stages(recorder)[-1] == (18, "release")
    assert recorder.rows[-1]["punch_displacement_mm"] == 0.0
    assert log.warnings == ["the punch went back to its initial position before the force vanished"]


@pytest.mark.parametrize("stop", [3, 8, 9, 11])
def test_max_steps_and_resume_give_the_rows_of_the_run_left_alone(stop):
    """A run stopped by max_steps (in the loading, at its last step, in the hold, in the
    release) and resumed from its checkpoint (state and log counters) records exactly the rows
    the run left alone records after that step, wall time aside, and ends in the same state."""
    whole, _, whole_state, _ = _run(SpringStepper())
    first, _, _, status = _run(SpringStepper(max_steps=stop))
    assert status == "max_steps"
    checkpoint = first.checkpoints[-1]
    assert int(checkpoint["step"]) == stop
    resumed = MemoryRecorder()
    log = _log(resumed)
    log.restore(checkpoint)
    state, status = drive(SpringStepper(), _program(), log, SolverState.from_checkpoint(checkpoint))
    assert status == "completed"

    def comparable(rows):
        return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]

    assert comparable(first.rows + resumed.rows) == comparable(whole.rows)
    assert state.step == whole_state.step and state.travel == whole_state.travel
    assert log.stats.peak_step == 4 and log.stats.steps == whole_state.step


def test_records_and_checkpoints_follow_their_intervals():
    """record_every = 3 records every third step and every stage end (steps 3, 6, 8, 9, 10,
    12, 14); checkpoint_every = 0 checkpoints at each of those rows and once more at the end;
    fields_every = 2 adds a periodic snapshot at every second recorded row, the start row
    counted (steps 3 and 10; the rows of 8 and 14 are due too, and take the peak load and end
    snapshots; step 0 has the start snapshot)."""
    recorder, _, _, _ = _run(SpringStepper(), record_every=3, checkpoint_every=0.0, fields_every=2)
    steps = [row["step"] for row in recorder.rows]
    assert steps == [0, 3, 6, 8, 9, 10, 12, 14]
    assert [int(c["step"]) for c in recorder.checkpoints] == [*steps[1:], 14]
    assert [snapshot.step for snapshot in recorder.snapshots] == [0, 3, 8, 10, 14]


def test_a_failed_step_checkpoints_the_state_before_it():
    """A StepFailure at step 5 reaches the caller with its message after a checkpoint of the
    state the stepper names (step 4); the rows stop at step 4."""
    recorder = MemoryRecorder()
    log, state = _start(SpringStepper(fail_at=5), recorder)
    with pytest.raises(CompactionError, match="the spring broke"):
        drive(SpringStepper(fail_at=5), _program(), log, state)
    assert int(recorder.checkpoints[-1]["step"]) == 4
    assert recorder.rows[-1]["step"] == 4


def test_a_failure_at_the_end_of_a_stage_checkpoints_the_recorded_state():
    """A CompactionError of stage_done after the loading comes after the row and the peak
    snapshot of step 8, and after a checkpoint of that state."""
    recorder = MemoryRecorder()
    stepper = SpringStepper(done_fails=True)
    log, state = _start(stepper, recorder)
    with pytest.raises(CompactionError, match="ended badly"):
        drive(stepper, _program(), log, state)
    assert recorder.rows[-1]["step"] == 8 == recorder.snapshots[-1].step
    assert int(recorder.checkpoints[-1]["step"]) == 8
