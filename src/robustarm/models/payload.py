"""A payload: a rigid body held at an arm's tool (end-effector) frame.

:class:`Payload` is a mass (kg), the position of its centre of mass in the
tool frame (m) and its rotational inertia about that centre of mass in
tool-frame axes (kg m^2). The default shape -- com and inertia zero -- is a
point mass at the tool frame's origin, what ``payload = m`` always meant.

One payload at several masses (a campaign's sampled payload, the members of a
compiled batch) is :meth:`Payload.with_mass`: the same body made uniformly
denser or lighter. The centre of mass stays where it is and the inertia scales
with the mass (``inertia * new_mass / mass``), as a heavier object of the same
shape and density distribution has. A massless payload has no inertia, so
``Payload(0, com, inertia)`` needs ``inertia = 0``; its ``with_mass(m)`` is a
point mass ``m`` at ``com``.

Error messages name the scenario keys (``payload``, ``payload_com``,
``payload_inertia``) so that a scenario file's error names what the user wrote.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..errors import InputError, InputTypeError
from ..limits import MASS_KG

INERTIA_RTOL = 1e-9
"""Relative slack (of the inertia's largest entry) for symmetry, positive semidefiniteness and the triangle
inequality: round-off in numbers typed or computed elsewhere, not a physical allowance."""


@dataclass(frozen=True)
class Payload:
    """A rigid body at the tool frame: ``mass`` kg, centre of mass ``com`` and ``inertia`` about it.

    Parameters
    ----------
    mass : float
        kg, >= 0.
    com : sequence of 3 float
        The centre of mass in the tool (end-effector) frame, m. Default: its origin.
    inertia : 3x3 or 3 numbers
        Rotational inertia about the centre of mass, in tool-frame axes, kg m^2
        (three numbers: the diagonal ``Ixx, Iyy, Izz``). Symmetric, positive
        semidefinite, with principal moments satisfying the triangle inequality
        (each at most the sum of the other two: a real body). Zero (the default)
        is a point mass; it must be zero when ``mass`` is.

    Stored as tuples (the dataclass is hashable and compares by value); see
    :attr:`com_vector` and :attr:`inertia_matrix` for arrays.
    """

    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 3

    def __post_init__(self) -> None:
        mass = _validate.within("payload", _validate.positive_number("payload", self.mass, allow_zero=True), 0.0,
                                MASS_KG[1], "kg")
        com = self.com
        if isinstance(com, (str, bytes)) or not isinstance(com, (list, tuple, np.ndarray)) or len(com) != 3:
            raise InputError(f"payload_com: expected 3 numbers (x, y, z in the tool frame, m), got {com!r}")
        com = _validate.finite_vector("payload_com", com, 3)
        inertia = _inertia_matrix(self.inertia)
        if mass == 0 and np.any(inertia != 0):
            raise InputError(f"payload_inertia: a payload of 0 kg has no rotational inertia; expected 0 (or "
                             f"payload > 0), got {inertia.tolist()}")
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", tuple(com.tolist()))
        object.__setattr__(self, "inertia", tuple(tuple(row) for row in inertia.tolist()))

    @classmethod
    def of(cls, payload: float | Payload) -> Payload:
        """``payload`` as a Payload: a number is a point mass (kg) at the tool frame's origin."""
        if isinstance(payload, Payload):
            return payload
        return cls(_validate.positive_number("payload", payload, allow_zero=True))

    @property
    def com_vector(self) -> np.ndarray:
        """The centre of mass in the tool frame, m, shape (3,)."""
        return np.array(self.com, dtype=float)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The rotational inertia about the centre of mass, tool-frame axes, kg m^2, shape (3, 3)."""
        return np.array(self.inertia, dtype=float)

    @property
    def is_point(self) -> bool:
        """True when the payload is a point mass at the tool frame's origin (com and inertia zero)."""
        return not (any(self.com) or any(any(row) for row in self.inertia))

    def with_mass(self, mass: float) -> Payload:
        """The same body at ``mass`` kg: com kept, inertia scaled by ``mass / self.mass`` (0 if massless)."""
        mass = _validate.positive_number("payload", mass, allow_zero=True)
        scale = mass / self.mass if self.mass > 0 else 0.0
        return Payload(mass, self.com, self.inertia_matrix * scale)

    def as_dict(self) -> dict:
        """Plain data for results files: ``payload`` (kg), ``payload_com`` (m), ``payload_inertia`` (kg m^2)."""
        return {"payload": self.mass, "payload_com": list(self.com), "payload_inertia": [list(r) for r in self.inertia]}


def _inertia_matrix(value) -> np.ndarray:
    """``value`` (3x3, or 3 numbers for the diagonal) as a checked symmetric 3x3 array."""
    if isinstance(value, np.ndarray) and value.shape == (3, 3):
        rows = value.tolist()
    elif isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise InputTypeError("payload_inertia: expected a 3x3 matrix or 3 numbers [Ixx, Iyy, Izz] (kg m^2), "
                             f"got {value!r}")
    else:
        rows = list(value)
    if len(rows) == 3 and all(not isinstance(r, (list, tuple, np.ndarray)) for r in rows):
        matrix = np.diag(_validate.finite_vector("payload_inertia", rows, 3))
    elif len(rows) == 3 and all(isinstance(r, (list, tuple, np.ndarray)) for r in rows):
        matrix = np.array([_validate.finite_vector(f"payload_inertia[{i}]", r, 3) for i, r in enumerate(rows)])
    else:
        raise InputError("payload_inertia: expected a 3x3 matrix or 3 numbers [Ixx, Iyy, Izz] (kg m^2), "
                         f"got {value!r}")
    scale = float(np.max(np.abs(matrix)))
    slack = INERTIA_RTOL * scale
    if np.max(np.abs(matrix - matrix.T)) > slack:
        raise InputError(f"payload_inertia: expected a symmetric matrix, got {matrix.tolist()}")
    matrix = 0.5 * (matrix + matrix.T)
    moments = np.linalg.eigvalsh(matrix)
    if moments[0] < -slack:
        raise InputError("payload_inertia: expected a positive semidefinite inertia (principal moments >= 0), got "
                         f"{matrix.tolist()} (principal moments {moments.tolist()})")
    if moments[2] > moments[0] + moments[1] + slack:
        raise InputError("payload_inertia: expected principal moments satisfying the triangle inequality (each <= "
                         f"the sum of the other two, as for any rigid body), got {matrix.tolist()} "
                         f"(principal moments {moments.tolist()})")
    return matrix
