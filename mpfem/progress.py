"""Progress of a run: which stage, how far through it, how long it has left.

A run's :class:`mpfem.compaction.bookkeeping.RunLog` reports every recorded row to a *progress
sink* (:class:`ProgressSink`): ``update(row, fraction)`` after each recorded step, ``message``
for warnings and notes, ``close`` at the end. :func:`as_sink` turns what callers hand over into
one: None stays silent, a plain callable taking one line (``print``, a sweep's prefixed writer)
gets :class:`LineProgress`, which writes at most one status line every ``interval`` seconds (and
one at each stage change) instead of a line per step.

:class:`RunProgress` is what ``mpfem run`` uses: on a terminal a status bar refreshed in place
(tqdm) with the stage, its percentage, elapsed and remaining time, density and pressure;
elsewhere (a pipe, a batch job) status lines; ``quiet`` for none; and optionally every line and
message appended to a log file as well.

The fraction of a stage (:func:`stage_fraction`) is the punch travel over the target travel
while loading (with a pressure target the larger of that and the pressure over the target
pressure, since the travel to full density is only an upper bound), the elapsed hold time over
the hold time while holding, and unknown during release (it ends when the punch force vanishes,
which depends on the springback). The time left extrapolates the wall time spent in the stage so
far at its mean rate; with rearrangement or a growing contact count the real rate changes, so
it is an estimate, refreshed with every row.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from typing import IO, TYPE_CHECKING, Protocol

if TYPE_CHECKING:  # the solver's modules import this one
    from mpfem.compaction.loading import LoadingProgram

# seconds between two status lines of a line-based sink (log files, pipes, sweeps)
LINE_INTERVAL = 10.0
# status-bar resolution: the bar counts tenths of a percent
BAR_TOTAL = 1000


class ProgressSink(Protocol):
    """Where a run reports how far it is (see the module docstring)."""

    def update(self, row: dict, fraction: float | None) -> None:
        """A recorded history row and the fraction (0-1) of its stage done, None if unknown."""

    def message(self, text: str) -> None:
        """A warning or note, shown as its own line."""

    def close(self) -> None:
        """The run is over (or stopped): finish the display."""


def stage_fraction(program: LoadingProgram, row: dict) -> float | None:
    """Fraction (0-1) of the current stage of ``program`` done at history ``row``.

    Loading: punch travel / target travel (mm / mm), or with a target pressure the larger of that
    and punch pressure / target pressure (MPa / MPa); hold: time held / hold time (s / s, the
    hold starting at the end of loading); release and anything else: None.
    """
    stage = row.get("stage")
    if stage == "load":
        fraction = row["punch_displacement_mm"] / program.target_displacement
        if math.isfinite(program.target_pressure):
            fraction = max(fraction, row["punch_pressure_MPa"] / program.target_pressure)
    elif stage == "hold" and program.hold_time > 0.0:
        fraction = (row["time_s"] - program.load_end_time()) / program.hold_time
    else:
        return None
    if not math.isfinite(fraction):
        return None
    return min(max(fraction, 0.0), 1.0)


def format_duration(seconds: float) -> str:
    """A duration in s as short text: '42 s', '3 min 05 s', '2 h 07 min'."""
    if not math.isfinite(seconds):
        return "?"
    seconds = max(seconds, 0.0)
    if seconds < 60.0:
        return f"{seconds:.0f} s"
    minutes, secs = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class _StageClock:
    """Wall time and fraction at the first row of the current stage: the mean rate since then
    extrapolates the time left."""

    def __init__(self) -> None:
        self.stage: str | None = None
        self.wall0 = 0.0
        self.fraction0 = 0.0

    def enter(self, stage: str, fraction: float | None) -> bool:
        """Note the row's stage; True when it is a new stage."""
        if stage == self.stage:
            return False
        self.stage, self.wall0, self.fraction0 = stage, time.monotonic(), fraction or 0.0
        return True

    def time_left(self, fraction: float | None) -> float:
        """Estimated wall time (s) left in the stage, inf while there is no rate yet."""
        if fraction is None or fraction <= self.fraction0:
            return math.inf
        elapsed = time.monotonic() - self.wall0
        return elapsed * (1.0 - fraction) / (fraction - self.fraction0)


def status_text(row: dict, fraction: float | None, time_left: float | None = None) -> str:
    """One status line: stage, percentage, step, density, pressure and the time left."""
    done = f"{100.0 * fraction:5.1f}%" if fraction is not None else "     -"
    text = (
        f"{row.get('stage', '?'):>7} {done}  step {row['step']:7d}  "
        f"rho {row['relative_density']:.4f}  P {row['punch_pressure_MPa']:9.3f} MPa"
    )
    if (
        time_left is not None
        and math.isfinite(time_left)
        and fraction is not None
        and fraction < 1.0
    ):
        text += f"  left ~{format_duration(time_left)}"
    return text


