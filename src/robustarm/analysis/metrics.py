"""Tracking metrics of a simulated run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..simulate.closed_loop import SimulationResult


@dataclass(frozen=True)
class TrackingMetrics:
    """Per-joint tracking and effort figures, rad and N m.

    ``*_after_settle`` cover ``t >= settle_time``; they are NaN when the run
    stopped before it.
    """

    settle_time: float
    max_error: tuple[float, ...]
    rms_error: tuple[float, ...]
    max_error_after_settle: tuple[float, ...]
    rms_error_after_settle: tuple[float, ...]
    final_error: tuple[float, ...]
    peak_torque: tuple[float, ...]
    torque_limit_hit: tuple[bool, ...]
    saturated_fraction: tuple[float, ...]
    status: str
    message: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def _per_joint(values: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def tracking_metrics(result: SimulationResult, *, settle_time: float) -> TrackingMetrics:
    """Max, RMS and final tracking error, and peak torque, for each joint.

    Parameters
    ----------
    result : SimulationResult
    settle_time : float
        Start of the window for the ``*_after_settle`` figures, s (>= 0).
    """
    settle_time = _validate.positive_number("settle_time", settle_time, allow_zero=True)
    n = result.q.shape[1]
    err = np.abs(result.error)
    late = err[result.t >= settle_time - 1e-12]
    nan = np.full(n, np.nan)
    if len(err) == 0:
        err = np.full((1, n), np.nan)
    return TrackingMetrics(
        settle_time=settle_time,
        max_error=_per_joint(err.max(axis=0)),
        rms_error=_per_joint(np.sqrt(np.mean(err**2, axis=0))),
        max_error_after_settle=_per_joint(late.max(axis=0) if len(late) else nan),
        rms_error_after_settle=_per_joint(np.sqrt(np.mean(late**2, axis=0)) if len(late) else nan),
        final_error=_per_joint(err[-1]),
        peak_torque=_per_joint(np.abs(result.tau).max(axis=0) if len(result.tau) else nan),
        torque_limit_hit=tuple(bool(v > 0) for v in result.saturated),
        saturated_fraction=_per_joint(result.saturated),
        status=result.status,
        message=result.message,
    )
