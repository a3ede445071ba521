"""Independent-joint PID: each joint a SISO PID, no model.

The law (Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, 2006,
sec. 6.3; Craig, *Introduction to Robotics*, 3rd ed., sec. 9.9)::

    tau_i = kp_i e_i + ki_i z_i + kd_i edot_i,    z_i' = e_i,
    e = q_d - q,  edot = qdot_d - qdot.

The derivative acts on the error rate ``qdot_d - qdot`` from measured
velocities, so a set-point step gives no derivative kick; the integral
``z`` starts at zero. Coupling, Coriolis and gravity torques are
disturbances to each joint; the integral removes a constant one (e.g.
gravity at a set-point). Not to be confused with
:class:`~robustarm.control.pid.PidController`, chapter 2's single-joint
voltage PID with filter and anti-windup.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate
from .pd_gravity import joint_vector


@dataclass(frozen=True)
class IndependentJointPid:
    """Per-joint PID on ``e = q_d - q`` (stateful: ``z = integral of e``).

    Parameters
    ----------
    kp : sequence of float
        Proportional gains, N m/rad (> 0); their number fixes ``n_joints``.
    ki : float or sequence of float
        Integral gains, N m/(rad s) (>= 0).
    kd : float or sequence of float
        Derivative gains, N m s/rad (>= 0).

    Examples
    --------
    >>> pid = IndependentJointPid(kp=(100.0, 50.0), ki=(10.0, 5.0), kd=(20.0, 10.0))
    >>> tau, zdot = pid.torque_and_rate(0.0, np.zeros(2), np.zeros(2), np.array([0.1, 0.0]),
    ...                                 np.zeros(2), np.zeros(2), np.array([1.0, 0.0]))
    >>> tau.tolist(), zdot.tolist()
    ([20.0, 0.0], [0.1, 0.0])
    """

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray

    def __post_init__(self) -> None:
        kp = _validate.positive_vector("kp", np.atleast_1d(np.asarray(self.kp, dtype=float)))
        kp.setflags(write=False)
        n = len(kp)
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "ki", joint_vector("ki", self.ki, n, allow_zero=True))
        object.__setattr__(self, "kd", joint_vector("kd", self.kd, n, allow_zero=True))

    @property
    def n_joints(self) -> int:
        return len(self.kp)

    @property
    def n_states(self) -> int:
        return len(self.kp)

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n_states)

    def torque_and_rate(self, t, q, qdot, q_d, qdot_d, qddot_d, z):
        e = np.asarray(q_d, dtype=float) - q
        edot = np.asarray(qdot_d, dtype=float) - qdot
        return self.kp * e + self.ki * z + self.kd * edot, e
