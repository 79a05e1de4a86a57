"""The command line's view of progress: the library's log records turned into stderr output.

The library reports long phases as log records carrying a `ProgressEvent`
(scenarios/progress.py) and never prints. This handler draws them with tqdm (a well-kept
library that already comes with dm-control) as one bar per phase when stderr is a terminal,
and as plain lines when it is not (a log file, a pipe, CI): a phase's start and end, and in
between at most one line every `every_s` seconds. `heartbeat()` (called from a timer thread
while a command runs) repeats the state of a phase that has gone quiet, with its elapsed
time, so that a search which finds nothing better still shows it is alive. Other log
records (messages, warnings) are written as they are.
"""

from __future__ import annotations

import logging
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TextIO

from assembly_cell.scenarios.progress import END, ProgressEvent

PLAIN_EVERY_S = 5.0
"""Plain-line mode: at most one line per phase this often (s), besides start and end."""
BAR_REFRESH_S = 1.0
"""Bar mode: the heartbeat redraws the bars this often (s)."""


@dataclass
class _Open:
    event: ProgressEvent
    started: float  # the view's clock when the phase started
    last_line: float
    bar: object = None
    source: object = None  # the library's Phase: snapshot() gives its state now


class ProgressView(logging.Handler):
    """Writes progress and messages of the `assembly_cell` loggers on `stream`."""

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        bars: bool | None = None,
        every_s: float = PLAIN_EVERY_S,
        clock: Callable[[], float] = time.monotonic,
        level: int = logging.INFO,
    ):
        super().__init__(level)
        self.stream = stream if stream is not None else sys.stderr
        if bars is None:
            bars = _terminal_columns(self.stream) > 0
        self.bars, self.every_s, self.clock = bars, every_s, clock
        self.phases: dict[str, _Open] = {}
        self._lock = threading.RLock()

    def emit(self, record: logging.LogRecord) -> None:
        event = getattr(record, "progress", None)
        with self._lock:
            if event is None:
                self._write(self._message(record))
                return
            if self.bars:
                self._draw(event)
            else:
                self._line(event)
            state = self.phases.get(event.phase)
            if state is not None:
                state.source = getattr(record, "progress_source", None)

    def open_phases(self) -> list[str]:
        """The phases started and not ended (what an interrupt cuts short)."""
        with self._lock:
            return list(self.phases)

    def heartbeat(self) -> None:
        """Repeat the state of every phase quiet for `every_s` (bars: redraw them)."""
        with self._lock:
            now = self.clock()
            for state in self.phases.values():
                event = self._latest(state, now)
                if state.bar is not None:
                    self._show(state.bar, event)
                elif now - state.last_line >= self.every_s:
                    state.last_line = now
                    self._write(event.text())

    @staticmethod
    def _latest(state: _Open, now: float) -> ProgressEvent:
        if state.source is not None:
            return replace(state.source.snapshot(), kind="update")
        return replace(state.event, elapsed_s=now - state.started)

    def close(self) -> None:
        with self._lock:
            for state in self.phases.values():
                if state.bar is not None:
                    state.bar.close()
            self.phases.clear()
        super().close()

    def _message(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            return f"assembly-cell: {text}"
        return text

    def _line(self, event: ProgressEvent) -> None:
        now = self.clock()
        state = self.phases.get(event.phase)
        if state is None:
            state = self._open(event, now, None)
            self._write(event.text())
        elif event.kind == END or now - state.last_line >= self.every_s:
            state.last_line = now
            self._write(event.text())
        state.event = event
        if event.kind == END:
            del self.phases[event.phase]

    def _draw(self, event: ProgressEvent) -> None:
        from tqdm import tqdm

        state = self.phases.get(event.phase)
        if state is None:
            now = self.clock()
            counted = event.total is not None or event.unit
            bar = tqdm(
                total=event.total,
                desc=event.phase,
                bar_format=None if counted else "{desc}: {elapsed}{postfix}",
                unit=f" {event.unit}" if event.unit else "it",
                file=self.stream,
                leave=True,
                dynamic_ncols=True,
                mininterval=0.2,
                ascii=not _utf8(self.stream),
            )
            state = self._open(event, now, bar)
        state.event = event
        self._show(state.bar, event)
        if event.kind == END:
            state.bar.close()
            del self.phases[event.phase]

    @staticmethod
    def _show(bar, event: ProgressEvent) -> None:
        if event.total is not None and bar.total != event.total:
            bar.total = event.total
        bar.n = int(event.done) if float(event.done).is_integer() else event.done
        bar.set_postfix_str(event.note, refresh=False)
        bar.refresh()

    def _open(self, event: ProgressEvent, now: float, bar) -> _Open:
        state = _Open(event, now - event.elapsed_s, now, bar)
        self.phases[event.phase] = state
        return state

    def _write(self, text: str) -> None:
        if self.bars:
            from tqdm import tqdm

            tqdm.write(text, file=self.stream)
        else:
            self.stream.write(text + "\n")
            self.stream.flush()


def _terminal_columns(stream) -> int:
    """Columns of the terminal `stream` writes to: 0 when it is none, or a pseudo-terminal that
    was never sized (bars there are zero characters wide: lines instead); 80 for a terminal
    whose size cannot be asked."""
    isatty = getattr(stream, "isatty", None)
    if not (isatty and isatty()):
        return 0
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 80


class Heartbeat:
    """A daemon thread calling `view.heartbeat()` every `period_s` seconds until stopped."""

    def __init__(self, view: ProgressView, period_s: float):
        self.view, self.period_s = view, period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="progress-heartbeat", daemon=True)

    def __enter__(self) -> Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            try:
                self.view.heartbeat()
            except (OSError, ValueError):
                return


def _utf8(stream) -> bool:
    """Whether the stream encodes UTF-8 (else the bars are drawn in ASCII, not block glyphs)."""
    return "utf" in (getattr(stream, "encoding", None) or "").lower()


LOGGER = "assembly_cell"


def attach(view: ProgressView) -> logging.Logger:
    """Route the package's loggers to `view` alone (detach() undoes it)."""
    logger = logging.getLogger(LOGGER)
    logger.setLevel(logging.INFO)
    logger.propagate = False
    logger.addHandler(view)
    return logger


def detach(view: ProgressView) -> None:
    logger = logging.getLogger(LOGGER)
    logger.removeHandler(view)
    logger.propagate = True
    logger.setLevel(logging.NOTSET)
    view.close()


def heartbeat_period(view: ProgressView) -> float:
    return BAR_REFRESH_S if view.bars else min(1.0, view.every_s)
