"""Studies: many designs and runs of one scenario, each through the pipeline.

* :mod:`.campaign` -- Monte Carlo campaigns (seeded samples, chunks, local and Dask executors, resume);
* :mod:`.compare` -- the controllers the dissertation weighs, on the same plant and sweep;
* :mod:`.strip` -- the optimal strip of the Riccati design (the dissertation's future work);
* :mod:`.lmi` -- the same objectives with the LMI design;
* :mod:`.verify` -- a scenario's guarantee checked, and its real plant's use of the bounds.

:mod:`.campaign` needs pyarrow and is imported on its own.
"""

from typing import TYPE_CHECKING

from .. import _lazy

if TYPE_CHECKING:
    from .compare import ControllerComparison, compare_controllers
    from .lmi import LmiRun, optimize_lmi
    from .strip import OptimizedDesign, optimize_strip
    from .verify import ScenarioVerification, verify_scenario

__getattr__, __dir__ = _lazy.attach(__name__, {
    ".compare": ("ControllerComparison", "compare_controllers"),
    ".lmi": ("LmiRun", "optimize_lmi"),
    ".strip": ("OptimizedDesign", "optimize_strip"),
    ".verify": ("ScenarioVerification", "verify_scenario"),
})

__all__ = ["ControllerComparison", "LmiRun", "OptimizedDesign", "ScenarioVerification", "compare_controllers",
           "optimize_lmi", "optimize_strip", "verify_scenario"]
