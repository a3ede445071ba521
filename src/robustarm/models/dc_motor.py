"""A single joint driven by a DC motor through a gearbox (dissertation ch. 2-3).

Armature: ``L i' + R i + K_b theta_m' = V``; shaft: ``J_eq theta_m'' + B_eq
theta_m' = K_T i`` with, for a reduction of ``gear_ratio`` motor turns per
link turn (``n = 1 / gear_ratio``, ``theta_link = n theta_m``),

    J_eq = J_m + n^2 J_link,   B_eq = B_m + n^2 B_link.

The link is rigid and gravity is ignored (sec. 2.4). Its inertia about the
joint is an explicit assumption: ``"rod"`` (uniform rod about its end,
``M l^2 / 3``), ``"point_mass"`` (all mass at the tip, ``M l^2``) or
``"none"``. The transfer function (sec. 2.4) is

    theta / V = n_out K_T / (L J_eq s^3 + (R J_eq + B_eq L) s^2 + (R B_eq + K_T K_b) s)

with ``n_out = n`` for the link angle and 1 for the motor angle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, InputTypeError
from .. import _validate

if TYPE_CHECKING:
    import control

LINK_INERTIA = {"rod": 1.0 / 3.0, "point_mass": 1.0, "none": 0.0}
"""Link inertia about the joint, as a multiple of ``M l^2``."""

STATE_NAMES = ("theta", "omega", "i")


@dataclass(frozen=True)
class DcMotor:
    """A permanent-magnet DC motor from its datasheet (SI units): the one motor of a single joint and an arm's drive.

    Armature ``L i' + R i + K_b omega_m = V``; rotor ``J_m omega_m' + b_m omega_m = K_T i - tau_load``.
    :class:`DcMotorJoint` (chapters 2-3) and :class:`~robustarm.models.actuators.Actuators` (an arm's
    joints) are both built on it.

    Parameters
    ----------
    resistance, inductance : float
        Armature R (ohm, > 0) and L (H, > 0).
    torque_constant, back_emf_constant : float
        K_T (N m/A, > 0) and K_b (V s/rad, > 0); equal in SI units for an ideal motor.
    rotor_inertia, rotor_damping : float
        J_m (kg m^2, > 0) and b_m (N m s/rad, >= 0), at the motor shaft.
    """

    resistance: float
    inductance: float
    torque_constant: float
    back_emf_constant: float
    rotor_inertia: float
    rotor_damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ("resistance", "inductance", "torque_constant", "back_emf_constant", "rotor_inertia"):
            object.__setattr__(self, name, _validate.positive_number(name, getattr(self, name)))
        object.__setattr__(self, "rotor_damping",
                           _validate.positive_number("rotor_damping", self.rotor_damping, allow_zero=True))


@dataclass(frozen=True)
class DcMotorJoint:
    """Motor + gearbox + link, from physical parameters (SI units).

    Parameters
    ----------
    motor : DcMotor
        The motor (its R, L, K_T, K_b, J_m, B_m).
    gear_ratio : float
        Motor turns per link turn (> 0); 1 for a direct drive.
    link_mass, link_length, link_damping : float
        M (kg), l (m), B_link (N m s/rad), each >= 0.
    link_inertia : {"rod", "point_mass", "none"}
        How the link's inertia about the joint follows from M and l.
    output : {"link", "motor"}
        Which angle ``theta`` (and ``omega``) is: the link's or the motor shaft's.

    Examples
    --------
    The CTMS "DC Motor Position" model of chapter 3 (eq. 3.16 with table 4.1):

    >>> ctms = DcMotorJoint(DcMotor(resistance=4.0, inductance=2.75e-6, torque_constant=0.0274,
    ...                             back_emf_constant=0.0274, rotor_inertia=3.2284e-6, rotor_damping=3.5077e-6))
    >>> round(ctms.state_space().A[1, 2])
    8487
    """

    motor: DcMotor
    gear_ratio: float = 1.0
    link_mass: float = 0.0
    link_length: float = 0.0
    link_damping: float = 0.0
    link_inertia: str = "rod"
    output: str = "link"

    def __post_init__(self) -> None:
        if not isinstance(self.motor, DcMotor):
            raise InputTypeError(f"motor: expected a DcMotor, got {type(self.motor).__name__}")
        object.__setattr__(self, "gear_ratio", _validate.positive_number("gear_ratio", self.gear_ratio))
        for name in ("link_mass", "link_length", "link_damping"):
            object.__setattr__(self, name, _validate.positive_number(name, getattr(self, name), allow_zero=True))
        if self.link_inertia not in LINK_INERTIA:
            raise InputError(f"link_inertia: expected one of {sorted(LINK_INERTIA)}, got {self.link_inertia!r}")
        if self.output not in ("link", "motor"):
            raise InputError(f"output: expected 'link' or 'motor', got {self.output!r}")

    @property
    def resistance(self) -> float:
        return self.motor.resistance

    @property
    def inductance(self) -> float:
        return self.motor.inductance

    @property
    def torque_constant(self) -> float:
        return self.motor.torque_constant

    @property
    def back_emf_constant(self) -> float:
        return self.motor.back_emf_constant

    @property
    def motor_inertia(self) -> float:
        return self.motor.rotor_inertia

    @property
    def motor_damping(self) -> float:
        return self.motor.rotor_damping

    @property
    def reduction(self) -> float:
        """``n = 1 / gear_ratio``: link turns per motor turn."""
        return 1.0 / self.gear_ratio

    @property
    def link_inertia_value(self) -> float:
        """Link inertia about the joint, kg m^2."""
        return LINK_INERTIA[self.link_inertia] * self.link_mass * self.link_length**2

    @property
    def equivalent_inertia(self) -> float:
        """``J_eq = J_m + n^2 J_link`` at the motor shaft, kg m^2."""
        return self.motor_inertia + self.reduction**2 * self.link_inertia_value

    @property
    def equivalent_damping(self) -> float:
        """``B_eq = B_m + n^2 B_link`` at the motor shaft, N m s/rad."""
        return self.motor_damping + self.reduction**2 * self.link_damping

    def _output_ratio(self) -> float:
        return self.reduction if self.output == "link" else 1.0

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``A, B, C, D`` for the state ``(theta, omega, i)`` and input ``V``."""
        J, b, k = self.equivalent_inertia, self.equivalent_damping, self._output_ratio()
        R, L, KT, Kb = self.resistance, self.inductance, self.torque_constant, self.back_emf_constant
        A = np.array([[0.0, 1.0, 0.0], [0.0, -b / J, k * KT / J], [0.0, -Kb / (k * L), -R / L]])
        return A, np.array([[0.0], [0.0], [1.0 / L]]), np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1))

    def state_space(self) -> control.StateSpace:
        """python-control model with states ``theta, omega, i``, input ``V``, output ``theta``."""
        import control  # an arm's drives use the motor's numbers; only a single joint needs python-control

        return control.ss(*self.matrices(), states=list(STATE_NAMES), inputs=["V"], outputs=["theta"])

    def transfer_function(self) -> control.TransferFunction:
        """``theta(s) / V(s)`` in the dissertation's polynomial form (sec. 2.4)."""
        import control

        J, b, k = self.equivalent_inertia, self.equivalent_damping, self._output_ratio()
        R, L, KT, Kb = self.resistance, self.inductance, self.torque_constant, self.back_emf_constant
        den = [L * J, R * J + b * L, R * b + KT * Kb, 0.0]
        return control.tf([k * KT], den, inputs=["V"], outputs=["theta"])


