"""Live progress of a study: every solve's :class:`collocation.Progress` events, from this process
or from the local worker processes (through a queue), on the study's progress bar — the current
stage of each running case after the bar, one verdict line per stage above it.

A case's solver gets its reporter from :func:`case_reporter` (None when nothing listens: progress
off, or a Dask worker)."""
from __future__ import annotations

import queue
import sys
import time

REFRESH_S = 0.2            # the bar's text is redrawn at most this often

_sink = None               # this process's (case name, event) -> None, or None


def set_sink(sink) -> None:
    """Where this process's progress events go (a worker's queue ``put``, the bar's reporter)."""
    global _sink
    _sink = sink


def case_reporter(name: str):
    """The progress callable of case `name`'s solves, or None."""
    sink = _sink
    return None if sink is None else (lambda event: sink((name, event)))


class StudyProgress:
    """The study's tqdm bar, told each stage's events; ``events``: the workers' queue or None."""

    def __init__(self, bar, events=None):
        self.bar, self.events, self.current, self.drawn = bar, events, {}, 0.0

    def __call__(self, item) -> None:
        name, event = item
        if event.final:
            self.current.pop(name, None)
            self.bar.write(f"{name}: {event.line()}", file=sys.stderr)
        else:
            self.current[name] = event
        now = time.monotonic()
        if event.final or now - self.drawn >= REFRESH_S:
            self.drawn = now
            self.bar.set_postfix_str(" | ".join(f"{n}: {e.line()}" for n, e in self.current.items()))

    def drain(self) -> None:
        """Report the events the workers have sent so far."""
        while self.events is not None:
            try:
                item = self.events.get_nowait()
            except (queue.Empty, OSError, ValueError):
                return
            self(item)
