"""Integrators for the closed loop."""

from .closed_loop import METHODS, SimulationOptions, SimulationResult, simulate

from .linear import simulate_state_feedback
from .siso import SisoResult, simulate_pid_loop

__all__ = [
    "METHODS",
    "SimulationOptions",
    "SimulationResult",
    "SisoResult",
    "simulate",
    "simulate_pid_loop",
    "simulate_state_feedback",
]
