"""Run-time control laws."""

from .computed_torque import ComputedTorqueLaw, ControlLaw, StatefulControlLaw

from .adaptive import SlotineLiAdaptiveLaw
from .independent_pid import IndependentJointPid
from .pd_gravity import PdGravityLaw
from .pid import PidController
from .sliding_mode import SlidingModeLaw
from .tuning import CONTROLLER_NAMES, tune_controllers

__all__ = [
    "CONTROLLER_NAMES",
    "ComputedTorqueLaw",
    "ControlLaw",
    "IndependentJointPid",
    "PdGravityLaw",
    "PidController",
    "SlidingModeLaw",
    "SlotineLiAdaptiveLaw",
    "StatefulControlLaw",
    "tune_controllers",
]
