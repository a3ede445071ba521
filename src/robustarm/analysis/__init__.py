"""Analysis: tracking metrics and system norms."""

from .hinf import hinf_norm
from .metrics import TrackingMetrics, tracking_metrics

from .step_metrics import StepMetrics, step_metrics

__all__ = [
    "StepMetrics",
    "TrackingMetrics",
    "hinf_norm",
    "step_metrics",
    "tracking_metrics",
]
