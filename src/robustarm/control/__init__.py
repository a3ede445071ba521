"""Run-time control laws."""

from .computed_torque import ComputedTorqueLaw, ControlLaw

from .pid import PidController

__all__ = [
    "ComputedTorqueLaw",
    "ControlLaw",
    "PidController",
]
