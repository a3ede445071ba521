"""The studio's computations off the server: each in a child process of its own, within a budget.

Every design, run, bounds derivation and margin of a page runs in a forked child process (it starts with the
server's memory: the scenario, the compiled engine, nothing to import), so the server's event loop, and every
other page, never waits for it, not even for the interpreter lock. A page has at most one computation that
matters: the next edit (or upload, or button) of the same page cancels the one before, and so does closing the
page or stopping the server. Cancelled or past its budget, the child is killed at once (a compile or a long
NumPy call included) and its outcome is never applied; a child also ends with the server, even a killed one
(:func:`robustarm._children.die_with`). The outcome comes back pickled by cloudpickle (a python-control system
holds lambdas) and is applied on the page's side of the server.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .._children import die_with
from ..progress import reporting

DEFAULT_BUDGET = 10.0
"""s: a page's computation is stopped after this long (``robustarm studio --budget``)."""

POLL = 0.05
"""s: how often the waiting thread looks for a cancel while the child computes."""

_RUNNING: "weakref.WeakSet[Job]" = weakref.WeakSet()


@dataclass(frozen=True)
class Finished:
    """What a computation gave: its value, or why it gave none (``stopped``: the budget; ``error``: a failure)."""

    value: Any = None
    stopped: str = ""
    error: str = ""
    seconds: float = 0.0


def _child(work: Callable[[], Any], writer, parent: int) -> None:
    """In the forked child: compute (its progress lines sent as they come), send the outcome, end (no clean-up
    of the server's state it inherited)."""
    die_with(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C at the terminal is the server's to handle
    try:
        import cloudpickle

        try:
            with reporting(lambda line: writer.send_bytes(pickle.dumps(("progress", line)))):
                payload = ("value", work())
        except Exception as exc:   # a bug or a numerical library's error: said on the page
            payload = ("error", f"{type(exc).__name__}: {exc}")
        writer.send_bytes(cloudpickle.dumps(payload))
    finally:
        writer.close()
        os._exit(0)


class Job:
    """One computation: ``work()`` in a forked child, ``done(Finished)`` handed to ``deliver`` (which runs it on
    the page's side: the document's next tick) unless the job was cancelled.

    Parameters
    ----------
    work : callable
        The computation (no arguments); what it returns must pickle (cloudpickle).
    done : callable(Finished)
        What to do with the outcome, on the page's side.
    deliver : callable(callable)
        Schedules a callable on the page's side (e.g. ``document.add_next_tick_callback``).
    budget : float
        Seconds of wall time before the child is killed and the outcome is "stopped after N s".
    report : callable(str), optional
        Receives, on the page's side, each progress line of the computation (:mod:`robustarm.progress`: the
        bounds' derivation, a path's IK, the reference integrator), as the CLI prints them on stderr.
    """

    def __init__(self, work: Callable[[], Any], done: Callable[[Finished], None],
                 deliver: Callable[[Callable[[], None]], None], budget: float,
                 report: Callable[[str], None] | None = None):
        self.budget = float(budget)
        self._cancelled = threading.Event()
        self._start = time.monotonic()
        self._done, self._deliver, self._report = done, deliver, report
        context = multiprocessing.get_context("fork")
        reader, writer = context.Pipe(duplex=False)
        self.process = context.Process(target=_child, args=(work, writer, os.getpid()), daemon=True,
                                       name="robustarm-studio-job")
        self.process.start()
        writer.close()
        _RUNNING.add(self)
        self.thread = threading.Thread(target=self._wait, args=(reader,), daemon=True, name="robustarm-studio-wait")
        self.thread.start()

    def _wait(self, reader) -> None:
        try:
            finished = self._outcome(reader)
        finally:
            reader.close()
            if self.process.is_alive():
                self.process.kill()
            self.process.join()
            _RUNNING.discard(self)
        if finished is None or self._cancelled.is_set():
            return
        try:
            self._deliver(lambda: None if self._cancelled.is_set() else self._done(finished))
        except Exception:   # the page went away meanwhile: nobody to tell
            pass

    def _outcome(self, reader) -> Finished | None:
        while True:
            while not reader.poll(POLL):
                if self._cancelled.is_set():
                    return None
                if time.monotonic() - self._start > self.budget:
                    return Finished(stopped=f"stopped after {self.budget:g} s", seconds=self.budget)
            try:
                kind, payload = pickle.loads(reader.recv_bytes())
            except (EOFError, OSError):
                self.process.join(1.0)
                if self._cancelled.is_set():
                    return None
                return Finished(error=f"the computation's process ended without a result (exit status "
                                      f"{self.process.exitcode})", seconds=time.monotonic() - self._start)
            if kind != "progress":
                break
            if self._report is not None and not self._cancelled.is_set():
                self._deliver(lambda line=payload: None if self._cancelled.is_set() else self._report(line))
        seconds = time.monotonic() - self._start
        return Finished(value=payload, seconds=seconds) if kind == "value" else Finished(error=payload,
                                                                                         seconds=seconds)

    def cancel(self) -> None:
        """The outcome is no longer wanted: the child is killed now and nothing is applied."""
        self._cancelled.set()
        if self.process.is_alive():
            self.process.kill()


def cancel_all() -> None:
    """Cancel every running computation (the server is stopping): their children are killed."""
    for job in list(_RUNNING):
        job.cancel()


__all__ = ["DEFAULT_BUDGET", "Finished", "Job", "cancel_all"]
