"""Progress of long stages: items done, time elapsed and an estimate of the time left.

On a terminal it is a rich bar; anywhere else (a CI log, ``dvc repro > log``) rich draws
nothing live, so a plain line is printed every ``every_s`` seconds and when the work ends.
"""

from __future__ import annotations

import time
from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}"


class StageProgress:
    """``with StageProgress("experiments", 100, "bouts") as p: ... p.advance(bout_id)``."""

    def __init__(self, name: str, total: int, unit: str = "takes", *,
                 console: Console | None = None, every_s: float = 10.0) -> None:
        self.name, self.total, self.unit, self.every_s = name, max(int(total), 0), unit, every_s
        self.console = console or Console(stderr=True)
        self.done = 0
        self._start = self._last = 0.0
        self._bar: Progress | None = None
        if self.console.is_terminal:
            self._bar = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn(unit), TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"),
                TimeRemainingColumn(),
                TextColumn("{task.fields[item]}"), console=self.console, transient=False)
            self._task = self._bar.add_task(name, total=self.total, item="")

    def __enter__(self) -> StageProgress:
        self._start = self._last = time.monotonic()
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.stop()
        elif kind is None and self.total:
            self._line()

    def left_s(self) -> float | None:
        """Seconds left at the mean pace so far (None before the first item)."""
        if not self.done:
            return None
        elapsed = time.monotonic() - self._start
        return elapsed / self.done * (self.total - self.done)

    def advance(self, item: str = "") -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, item=item)
            return
        now = time.monotonic()
        if now - self._last >= self.every_s and self.done < self.total:
            self._last = now
            self._line()

    def reach(self, done: int, item: str = "") -> None:
        """Advance to ``done`` items (work counted in units, such as seconds of a bout)."""
        while self.done < min(done, self.total):
            self.advance(item)

    def _line(self) -> None:
        left = self.left_s()
        tail = f", about {_clock(left)} left" if left and self.done < self.total else ""
        self.console.print(f"{self.name}: {self.done}/{self.total} {self.unit}, "
                           f"{_clock(time.monotonic() - self._start)} elapsed{tail}",
                           highlight=False)
