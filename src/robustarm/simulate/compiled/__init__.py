"""The compiled closed-loop engine: one numba member loop, tableau-driven, over a batch of plants.

Modules: :mod:`.tableau` (Butcher tableaus as data), :mod:`.step_control`,
:mod:`.models`, :mod:`.laws`, :mod:`.references` (kinds dispatched on flat
arrays), :mod:`.loop` (the member loop) and :mod:`.batch` (the Python API and
the parallel driver). Metrics are not computed here: see
:func:`robustarm.analysis.metrics.joint_metrics`.
"""

from .batch import (
    METHODS,
    STATUS_DIVERGED,
    STATUS_MAX_RHS,
    STATUS_MAX_STEPS,
    STATUS_NAMES,
    STATUS_OK,
    STATUS_STEP_FAILURE,
    STATUS_STEP_UNDERFLOW,
    STEP_CONTROLS,
    BatchResult,
    BatchSpec,
    PlantBatch,
    simulate_batch,
    status_names,
)
from .single import simulate_one

__all__ = ["METHODS", "STATUS_DIVERGED", "STATUS_MAX_RHS", "STATUS_MAX_STEPS", "STATUS_NAMES", "STATUS_OK", "STATUS_STEP_FAILURE",
           "STATUS_STEP_UNDERFLOW", "STEP_CONTROLS", "BatchResult", "BatchSpec", "PlantBatch", "simulate_batch",
           "simulate_one", "status_names"]
