"""Equations of motion; nothing here knows about control."""

from .manipulator import ArmModel, ScaledArm, forward_dynamics, inverse_dynamics, validate_arm
from .planar import STANDARD_GRAVITY, PlanarArm
from .seed import SeedTwoLinkArm

__all__ = [
    "ArmModel",
    "PlanarArm",
    "STANDARD_GRAVITY",
    "ScaledArm",
    "SeedTwoLinkArm",
    "forward_dynamics",
    "inverse_dynamics",
    "validate_arm",
]
