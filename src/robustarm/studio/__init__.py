"""The design studio: a live page on a scenario (``robustarm studio``).

:mod:`.session` holds the state and computes nothing itself (the pipeline designs and runs); :mod:`.page` draws
it with Panel and Bokeh; :mod:`.serve` serves it. Panel is imported only by the page and the server.
"""

from typing import TYPE_CHECKING

from .. import _lazy

if TYPE_CHECKING:
    from .session import Control, Outcome, Session

__getattr__, __dir__ = _lazy.attach(__name__, {
    ".session": ("Control", "Outcome", "Session"),
})

__all__ = ["Control", "Outcome", "Session"]
