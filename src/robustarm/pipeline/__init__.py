"""The one place a scenario is designed and run.

* :mod:`.arm` -- an arm scenario's robust design and run (:func:`design_scenario`, :func:`run_scenario`), a
  scenario with another true plant (:func:`perturbed`), the plain-data summaries;
* :mod:`.engine` -- the engine choice and the lowering of scenarios to the compiled engine;
* :mod:`.joint` -- a single motor-driven joint's PID or state-feedback design and step response;
* :mod:`.pid_adjust` -- the chapter-2 "further adjustment" of a PID on simulated step responses.
"""

from typing import TYPE_CHECKING

from .. import _lazy

if TYPE_CHECKING:
    from .arm import ScenarioRun, design_scenario, design_summary, perturbed, run_scenario, trajectory_columns
    from .engine import compiled_refuses, lower, reference_path, simulate_gain, simulate_law, simulate_many
    from .joint import JointRun, PidDesign, design_joint, run_joint
    from .pid_adjust import PidAdjustment, adjust_pid

__getattr__, __dir__ = _lazy.attach(__name__, {
    ".arm": ("ScenarioRun", "design_scenario", "design_summary", "perturbed", "run_scenario", "trajectory_columns"),
    ".engine": ("compiled_refuses", "lower", "reference_path", "simulate_gain", "simulate_law", "simulate_many"),
    ".joint": ("JointRun", "PidDesign", "design_joint", "run_joint"),
    ".pid_adjust": ("PidAdjustment", "adjust_pid"),
})

__all__ = ["JointRun", "PidAdjustment", "PidDesign", "ScenarioRun", "adjust_pid", "compiled_refuses",
           "design_joint", "design_scenario", "design_summary", "lower", "perturbed", "reference_path",
           "run_joint", "run_scenario", "simulate_gain", "simulate_law", "simulate_many", "trajectory_columns"]
