"""Analysis: tracking metrics and system norms."""

from .hinf import hinf_norm
from .metrics import TrackingMetrics, tracking_metrics

__all__ = ["TrackingMetrics", "hinf_norm", "tracking_metrics"]
