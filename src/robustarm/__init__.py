"""robustarm: model robot arms; design, certify and simulate robust controllers for them.

The public names are re-exported here; see ARCHITECTURE.md for the layout.
"""

from importlib import metadata as _metadata

from .analysis import TrackingMetrics, hinf_norm, tracking_metrics
from .control import ComputedTorqueLaw, ControlLaw
from .design import (
    PoleClusteringCertificate,
    PoleClusteringDesign,
    PoleClusteringSpec,
    design_pole_clustering,
    error_dynamics,
    riccati_4_16,
)
from .jobs import ScenarioRun, design_scenario, run_scenario
from .models import ArmModel, PlanarArm, ScaledArm, SeedTwoLinkArm, forward_dynamics, inverse_dynamics
from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from .simulate import SimulationOptions, SimulationResult, simulate
from .trajectories import ConstantReference, CosineReference, QuinticReference, Reference

try:
    __version__ = _metadata.version("robustarm")
except _metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

__all__ = [
    "ArmModel",
    "ComputedTorqueLaw",
    "ConstantReference",
    "ControlLaw",
    "CosineReference",
    "PlanarArm",
    "PoleClusteringCertificate",
    "PoleClusteringDesign",
    "PoleClusteringSpec",
    "QuinticReference",
    "Reference",
    "ScaledArm",
    "Scenario",
    "ScenarioError",
    "ScenarioRun",
    "SeedTwoLinkArm",
    "SimulationOptions",
    "SimulationResult",
    "TrackingMetrics",
    "design_pole_clustering",
    "design_scenario",
    "error_dynamics",
    "forward_dynamics",
    "hinf_norm",
    "inverse_dynamics",
    "load_scenario",
    "parse_scenario",
    "riccati_4_16",
    "run_scenario",
    "simulate",
    "tracking_metrics",
    "__version__",
]
