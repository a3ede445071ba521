"""The ``robustarm`` command's entry point: Ctrl-C and SIGTERM handled from the first instant.

The console script (and ``python -m robustarm``) runs :func:`main`, which installs the SIGTERM handling before
anything heavy is imported (``robustarm.cli`` and what it loads take a second or more), so an interrupt at any
moment of start-up ends the process with one line and 130 (SIGINT) or 143 (SIGTERM), never a traceback. This
module imports only the standard library.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading

from ._signals import INTERRUPTED, TERMINATED, Terminated, sigterm_as_interrupt


@contextlib.contextmanager
def _signals_ignored():
    """A second signal while the outcome is said changes nothing (no traceback from inside the print)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _say(line: str) -> None:
    with _signals_ignored():
        print(line, file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI (:func:`robustarm.cli.main`) with SIGINT and SIGTERM handled from start-up on.

    Returns the exit status; 130 or 143 with the one line ``robustarm: interrupted`` or ``robustarm:
    terminated`` when a signal arrives before the CLI handles it (while it imports, say).
    """
    try:
        with sigterm_as_interrupt():
            from .cli import main as cli_main   # the heavy imports, interruptible

            code = cli_main(argv)
    except Terminated:
        _say("robustarm: terminated")
        return TERMINATED
    except KeyboardInterrupt:
        _say("robustarm: interrupted")
        return INTERRUPTED
    return code


def run() -> None:
    """The console script: exit with :func:`main`'s status; a signal while the interpreter exits is ignored."""
    code = main()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    sys.exit(code)
