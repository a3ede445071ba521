"""Integrators for the closed loop."""

from .closed_loop import METHODS, SimulationOptions, SimulationResult, simulate

__all__ = ["METHODS", "SimulationOptions", "SimulationResult", "simulate"]
