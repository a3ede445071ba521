"""SIGTERM raised as an interrupt, for the command's entry point and the CLI alike (the standard library only)."""

from __future__ import annotations

import contextlib
import signal
import threading

INTERRUPTED = 128 + signal.SIGINT
TERMINATED = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where SIGINT raises KeyboardInterrupt: the same clean-up runs (staging, pools)."""


def _terminate(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Within the block (on the main thread), SIGTERM raises :class:`Terminated`; the previous handler after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


__all__ = ["INTERRUPTED", "TERMINATED", "Terminated", "sigterm_as_interrupt"]
