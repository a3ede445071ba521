"""Run-time control laws."""

from .computed_torque import ComputedTorqueLaw, ControlLaw

__all__ = ["ComputedTorqueLaw", "ControlLaw"]