class LineProgress:
    """Status lines to a callable taking one line: one at each stage change and at most one
    every ``interval`` s besides (the last row of a stage when the next begins is not lost: the
    line of the new stage follows it)."""

    def __init__(self, write: Callable[[str], None], interval: float = LINE_INTERVAL) -> None:
        self.write = write
        self.interval = interval
        self._clock = _StageClock()
        self._last = -math.inf

    def update(self, row: dict, fraction: float | None) -> None:
        """Write a status line if the stage changed or ``interval`` s have passed."""
        new_stage = self._clock.enter(str(row.get("stage")), fraction)
        now = time.monotonic()
        if new_stage or now - self._last >= self.interval or fraction == 1.0:
            self._last = now
            self.write(status_text(row, fraction, self._clock.time_left(fraction)))

    def message(self, text: str) -> None:
        """Write the message as it is."""
        self.write(text)

    def close(self) -> None:
        """Nothing to finish."""


class _Silent:
    def update(self, row: dict, fraction: float | None) -> None:
        pass

    def message(self, text: str) -> None:
        pass

    def close(self) -> None:
        pass


def _columns(stream: IO[str]) -> int:
    """Width of the terminal behind ``stream``, 100 where it reports none (0 x 0 ptys)."""
    try:
        columns = os.get_terminal_size(stream.fileno()).columns
    except (OSError, ValueError, AttributeError):
        columns = 0
    return columns if columns > 0 else 100


class _BarProgress:
    """A tqdm status bar per stage on a terminal; messages are written above it."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self._bar = None
        self._stage: str | None = None

    def update(self, row: dict, fraction: float | None) -> None:
        from tqdm import tqdm

        stage = str(row.get("stage"))
        if stage != self._stage:
            self.close()
            self._stage = stage
            known = fraction is not None
            self._bar = tqdm(
                total=BAR_TOTAL if known else None,
                desc=f"{stage:>7}",
                file=self.stream,
                leave=True,
                ncols=_columns(self.stream),
                bar_format=(
                    "{desc} {percentage:5.1f}%|{bar}| {elapsed}<{remaining}{postfix}"
                    if known
                    else "{desc} {n_fmt} rows {elapsed}{postfix}"
                ),
            )
        bar = self._bar
        bar.set_postfix_str(
            f"step {row['step']} rho {row['relative_density']:.4f} "
            f"P {row['punch_pressure_MPa']:.2f} MPa",
            refresh=False,
        )
        if fraction is None:
            bar.update(1)
        else:
            bar.update(max(round(fraction * BAR_TOTAL) - bar.n, 0))

    def message(self, text: str) -> None:
        from tqdm import tqdm

        tqdm.write(text, file=self.stream)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class RunProgress:
    """Progress of ``mpfem run`` (see the module docstring).

    Parameters
    ----------
    mode : "auto", "bar", "lines" or "quiet"
        "auto": a bar when ``stream`` is a terminal, lines otherwise; "quiet": nothing on
        ``stream`` (the log file, if any, still gets everything).
    stream : text stream
        Where the display goes (default sys.stdout).
    log_file : path, optional
        A file that every status line (at the line interval) and message is appended to, with
        the wall-clock time.
    interval : float
        Seconds between two status lines in line mode and in the log file.
    """

    def __init__(
        self,
        mode: str = "auto",
        *,
        stream: IO[str] | None = None,
        log_file: str | None = None,
        interval: float = LINE_INTERVAL,
    ) -> None:
        if mode not in ("auto", "bar", "lines", "quiet"):
            raise ValueError(f"progress mode must be auto, bar, lines or quiet, got {mode!r}")
        stream = stream if stream is not None else sys.stdout
        if mode == "auto":
            mode = "bar" if getattr(stream, "isatty", lambda: False)() else "lines"
        self.mode = mode
        self._sinks: list[ProgressSink] = []
        if mode == "bar":
            self._sinks.append(_BarProgress(stream))
        elif mode == "lines":
            self._sinks.append(LineProgress(lambda text: print(text, file=stream, flush=True)))
        if log_file is not None:
            self._sinks.append(LineProgress(LogLines(log_file, echo=False), interval))

    def update(self, row: dict, fraction: float | None) -> None:
        """Pass a recorded row on to the display and the log."""
        for sink in self._sinks:
            sink.update(row, fraction)

    def message(self, text: str) -> None:
        """Show a warning or note on the display and in the log."""
        for sink in self._sinks:
            sink.message(text)

    def __call__(self, text: str) -> None:
        """A RunProgress also serves where a line writer is expected."""
        self.message(text)

    def close(self) -> None:
        """Finish the bar."""
        for sink in self._sinks:
            sink.close()


class LogLines:
    """A line writer that appends each line, timestamped, to a file and optionally prints it.

    Picklable (it holds the path, not an open file), so sweep workers in other processes can
    write into one log: each line is one append (O_APPEND), whole lines do not interleave.
    """

    def __init__(self, path: str, echo: bool = True) -> None:
        self.path = str(path)
        self.echo = echo
        try:  # refuse an unwritable log before the run starts, not at its first line
            open(self.path, "a", encoding="utf-8").close()
        except OSError as e:
            raise OSError(f"cannot open the log file {path}: {e.strerror}") from None

    def __call__(self, line: str) -> None:
        """Append ``line`` to the file (and print it when echoing)."""
        if self.echo:
            print(line, flush=True)
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')}  {line}\n")


def as_sink(progress: ProgressSink | Callable[[str], None] | None) -> ProgressSink:
    """The progress sink for what a caller gave: None (silent), a sink, or a line writer."""
    if progress is None:
        return _Silent()
    if hasattr(progress, "update") and hasattr(progress, "message"):
        return progress  # type: ignore[return-value]
    return LineProgress(progress)
