"""The protocol every arm model meets, and arms derived from other arms.

All quantities are SI: rad, rad/s, kg m^2, N m.
The equations of motion are ``M(q) q'' + C(q, q') q' + N(q) = tau``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _validate


@runtime_checkable
class ArmModel(Protocol):
    """A rigid serial arm with ``n_joints`` actuated joints.

    ``coriolis(q, qdot)`` returns the matrix ``C`` whose product ``C @ qdot``
    is the Coriolis and centripetal torque; ``gravity(q)`` the torque ``N``
    that holds the arm still.
    """

    @property
    def n_joints(self) -> int: ...

    def mass_matrix(self, q: np.ndarray) -> np.ndarray: ...

    def coriolis(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray: ...

    def gravity(self, q: np.ndarray) -> np.ndarray: ...


def validate_arm(name: str, model: object) -> ArmModel:
    """Raise ``TypeError`` unless ``model`` meets :class:`ArmModel`."""
    if not isinstance(model, ArmModel):
        raise TypeError(
            f"{name}: expected an arm model with n_joints, mass_matrix, coriolis and gravity, "
            f"got {type(model).__name__}"
        )
    return model


def inverse_dynamics(model: ArmModel, q: np.ndarray, qdot: np.ndarray, qddot: np.ndarray) -> np.ndarray:
    """Torque ``M q'' + C q' + N`` that produces acceleration ``qddot``."""
    return model.mass_matrix(q) @ qddot + model.coriolis(q, qdot) @ qdot + model.gravity(q)


def forward_dynamics(model: ArmModel, q: np.ndarray, qdot: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Acceleration ``q'' = M^-1 (tau - C q' - N)``; a model's own ``forward_dynamics`` (e.g. ABA) when it has one."""
    own = getattr(model, "forward_dynamics", None)
    if own is not None:
        return own(q, qdot, tau)
    rhs = tau - model.coriolis(q, qdot) @ qdot - model.gravity(q)
    return np.linalg.solve(model.mass_matrix(q), rhs)


@dataclass(frozen=True)
class ScaledArm:
    """An arm whose terms are scaled copies of another's.

    The dissertation's perturbed plant (section 4.2):
    ``M = (1 + mass_error) M0``, ``C = (1 + coriolis_error) C0``,
    ``N = (1 + gravity_error) N0``; with 0.4, 0.2, 0.2 it is the plant of
    figures 4.3-4.6.

    Parameters
    ----------
    base : ArmModel
        The nominal arm.
    mass_error, coriolis_error, gravity_error : float
        Relative errors; each must be > -1 so the scaled term keeps its sign.
    """

    base: ArmModel
    mass_error: float = 0.0
    coriolis_error: float = 0.0
    gravity_error: float = 0.0

    def __post_init__(self) -> None:
        validate_arm("base", self.base)
        for field in ("mass_error", "coriolis_error", "gravity_error"):
            value = _validate.finite_number(field, getattr(self, field))
            if value <= -1.0:
                raise ValueError(f"{field}: expected a relative error > -1, got {value!r}")
            object.__setattr__(self, field, value)

    @property
    def n_joints(self) -> int:
        return self.base.n_joints

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return (1.0 + self.mass_error) * self.base.mass_matrix(q)

    def coriolis(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        return (1.0 + self.coriolis_error) * self.base.coriolis(q, qdot)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return (1.0 + self.gravity_error) * self.base.gravity(q)
