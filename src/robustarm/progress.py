"""Progress of long work inside the library: silent unless the caller asks for it.

A long loop deep in the library (the reference integrator, the inverse
kinematics along a Cartesian path) reports how far it is through a
:class:`Task`; where the reports go is the caller's choice, set for a block
with :func:`reporting` (the CLI sends them to stderr). Without a sink a task
costs one context lookup when it starts and nothing after. Reports of one
task are at least :data:`INTERVAL` seconds of wall time apart, so a fast run
prints nothing and a long one a line every few seconds.

Example
-------
>>> lines = []
>>> with reporting(lines.append):
...     work = task("simulate", 10.0, "s")
...     work.update(10.0)
>>> lines
[]
"""

from __future__ import annotations

import contextlib
import contextvars
import threading
import time
from collections.abc import Callable, Iterator

INTERVAL = 2.0
"""s of wall time: the first report of a task comes after it, and each next one after as long again."""

_SINK: contextvars.ContextVar[Callable[[str], None] | None] = contextvars.ContextVar("robustarm_progress",
                                                                                      default=None)


@contextlib.contextmanager
def reporting(sink: Callable[[str], None]) -> Iterator[None]:
    """Send the progress of every :class:`Task` started in the block to ``sink`` (one line of text each)."""
    token = _SINK.set(sink)
    try:
        yield
    finally:
        _SINK.reset(token)


class Task:
    """One long piece of work of known size: ``update(done)`` as it goes."""

    __slots__ = ("what", "total", "unit", "_sink", "_next")

    def __init__(self, what: str, total: float, unit: str = ""):
        self.what, self.total, self.unit = what, float(total), unit
        self._sink = _SINK.get()
        self._next = time.monotonic() + INTERVAL

    def update(self, done: float, detail: str | Callable[[], str] = "") -> None:
        """Report ``done`` (of ``total``) if a sink listens and the last report is INTERVAL old; ``detail`` (or
        what it returns, called only when a report is due) follows it after ``; ``."""
        if self._sink is None:
            return
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + INTERVAL
        share = f" ({100.0 * done / self.total:.0f} %)" if self.total > 0 else ""
        unit = f" {self.unit}" if self.unit else ""
        detail = detail() if callable(detail) else detail
        self._sink(f"{self.what}: {_number(done)} of {_number(self.total)}{unit}{share}"
                   + (f"; {detail}" if detail else ""))


def _number(x: float) -> str:
    """A count as a whole number (``12345 of 120000 cells``), anything else to four digits."""
    return f"{x:.0f}" if float(x).is_integer() and abs(x) < 1e15 else f"{x:.4g}"


def task(what: str, total: float, unit: str = "") -> Task:
    """A :class:`Task` reporting to the sink of the enclosing :func:`reporting` block (if any)."""
    return Task(what, total, unit)


def note(text: str) -> None:
    """Say ``text`` once, now, to the sink of the enclosing :func:`reporting` block (a choice made for the caller
    that changes how long the work takes, such as the engine ``"auto"`` picked); nothing without a sink."""
    sink = _SINK.get()
    if sink is not None:
        sink(text)


@contextlib.contextmanager
def notice(text: str, after: float | None = None) -> Iterator[None]:
    """Work of unknown length (a compile): ``text`` is reported once if the block is still running ``after`` s in
    (default :data:`INTERVAL`; from a timer thread, while the block runs), and then ``text: done in ... s`` when it
    ends."""
    sink = _SINK.get()
    if sink is None:
        yield
        return
    after = INTERVAL if after is None else after
    start, shown = time.monotonic(), threading.Event()

    def show() -> None:
        shown.set()
        sink(text)

    timer = threading.Timer(after, show)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if shown.is_set():
            sink(f"{text}: done in {time.monotonic() - start:.1f} s")


__all__ = ["INTERVAL", "Task", "note", "notice", "reporting", "task"]
