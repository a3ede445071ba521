"""Run-time control laws."""

from .computed_torque import ComputedTorqueLaw, ControlLaw, StatefulControlLaw

from .pid import PidController

__all__ = [
    "ComputedTorqueLaw",
    "ControlLaw",
    "PidController",
    "StatefulControlLaw",
]
