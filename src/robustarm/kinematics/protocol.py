"""The :class:`KinematicModel` protocol every drawable arm meets, and forward kinematics through it."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from ..errors import InputTypeError


@runtime_checkable
class KinematicModel(Protocol):
    """An arm whose frames and end-effector Jacobian can be computed."""

    @property
    def n_joints(self) -> int: ...

    @property
    def joint_limits(self) -> np.ndarray: ...

    def link_frames(self, q) -> np.ndarray: ...

    def jacobian(self, q) -> np.ndarray: ...


def validate_kinematic(name: str, model: object) -> KinematicModel:
    """Raise ``TypeError`` unless ``model`` meets :class:`KinematicModel`."""
    if not isinstance(model, KinematicModel):
        raise InputTypeError(f"{name}: expected a model with n_joints, joint_limits, link_frames and jacobian "
                        f"(a DhChain, PlanarArm, PinocchioArm ...), got {type(model).__name__}")
    return model


def forward_kinematics(model: KinematicModel, q) -> np.ndarray:
    """The end effector's 4x4 homogeneous pose in the world frame at joint coordinates ``q``."""
    return validate_kinematic("model", model).link_frames(q)[-1]