def transfer_function_plant(num, den) -> control.TransferFunction:
    """A SISO plant given as ``num(s) / den(s)`` (coefficients, highest power first).

    Raises
    ------
    ValueError
        For non-finite coefficients, a zero leading denominator coefficient or
        a non-proper transfer function (numerator degree above the denominator's).
    """
    num = np.trim_zeros(_validate.finite_vector("num", num), "f")
    den = np.trim_zeros(_validate.finite_vector("den", den), "f")
    if len(den) == 0:
        raise InputError("den: expected a non-zero polynomial, got all zeros")
    if len(num) == 0:
        raise InputError("num: expected a non-zero polynomial, got all zeros")
    if len(num) > len(den):
        raise InputError(f"num: the transfer function is not proper: numerator degree {len(num) - 1} "
                         f"exceeds denominator degree {len(den) - 1}")
    import control

    return control.tf(num, den, inputs=["V"], outputs=["theta"])


def chapter2_joint() -> DcMotorJoint:
    """The chapter-2 arm derived from its listed parameters (sec. 2.4).

    Motor: J_m = 0.02, B_m = 0.03, K_T = K_m = 0.023, R = 0.8, L = 0.23, gear
    ratio 4; arm: M = 4 kg, l = 0.2 m, B = 0.08, taken as a uniform rod about
    its end (ERRATA.md). Output: the motor angle, as the printed numerator
    K_T implies.
    """
    return DcMotorJoint(DcMotor(resistance=0.8, inductance=0.23, torque_constant=0.023, back_emf_constant=0.023,
                                rotor_inertia=0.02, rotor_damping=0.03), gear_ratio=4.0, link_mass=4.0,
                        link_length=0.2, link_damping=0.08, link_inertia="rod", output="motor")


def chapter2_printed_plant() -> control.TransferFunction:
    """The printed ``G(s) = 0.023 / (0.02913 s^3 + 0.153 s^2 + 0.1205 s)`` (sec. 2.4)."""
    return transfer_function_plant([0.023], [0.02913, 0.153, 0.1205, 0.0])


CTMS_MOTOR = DcMotor(resistance=4.0, inductance=2.75e-6, torque_constant=0.0274, back_emf_constant=0.0274,
                     rotor_inertia=3.2284e-6, rotor_damping=3.5077e-6)
"""The CTMS "DC Motor Position" motor of chapter 3 (table 4.1): the motor an arm's ``[actuators] motor = "ctms"``
names too."""

CHAPTER2_MOTOR = chapter2_joint().motor
"""The chapter-2 joint's motor (sec. 2.4)."""

MOTORS = {"ctms": CTMS_MOTOR, "chapter2": CHAPTER2_MOTOR}
"""Named motors: the single-joint chapters' own, for ``[actuators] motor = "..."``."""


def ctms_motor() -> DcMotorJoint:
    """The CTMS "DC Motor Position" model of chapter 3 (table 4.1, eq. 3.16): :data:`CTMS_MOTOR`, direct drive."""
    return DcMotorJoint(CTMS_MOTOR)
