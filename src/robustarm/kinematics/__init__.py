"""Kinematics of serial arms: DH chains, forward kinematics, Jacobians, inverse kinematics.

Every arm that can be drawn or given a Cartesian reference meets
:class:`KinematicModel`: ``link_frames(q)`` returns the world poses of the
base, of each link frame and of the end effector, shape ``(n + 2, 4, 4)``;
``jacobian(q)`` the end effector's geometric Jacobian ``[v; omega]`` in world
axes, shape ``(6, n)``; ``joint_limits`` an ``(n, 2)`` array (+/-inf where
there is none).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .dh import CONVENTIONS, PRISMATIC, REVOLUTE, DhChain, DhLink, rotation_log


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
        raise TypeError(f"{name}: expected a model with n_joints, joint_limits, link_frames and jacobian "
                        f"(a DhChain, PlanarArm, PinocchioArm ...), got {type(model).__name__}")
    return model


def forward_kinematics(model: KinematicModel, q) -> np.ndarray:
    """The end effector's 4x4 homogeneous pose in the world frame at joint coordinates ``q``."""
    return validate_kinematic("model", model).link_frames(q)[-1]


from .ik import STATUSES, IkResult, inverse_kinematics, planar_two_link_ik  # noqa: E402

__all__ = [
    "CONVENTIONS",
    "DhChain",
    "DhLink",
    "IkResult",
    "KinematicModel",
    "PRISMATIC",
    "REVOLUTE",
    "STATUSES",
    "forward_kinematics",
    "inverse_kinematics",
    "planar_two_link_ik",
    "rotation_log",
    "validate_kinematic",
]
